"""Printing results: ``--format table|csv|json`` (default ``table`` on a terminal, ``csv`` or ``json`` otherwise).

Times are printed ISO 8601 UTC with ``Z``; floats with full precision (``repr``) in csv/json, 12
significant figures in a table (``epoch_tt_s`` to the millisecond); a NaN or infinity is an empty
cell / JSON ``null``.
"""
from __future__ import annotations

import csv
import datetime as dt
import json
import math
import sys
from typing import Any, Iterable

import numpy as np
import pyarrow as pa


def add_format_option(p, choices=("table", "csv", "json"), default=None, fallback: str = "csv") -> None:
    """``--format``; its help names the default the command really uses: ``default``, else ``table`` on a
    terminal and ``fallback`` (what the command passes to :func:`resolve_format`) otherwise."""
    if default is not None:
        when = f"default {default}"
    elif "table" in choices:
        when = f"default table on a terminal, {fallback} otherwise"
    else:
        when = f"default {fallback}"
    p.add_argument("--format", choices=choices, default=default, help=f"output format ({'|'.join(choices)}; {when})")


def resolve_format(fmt: str | None, fallback: str = "csv") -> str:
    if fmt:
        return fmt
    return "table" if sys.stdout.isatty() else fallback


def _cell(v: Any) -> Any:
    if isinstance(v, dt.datetime):
        if v.tzinfo is not None:
            v = v.astimezone(dt.timezone.utc).replace(tzinfo=None)
        return v.isoformat(timespec="microseconds") + "Z"
    if isinstance(v, np.datetime64):
        s = np.datetime_as_string(v.astype("datetime64[us]"), unit="us")
        return s + "Z"
    if isinstance(v, dt.date):
        return v.isoformat()
    if isinstance(v, (np.floating,)):
        v = float(v)
        return v if math.isfinite(v) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def rows_from_table(t: pa.Table) -> tuple[list[str], list[list[Any]]]:
    cols = t.column_names
    pyd = [t.column(c).to_pylist() for c in cols]
    return cols, [[_cell(v) for v in row] for row in zip(*pyd)] if cols else []


def emit_rows(columns: list[str], rows: Iterable[Iterable[Any]], fmt: str, out=None) -> None:
    out = out or sys.stdout
    rows = [[_cell(v) for v in r] for r in rows]
    if fmt == "json":
        out.write(json.dumps([dict(zip(columns, r)) for r in rows], indent=1, default=str, allow_nan=False) + "\n")
    elif fmt == "csv":
        w = csv.writer(out, lineterminator="\n")
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v) for v in r])
    else:
        text = [[("" if v is None else (f"{v:.12g}" if isinstance(v, float) else str(v))) for v in r] for r in rows]
        widths = [max([len(c)] + [len(r[i]) for r in text]) for i, c in enumerate(columns)]
        out.write("  ".join(c.ljust(w) for c, w in zip(columns, widths)) + "\n")
        out.write("  ".join("-" * w for w in widths) + "\n")
        for r in text:
            out.write("  ".join(v.ljust(w) for v, w in zip(r, widths)) + "\n")


def emit_table(t: pa.Table, fmt: str, out=None) -> None:
    cols, rows = rows_from_table(t)
    emit_rows(cols, rows, fmt, out)


def emit_json(obj: Any, out=None) -> None:
    out = out or sys.stdout

    def default(o):
        c = _cell(o)
        if c is o:
            if isinstance(o, np.ndarray):
                return o.tolist()
            return str(o)
        return c

    def clean(o):
        if isinstance(o, float) and not math.isfinite(o):
            return None
        if isinstance(o, np.floating):
            return clean(float(o))
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        if isinstance(o, np.ndarray):
            return clean(o.tolist())
        return o

    # serialise first: an error must not leave truncated JSON on stdout
    text = json.dumps(clean(obj), indent=1, default=default, allow_nan=False)
    out.write(text + "\n")


def utc_option_tt_s(text: str | None, what: str) -> float | None:
    """A ``--start/--end``-style UTC option → TT seconds since J2000.0 (None when not given);
    a malformed time is a one-line user error naming the option."""
    from ops import timescales
    from pipeline.cli import UserError

    if text is None:
        return None
    try:
        return float(timescales.utc_to_tt_s(np.array([timescales.parse_iso(text)]))[0])
    except ValueError as exc:
        raise UserError(f"--{what}: {exc}") from None
