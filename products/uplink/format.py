"""Writer and parser of the generic line-oriented uplink load format (defined in ``schemas/uplink.py``).

``write_load(header, columns, records) -> str`` renders a load; ``parse_load(text) -> ParsedLoad``
reads one back and checks everything: the FORMAT line, header keys in order, token syntax, UTC
instants, RECORD_COUNT against the records present, the COLUMNS line against the registered load type,
the number of fields of every record, the exact number format of every field, and the CRC32 trailer
(CRC-32/ISO-HDLC, ``zlib.crc32``, over every byte before the trailer line). Any violation raises
:class:`LoadFormatError` with the 1-based line number. ``write_load(parse_load(t).header, ...)`` gives
``t`` back byte for byte.
"""
from __future__ import annotations

import itertools
import math
import re
import zlib
from dataclasses import dataclass

import numpy as np

from schemas.uplink import (CRC_NAME, FORMAT_LINE, HEADER_KEYS, LOAD_TYPES, TOKEN_RE, LoadColumn,
                            LoadHeader, LoadType, load_type)

__all__ = ["LoadColumn", "LoadHeader", "LoadFormatError", "ParsedLoad", "write_load", "parse_load",
           "crc32_text", "format_utc", "parse_utc", "CRC_NAME"]

_UTC_RE = re.compile(r"\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}\.\d{6}Z")
_INT_RE = re.compile(r"-?(0|[1-9][0-9]*)")
_NS_PER_US = 1000


class LoadFormatError(ValueError):
    """A load text is malformed: 1-based ``line`` (0 when not line-specific), ``reason``, optional ``file``."""

    def __init__(self, line: int, reason: str, file: str | None = None):
        self.line, self.reason, self.file = line, reason, file
        where = f"{file}:" if file else "load:"
        super().__init__(f"{where}{line}: {reason}" if line else f"{where} {reason}")


@dataclass(frozen=True)
class ParsedLoad:
    header: LoadHeader
    columns: list[LoadColumn]
    records: list[tuple]
    crc32: int

    @property
    def record_count(self) -> int:
        return len(self.records)

    def column(self, name: str) -> list:
        """All values of one column (in record order)."""
        i = [c.name for c in self.columns].index(name)
        return [r[i] for r in self.records]


def crc32_text(data: bytes) -> int:
    """CRC-32/ISO-HDLC (poly 0x04C11DB7 reflected, init and xorout 0xFFFFFFFF) = ``zlib.crc32``."""
    return zlib.crc32(data) & 0xFFFFFFFF


def _to_label(v) -> np.datetime64:
    if isinstance(v, str):
        from ops.timescales import parse_iso

        return parse_iso(v)
    lab = np.datetime64(v, "ns")
    if np.isnat(lab):
        raise ValueError("UTC instant is NaT")
    return lab


def format_utc(v) -> str:
    """UTC label (datetime64 or ISO text) → ``YYYY-MM-DDTHH:MM:SS.ffffffZ``, rounded to the microsecond."""
    ns = _to_label(v).astype("int64")
    us = (int(ns) + _NS_PER_US // 2) // _NS_PER_US
    s = np.datetime_as_string(np.datetime64(us, "us"), unit="us")
    return s + "Z"


def parse_utc(text: str) -> np.datetime64:
    """Strict ``YYYY-MM-DDTHH:MM:SS.ffffffZ`` → datetime64[ns] (UTC label). Raises ValueError."""
    if not _UTC_RE.fullmatch(text):
        raise ValueError(f"UTC instant {text!r} is not YYYY-MM-DDTHH:MM:SS.ffffffZ")
    try:
        lab = np.datetime64(text[:-1], "us")
    except ValueError:
        raise ValueError(f"UTC instant {text!r} is not a valid calendar time") from None
    if format_utc(lab) != text:  # e.g. 2025-02-30 or hour 24 normalised by numpy
        raise ValueError(f"UTC instant {text!r} is not a valid calendar time")
    return lab.astype("datetime64[ns]")


def _token(what: str, v: str) -> str:
    if not isinstance(v, str) or not TOKEN_RE.fullmatch(v):
        raise ValueError(f"{what} {v!r} must be 1-64 printable ASCII characters without spaces")
    return v


def _format_field(col: LoadColumn, v) -> str:
    return _formatter(col)(v)


def _kind_info(kind: str) -> tuple[str, int | None]:
    """(base kind, decimals) of a field kind, memoized (a load has ~10^5 fields of a few kinds)."""
    info = _KIND_CACHE.get(kind)
    if info is None:
        c = LoadColumn("x", "1", kind)
        info = _KIND_CACHE[kind] = (c.base_kind, c.decimals)
    return info


_KIND_CACHE: dict = {}
_FORMATTERS: dict = {}
_PARSERS: dict = {}
_RES: dict = {}


def _formatter(col: LoadColumn):
    """The text formatter of one column (a closure per (name, kind), memoized): the checks and the exact
    text of the format (``int``: decimal; ``fixedN``: ``%.Nf`` without negative zero; ``sciN``:
    ``%+.NE``; ``utc``: ``YYYY-MM-DDTHH:MM:SS.ffffffZ``; ``str``: a token)."""
    key = (col.name, col.kind)
    f = _FORMATTERS.get(key)
    if f is not None:
        return f
    k, d = _kind_info(col.kind)
    name = col.name
    if k == "int":
        def f(v):
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
                raise ValueError(f"column {name}: {v!r} is not an integer")
            return str(int(v))
    elif k in ("fixed", "sci"):
        spec = f".{d}f" if k == "fixed" else f"+.{d}E"
        fixed = k == "fixed"

        def f(v):
            if type(v) is not float:
                if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
                    raise ValueError(f"column {name}: {v!r} is not a number")
                v = float(v)
            if not math.isfinite(v):
                raise ValueError(f"column {name}: {v!r} is not finite")
            s = format(v, spec)
            if fixed and s[0] == "-" and float(s) == 0.0:
                s = s[1:]  # no negative zero in fixed point
            return s
    elif k == "utc":
        f = format_utc
    else:
        what = f"column {name}:"

        def f(v):
            return _token(what, v)
    _FORMATTERS[key] = f
    return f


def _field_re(col: LoadColumn) -> re.Pattern:
    r = _RES.get(col.kind)
    if r is not None:
        return r
    k, d = _kind_info(col.kind)
    if k == "int":
        r = _INT_RE
    elif k == "fixed":
        r = re.compile(rf"-?(0|[1-9][0-9]*)\.[0-9]{{{d}}}" if d else r"-?(0|[1-9][0-9]*)\.")
    elif k == "sci":
        r = re.compile(rf"[+-][0-9]\.[0-9]{{{d}}}E[+-][0-9]{{2,3}}" if d else r"[+-][0-9]\.E[+-][0-9]{2,3}")
    elif k == "utc":
        r = _UTC_RE
    else:
        r = TOKEN_RE
    _RES[col.kind] = r
    return r


def _parse_field(col: LoadColumn, text: str):
    if not _field_re(col).fullmatch(text):
        raise ValueError(f"column {col.name}: {text!r} is not {col.kind}")
    k = _kind_info(col.kind)[0]
    if k == "int":
        return int(text)
    if k in ("fixed", "sci"):
        x = float(text)
        if _format_field(col, x) != text:  # e.g. "-0.000" or a non-normalized mantissa
            raise ValueError(f"column {col.name}: {text!r} is not the canonical {col.kind} text")
        return x
    if k == "utc":
        return parse_utc(text)
    return text


def _format_utc_column(values: list) -> list | None:
    """``format_utc`` of a whole column at once when every value is a datetime64 (None otherwise: the
    caller formats value by value, with the per-value checks and messages)."""
    if not values or not all(isinstance(v, np.datetime64) for v in values):
        return None
    ns = np.array(values, dtype="datetime64[ns]")
    if np.any(np.isnat(ns)):
        return None
    us = (ns.astype("int64") + _NS_PER_US // 2) // _NS_PER_US
    return [s + "Z" for s in np.datetime_as_string(us.astype("datetime64[us]"), unit="us").tolist()]


def _format_floats(col: LoadColumn, vals: list) -> list | None:
    """The field texts of a fixed/sci column of finite Python floats in one pass (the same text as the
    per-value formatter: ``format(x, spec)``, negative zero written without its sign in fixed point);
    None when a value is not a finite float (the per-value formatter then raises its message)."""
    if not all(type(v) is float for v in vals):
        return None
    a = np.asarray(vals, dtype=float)
    if not np.all(np.isfinite(a)):
        return None
    k, d = _kind_info(col.kind)
    spec = f".{d}f" if k == "fixed" else f"+.{d}E"
    out = list(map(format, vals, itertools.repeat(spec, len(vals))))
    if k == "fixed":
        for i in np.flatnonzero(a <= 0.0).tolist():       # only these can print as "-0.00…"
            s = out[i]
            if s[0] == "-" and float(s) == 0.0:
                out[i] = s[1:]
    return out


def _parse_column(col: LoadColumn, texts: list) -> list | None:
    """All values of one column, checked exactly as :func:`_parse_field` checks one (syntax, canonical
    number text, valid calendar instant); None when any field fails, so that the caller re-parses field
    by field for the line number and the message."""
    rx = _field_re(col).fullmatch
    for t in texts:
        if rx(t) is None:
            return None
    k = _kind_info(col.kind)[0]
    if k == "int":
        return [int(t) for t in texts]
    if k in ("fixed", "sci"):
        vals = list(map(float, texts))
        if _format_floats(col, vals) != texts:   # e.g. "-0.000" or a non-normalized mantissa
            return None
        return vals
    if k == "utc":
        try:
            lab = np.array([t[:-1] for t in texts], dtype="datetime64[us]")
        except ValueError:
            return None
        back = np.datetime_as_string(lab, unit="us")
        if not all(b + "Z" == t for b, t in zip(back.tolist(), texts)):
            return None
        return list(lab.astype("datetime64[ns]"))
    return list(texts)


def _parse_records_fast(columns: list[LoadColumn], rec_lines: list[str]) -> list[tuple] | None:
    """The records column by column (same values and checks as the field-by-field loop of
    :func:`parse_load`); None at the first defect, which the loop then reports with its line."""
    width = len(columns)
    rows = []
    for ln in rec_lines:
        if not ln.startswith("REC "):
            return None
        fields = ln[4:].split(" ")
        if len(fields) != width:
            return None
        rows.append(fields)
    cols = []
    for j, c in enumerate(columns):
        v = _parse_column(c, [r[j] for r in rows])
        if v is None:
            return None
        cols.append(v)
    return list(zip(*cols)) if rows else []


def write_load(header: LoadHeader, columns: list[LoadColumn], records: list[tuple]) -> str:
    """Render a load (str, ASCII, LF line ends, CRC32 trailer). Raises ValueError on values the format
    cannot carry (wrong type, non-finite, bad token, record width ≠ column count, columns not those of
    a registered ``header.load_type``)."""
    columns = list(columns)
    if not columns:
        raise ValueError("a load needs at least one column")
    names = [c.name for c in columns]
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate column names in {names}")
    lt: LoadType | None = LOAD_TYPES.get(header.load_type)
    if lt is None:
        raise ValueError(f"unknown load type {header.load_type!r}; registered: {', '.join(sorted(LOAD_TYPES))}")
    reason = lt.check_columns(columns)
    if reason:
        raise ValueError(reason)
    t_from, t_to = format_utc(header.valid_from_utc), format_utc(header.valid_to_utc)
    if t_to < t_from:
        raise ValueError(f"VALID_TO_UTC {t_to} is before VALID_FROM_UTC {t_from}")
    lines = [FORMAT_LINE,
             f"MISSION {_token('MISSION', header.mission)}",
             f"SPACECRAFT {_token('SPACECRAFT', header.spacecraft)}",
             f"LOAD_TYPE {header.load_type}",
             f"LOAD_ID {_token('LOAD_ID', header.load_id)}",
             f"CREATION_UTC {format_utc(header.creation_utc)}",
             f"VALID_FROM_UTC {t_from}",
             f"VALID_TO_UTC {t_to}",
             f"RECORD_COUNT {len(records)}",
             "COLUMNS " + " ".join(c.spec for c in columns)]
    records = [tuple(rec) for rec in records]
    for i, rec in enumerate(records):
        if len(rec) != len(columns):
            raise ValueError(f"record {i}: {len(rec)} values for {len(columns)} columns")
    fmts = [_formatter(c) for c in columns]
    pre = {j: _format_utc_column([r[j] for r in records]) for j, c in enumerate(columns)
           if _kind_info(c.kind)[0] == "utc"}
    texts = []
    for j, f in enumerate(fmts):
        col = pre.get(j)
        if col is None and _kind_info(columns[j].kind)[0] in ("fixed", "sci"):
            col = _format_floats(columns[j], [r[j] for r in records])
        texts.append(col if col is not None else [f(r[j]) for r in records])
    lines.extend(["REC " + " ".join(fs) for fs in zip(*texts)])
    body = ("\n".join(lines) + "\n").encode("ascii")
    return body.decode("ascii") + f"CRC32 {crc32_text(body):08x}\n"


def _header_value(lines: list[str], i: int, key: str, file) -> str:
    line = lines[i] if i < len(lines) else ""
    if not line.startswith(key + " "):
        raise LoadFormatError(i + 1, f"expected header line '{key} <value>', found {line[:40]!r}", file)
    return line[len(key) + 1:]


def parse_load(text: str | bytes, file: str | None = None) -> ParsedLoad:
    """Parse and check a load (see the module docstring). Raises :class:`LoadFormatError`."""
    data = text.encode("utf-8") if isinstance(text, str) else bytes(text)
    try:
        s = data.decode("ascii")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise LoadFormatError(line, "non-ASCII byte (loads are ASCII text)", file) from None
    if not s.endswith("\n"):
        raise LoadFormatError(s.count("\n") + 1, "file does not end with LF after the CRC32 trailer", file)
    lines = s[:-1].split("\n")
    for i, ln in enumerate(lines):
        if "\r" in ln or "\t" in ln:
            raise LoadFormatError(i + 1, "CR or TAB character (LF line ends and single spaces only)", file)
        if ln != ln.strip(" ") or "  " in ln:
            raise LoadFormatError(i + 1, "leading, trailing or double space", file)
    # CRC first: a corrupted file is refused as corrupted whatever else is wrong with it.
    n = len(lines)
    m = re.fullmatch(r"CRC32 ([0-9a-f]{8})", lines[-1])
    if not m:
        raise LoadFormatError(n, f"last line must be 'CRC32 xxxxxxxx' (8 lowercase hex digits), found "
                                 f"{lines[-1][:40]!r}", file)
    body = data[: len(data) - len(lines[-1]) - 1]
    crc_file, crc_calc = int(m.group(1), 16), crc32_text(body)
    if crc_file != crc_calc:
        raise LoadFormatError(n, f"CRC mismatch: trailer {crc_file:08x}, computed {crc_calc:08x} "
                                 f"({CRC_NAME} over the {len(body)} bytes before the trailer)", file)
    if lines[0] != FORMAT_LINE:
        raise LoadFormatError(1, f"first line must be {FORMAT_LINE!r}", file)
    vals = {}
    for j, key in enumerate(HEADER_KEYS):
        vals[key] = _header_value(lines, j + 1, key, file)
    ln_of = {key: j + 2 for j, key in enumerate(HEADER_KEYS)}
    for key in ("MISSION", "SPACECRAFT", "LOAD_ID"):
        if not TOKEN_RE.fullmatch(vals[key]):
            raise LoadFormatError(ln_of[key], f"{key} {vals[key]!r} is not a token", file)
    times = {}
    for key in ("CREATION_UTC", "VALID_FROM_UTC", "VALID_TO_UTC"):
        try:
            times[key] = parse_utc(vals[key])
        except ValueError as exc:
            raise LoadFormatError(ln_of[key], f"{key}: {exc}", file) from None
    if times["VALID_TO_UTC"] < times["VALID_FROM_UTC"]:
        raise LoadFormatError(ln_of["VALID_TO_UTC"], "VALID_TO_UTC is before VALID_FROM_UTC", file)
    try:
        lt = load_type(vals["LOAD_TYPE"])
    except KeyError as exc:
        raise LoadFormatError(ln_of["LOAD_TYPE"], str(exc.args[0]), file) from None
    if not _INT_RE.fullmatch(vals["RECORD_COUNT"]) or int(vals["RECORD_COUNT"]) < 0:
        raise LoadFormatError(ln_of["RECORD_COUNT"], f"RECORD_COUNT {vals['RECORD_COUNT']!r} is not a "
                                                     "non-negative integer", file)
    count = int(vals["RECORD_COUNT"])
    i_col = len(HEADER_KEYS) + 1
    col_line = lines[i_col] if i_col < n - 1 else ""
    if not col_line.startswith("COLUMNS "):
        raise LoadFormatError(i_col + 1, "expected 'COLUMNS name:unit:kind ...'", file)
    columns = []
    for spec in col_line[len("COLUMNS "):].split(" "):
        parts = spec.split(":")
        if len(parts) != 3:
            raise LoadFormatError(i_col + 1, f"column spec {spec!r} is not name:unit:kind", file)
        try:
            columns.append(LoadColumn(*parts))
        except ValueError as exc:
            raise LoadFormatError(i_col + 1, str(exc), file) from None
    reason = lt.check_columns(columns)
    if reason:
        raise LoadFormatError(i_col + 1, reason, file)
    rec_lines = lines[i_col + 1: n - 1]
    if len(rec_lines) != count:
        raise LoadFormatError(ln_of["RECORD_COUNT"], f"RECORD_COUNT {count} but {len(rec_lines)} record "
                                                     "lines", file)
    records = _parse_records_fast(columns, rec_lines)
    if records is None:  # a defect: find its line field by field
        records = []
        for k, ln in enumerate(rec_lines):
            lineno = i_col + 2 + k
            if not ln.startswith("REC "):
                raise LoadFormatError(lineno, "record line must start with 'REC '", file)
            fields = ln[4:].split(" ")
            if len(fields) != len(columns):
                raise LoadFormatError(lineno, f"{len(fields)} fields for {len(columns)} columns", file)
            try:
                records.append(tuple(_parse_field(c, f) for c, f in zip(columns, fields)))
            except ValueError as exc:
                raise LoadFormatError(lineno, str(exc), file) from None
    header = LoadHeader(vals["MISSION"], vals["SPACECRAFT"], vals["LOAD_TYPE"], vals["LOAD_ID"],
                        times["CREATION_UTC"], times["VALID_FROM_UTC"], times["VALID_TO_UTC"])
    return ParsedLoad(header, columns, records, crc_file)
