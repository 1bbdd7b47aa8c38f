"""Reader of the target-of-opportunity request file (format defined in ``schemas/targets.py``).

``read_targets_file(path)`` / ``parse_targets(data, name)`` → (list of :class:`ops.targets.Target`,
``target_requests`` table). Every defect raises :class:`pipeline.ingest.base.IngestError` naming the
file, the 1-based line and the expected layout.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pyarrow as pa

from ops import timescales as ts
from ops.targets import Target
from pipeline.ingest.base import IngestError
from schemas import base as schema_base
from schemas.targets import COLUMNS, H_RANGE_M, NAME_PATTERN

FORMAT = "targets_csv"
_EXPECTED = ",".join(COLUMNS) + "  (then rows like Summit,72.5796,-38.4592,3216.0,2025-10-01T00:00:00Z,2025-10-02T00:00:00Z)"
_NAME_RE = re.compile(NAME_PATTERN)


def detect(head: bytes, name: str) -> bool:
    """A request file: its first non-comment line is the exact header."""
    for ln in head.decode("utf-8", "replace").splitlines():
        s = ln.strip()
        if s and not s.startswith("#"):
            return s.replace(" ", "") == ",".join(COLUMNS)
    return False


def _num(text: str, what: str, file: str, line: int) -> float:
    try:
        x = float(text)
    except ValueError:
        raise IngestError(file, line, f"{what} {text!r} is not a number", _EXPECTED) from None
    if not np.isfinite(x):
        raise IngestError(file, line, f"{what} {text!r} is not finite", _EXPECTED)
    return x


def _time(text: str, what: str, file: str, line: int) -> np.datetime64:
    if not text.endswith("Z"):
        raise IngestError(file, line, f"{what} {text!r} must be ISO 8601 UTC ending in Z", _EXPECTED)
    try:
        return ts.parse_iso(text)
    except ValueError as exc:
        raise IngestError(file, line, f"{what}: {exc}", _EXPECTED) from None


def parse_targets(data: bytes | str, name: str = "targets.csv") -> tuple[list[Target], pa.Table]:
    """Parse a request file's bytes (see the module doc)."""
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise IngestError(name, data[:exc.start].count(b"\n") + 1, "not UTF-8 text") from None
    else:
        text = data
    header_seen = False
    targets: list[Target] = []
    rows = {c: [] for c in ("name", "lat_deg", "lon_deg", "h_m", "earliest_utc", "latest_utc", "source_line")}
    seen: dict[str, int] = {}
    for i, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if not s or s.startswith("#"):
            continue
        fields = [f.strip() for f in s.split(",")]
        if not header_seen:
            if fields != list(COLUMNS):
                raise IngestError(name, i, f"header must be exactly {','.join(COLUMNS)}", _EXPECTED)
            header_seen = True
            continue
        if len(fields) != len(COLUMNS):
            raise IngestError(name, i, f"{len(fields)} fields, expected {len(COLUMNS)}", _EXPECTED)
        nm, lat_t, lon_t, h_t, e_t, l_t = fields
        if not _NAME_RE.fullmatch(nm):
            raise IngestError(name, i, f"name {nm!r} must be 1-64 characters [A-Za-z0-9_.-]", _EXPECTED)
        if nm in seen:
            raise IngestError(name, i, f"name {nm!r} already used on line {seen[nm]}", _EXPECTED)
        lat = _num(lat_t, "lat_deg", name, i)
        lon = _num(lon_t, "lon_deg", name, i)
        h = _num(h_t, "h_m", name, i)
        if not -90.0 <= lat <= 90.0:
            raise IngestError(name, i, f"lat_deg {lat} outside [-90, 90]", _EXPECTED)
        if not -180.0 <= lon < 360.0:
            raise IngestError(name, i, f"lon_deg {lon} outside [-180, 360)", _EXPECTED)
        if not H_RANGE_M[0] <= h <= H_RANGE_M[1]:
            raise IngestError(name, i, f"h_m {h} outside [{H_RANGE_M[0]}, {H_RANGE_M[1]}] m", _EXPECTED)
        e, l_ = _time(e_t, "earliest_utc", name, i), _time(l_t, "latest_utc", name, i)
        if l_ < e:
            raise IngestError(name, i, "latest_utc is before earliest_utc", _EXPECTED)
        lon = float((lon + 180.0) % 360.0 - 180.0)
        seen[nm] = i
        tt = ts.utc_to_tt_s(np.array([e, l_]))
        targets.append(Target(nm, lat, lon, h, float(tt[0]), float(tt[1])))
        for k, v in zip(rows, (nm, lat, lon, h, e, l_, i)):
            rows[k].append(v)
    if not header_seen:
        raise IngestError(name, 0, "no header line", _EXPECTED)
    tab = pa.table({k: (pa.array(np.array(v, dtype="datetime64[ns]")) if k.endswith("_utc") else v)
                    for k, v in rows.items()}) if targets else None
    spec = schema_base.get("target_requests")
    if tab is None:
        table = spec.empty()
    else:
        tab = tab.append_column("source_file", pa.array([name] * tab.num_rows))
        table = spec.conform(tab)
    return targets, table


def read_targets_file(path) -> tuple[list[Target], pa.Table]:
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise IngestError(p.name, 0, f"cannot read: {exc.strerror}") from None
    return parse_targets(data, p.name)
