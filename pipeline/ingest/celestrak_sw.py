"""CelesTrak space weather: the CSV (``SW-All.csv``, 31 columns) and the CSSI text format
(``SW-Last5Years.txt``, ``SpaceWeather-All-v1.2.txt``: "DATATYPE CssiSpaceWeather").

Format references: https://celestrak.org/SpaceData/SpaceWx-format.php (both layouts).

CSV: header ``DATE,BSRN,ND,KP1..KP8,KP_SUM,AP1..AP8,AP_AVG,CP,C9,ISN,F10.7_OBS,F10.7_ADJ,
F10.7_DATA_TYPE,F10.7_OBS_CENTER81,F10.7_OBS_LAST81,F10.7_ADJ_CENTER81,F10.7_ADJ_LAST81``; the data type
``OBS``/``INT``/``PRD``/``PRM`` gives the status (observed / interpolated / predicted_daily /
predicted_monthly). Empty fields (all Kp/Ap/Cp/C9 in ``PRM`` rows) become nulls, never zeros.

CSSI text: ``FORMAT(I4,I3,I3,I5,I3,8I3,I4,8I4,I4,F4.1,I2,I4,F6.1,I2,5F6.1)`` read by fixed columns, in
blocks ``BEGIN OBSERVED`` / ``BEGIN DAILY_PREDICTED`` / ``BEGIN MONTHLY_PREDICTED`` (each ``END ...``,
with ``NUM_..._POINTS n`` counts checked). Column order after ISN: *adjusted* F10.7, flux qualifier Q,
adjusted Ctr81, adjusted Lst81, *observed* F10.7, observed Ctr81, observed Lst81. Q = 0 observed, 1 burst
adjusted (kept as observed with flag ``burst_adjusted``), 2/3/4 interpolated or estimated (status
``interpolated``). A ``MONTHLY_FIT`` block (STK files) repeats monthly predictions by a fitted cycle; it is
not stored and a warning says so. Kp ×10 integers become exact thirds (3 → 1/3, 7 → 2/3); other values
(predictions such as 22) are divided by 10.
"""
from __future__ import annotations

import csv
import datetime as _dt
import io
import re

import numpy as np
import pyarrow as pa

from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile
from schemas import space_weather as sws

FORMAT = "celestrak_sw"

CSV_HEADER = ("DATE,BSRN,ND,KP1,KP2,KP3,KP4,KP5,KP6,KP7,KP8,KP_SUM,AP1,AP2,AP3,AP4,AP5,AP6,AP7,AP8,"
              "AP_AVG,CP,C9,ISN,F10.7_OBS,F10.7_ADJ,F10.7_DATA_TYPE,F10.7_OBS_CENTER81,F10.7_OBS_LAST81,"
              "F10.7_ADJ_CENTER81,F10.7_ADJ_LAST81")
CSV_STATUS = {"OBS": "observed", "INT": "interpolated", "PRD": "predicted_daily", "PRM": "predicted_monthly"}
CSSI_BLOCKS = {"OBSERVED": "observed", "DAILY_PREDICTED": "predicted_daily",
               "MONTHLY_PREDICTED": "predicted_monthly"}
CSSI_SKIPPED_BLOCKS = ("MONTHLY_FIT",)
CSSI_FORMAT = "FORMAT(I4,I3,I3,I5,I3,8I3,I4,8I4,I4,F4.1,I2,I4,F6.1,I2,5F6.1)"

# (name, start, end) 0-based slices of the CSSI fixed format
_W = [4, 3, 3, 5, 3] + [3] * 8 + [4] + [4] * 8 + [4, 4, 2, 4, 6, 2] + [6] * 5
_NAMES = (["year", "month", "day", "bsrn", "nd"] + [f"kp{i}" for i in range(1, 9)] + ["kp_sum"]
          + [f"ap{i}" for i in range(1, 9)] + ["ap_avg", "cp", "c9", "isn", "f107_adj", "q",
                                              "adj_ctr81", "adj_lst81", "f107_obs", "obs_ctr81", "obs_lst81"])
_SLICES = []
_pos = 0
for _n, _w in zip(_NAMES, _W):
    _SLICES.append((_n, _pos, _pos + _w))
    _pos += _w
CSSI_LINE_CHARS = _pos  # 130


def detect(head: bytes, name: str) -> bool:
    text = head.lstrip(b"\xef\xbb\xbf")
    return text.startswith(b"DATE,BSRN,ND,KP1") or text.startswith(b"DATATYPE CssiSpaceWeather")


def kp_from_tenths(v: float | None) -> float | None:
    """CelesTrak Kp×10 integer → Kp: 0/3/7 endings are thirds (Kp 4+ = 43 → 13/3), others v/10."""
    if v is None:
        return None
    iv = int(round(v))
    if abs(v - iv) < 1e-9 and iv % 10 in (0, 3, 7):
        return (iv // 10) + {0: 0.0, 3: 1.0 / 3.0, 7: 2.0 / 3.0}[iv % 10]
    return v / 10.0


def build_table(cols: dict[str, list], source: SourceFile, source_name: str) -> pa.Table:
    """Rows (column lists) → a ``space_weather`` table conformed to the schema, sorted by date."""
    n = len(cols["date_utc"])
    cols = dict(cols)
    cols["year_start_utc"] = [_dt.date(d.year, 1, 1) for d in cols["date_utc"]]
    cols["source"] = [source_name] * n
    cols["source_file"] = [source.name] * n
    cols["source_sha256"] = [source.sha256] * n
    spec = sws.SPACE_WEATHER
    arrays, names = [], []
    for f in spec.schema:
        if f.name in cols:
            arrays.append(pa.array(cols[f.name], type=f.type))
            names.append(f.name)
    t = spec.conform(pa.Table.from_arrays(arrays, names=names))
    return t.sort_by([("date_utc", "ascending")])


def _span(t: pa.Table):
    if t.num_rows == 0:
        return None, None
    d = t.column("date_utc").to_numpy(zero_copy_only=False).astype("datetime64[ns]")
    return d.min(), d.max() + np.timedelta64(1, "D")


def _check_increasing(dates: list, lines: list[int], fname: str) -> None:
    for i in range(1, len(dates)):
        if dates[i] <= dates[i - 1]:
            raise IngestError(fname, lines[i], f"date {dates[i]} does not follow {dates[i - 1]}",
                              "one row per day (or month), dates strictly increasing")


# --------------------------------------------------------------------------------------------------
def parse(data: bytes, source: SourceFile, options: IngestOptions | None = None) -> ParseResult:
    text = data.decode("utf-8", errors="strict") if data else ""
    if text.startswith("\ufeff"):
        text = text[1:]
    if text.startswith("DATE,"):
        return _parse_csv(text, source)
    if text.startswith("DATATYPE CssiSpaceWeather"):
        return _parse_cssi(text, source)
    raise IngestError(source.name, 1, "not a CelesTrak space-weather file",
                      f"first line {CSV_HEADER[:40]}... or 'DATATYPE CssiSpaceWeather'")


def _num(s: str, fname: str, line: int, field: str, integer: bool = False):
    s = s.strip()
    if s == "":
        return None
    try:
        return float(int(s)) if integer else float(s)
    except ValueError:
        raise IngestError(fname, line, f"field {field}: {s!r} is not a number",
                          "an integer" if integer else "a decimal number") from None


def _parse_csv(text: str, source: SourceFile) -> ParseResult:
    fname = source.name
    lines = text.splitlines()
    if lines[0].strip() != CSV_HEADER:
        raise IngestError(fname, 1, "CelesTrak CSV header does not match the 31-column layout", CSV_HEADER)
    hdr = CSV_HEADER.split(",")
    out = {k: [] for k in ["date_utc", "status", "f107_obs_sfu", "f107_adj_sfu", "f107_obs_ctr81_sfu",
                           "f107_obs_lst81_sfu", "f107_adj_ctr81_sfu", "f107_adj_lst81_sfu", "f107_data_type",
                           "ap_daily", *sws.AP_3H_COLS, *sws.KP_3H_COLS, "kp_sum", "cp", "c9",
                           "sunspot_number", "bartels_rotation", "flags"]}
    line_nos = []
    reader = csv.reader(io.StringIO("\n".join(lines[1:])))
    for k, row in enumerate(reader):
        ln = k + 2
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != 31:
            raise IngestError(fname, ln, f"{len(row)} fields instead of 31 (truncated or corrupted row)",
                              CSV_HEADER)
        try:
            d = _dt.date.fromisoformat(row[0].strip())
        except ValueError:
            raise IngestError(fname, ln, f"DATE {row[0]!r} is not YYYY-MM-DD", "YYYY-MM-DD") from None
        dt = row[26].strip()
        if dt not in CSV_STATUS:
            raise IngestError(fname, ln, f"F10.7_DATA_TYPE {dt!r} unknown", "OBS, INT, PRD or PRM")
        v = {h: _num(row[i], fname, ln, h, integer=i not in (21, 24, 25, 27, 28, 29, 30))
             for i, h in enumerate(hdr) if i not in (0, 26)}
        out["date_utc"].append(d)
        line_nos.append(ln)
        out["status"].append(CSV_STATUS[dt])
        out["f107_data_type"].append(dt)
        out["f107_obs_sfu"].append(v["F10.7_OBS"])
        out["f107_adj_sfu"].append(v["F10.7_ADJ"])
        out["f107_obs_ctr81_sfu"].append(v["F10.7_OBS_CENTER81"])
        out["f107_obs_lst81_sfu"].append(v["F10.7_OBS_LAST81"])
        out["f107_adj_ctr81_sfu"].append(v["F10.7_ADJ_CENTER81"])
        out["f107_adj_lst81_sfu"].append(v["F10.7_ADJ_LAST81"])
        out["ap_daily"].append(v["AP_AVG"])
        for i in range(1, 9):
            out[f"ap_3h_{i}"].append(v[f"AP{i}"])
            out[f"kp_3h_{i}"].append(kp_from_tenths(v[f"KP{i}"]))
        out["kp_sum"].append(None if v["KP_SUM"] is None else v["KP_SUM"] / 10.0)
        out["cp"].append(v["CP"])
        out["c9"].append(None if v["C9"] is None else int(v["C9"]))
        out["sunspot_number"].append(None if v["ISN"] is None else int(v["ISN"]))
        out["bartels_rotation"].append(None if v["BSRN"] is None else int(v["BSRN"]))
        out["flags"].append(None)
    if not out["date_utc"]:
        raise IngestError(fname, 2, "no data rows after the header", "daily rows YYYY-MM-DD,...")
    _check_increasing(out["date_utc"], line_nos, fname)
    t = build_table(out, source, "celestrak_csv")
    counts = {s: out["status"].count(s) for s in sws.STATUSES}
    start, end = _span(t)
    return ParseResult(tables={"space_weather": t}, warnings=[], object_id=None, time_start_utc=start,
                       time_end_utc=end, meta={"dialect": "csv", "status_counts": counts,
                                               "partition": "year", **sws.INGEST_META})


_UPDATED_RE = re.compile(r"^UPDATED\s+(\d{4})\s+(\w{3})\s+(\d{1,2})\s+(\d{2}):(\d{2}):(\d{2})")


def _parse_cssi(text: str, source: SourceFile) -> ParseResult:
    fname = source.name
    lines = text.splitlines()
    warnings: list[str] = []
    issued = None
    block = None
    skipping = None
    declared: dict[str, int] = {}
    found: dict[str, int] = {}
    blocks_seen: list[str] = []
    out = {k: [] for k in ["date_utc", "status", "f107_obs_sfu", "f107_adj_sfu", "f107_obs_ctr81_sfu",
                           "f107_obs_lst81_sfu", "f107_adj_ctr81_sfu", "f107_adj_lst81_sfu", "f107_data_type",
                           "ap_daily", *sws.AP_3H_COLS, *sws.KP_3H_COLS, "kp_sum", "cp", "c9",
                           "sunspot_number", "bartels_rotation", "flags", "issued_utc"]}
    line_nos: list[int] = []
    for k, raw in enumerate(lines):
        ln = k + 1
        s = raw.rstrip()
        if k == 0:
            continue
        if block is None and skipping is None:
            if not s or s.startswith("#") or s.startswith("VERSION") or s.startswith("DATATYPE"):
                continue
            if s.startswith("UPDATED"):
                m = _UPDATED_RE.match(s)
                if m:
                    try:
                        issued = _dt.datetime.strptime(" ".join(m.groups()), "%Y %b %d %H %M %S").replace(
                            tzinfo=_dt.timezone.utc)
                    except ValueError:
                        warnings.append(f"line {ln}: UPDATED stamp {s!r} not understood; issued_utc null")
                continue
            m = re.match(r"^NUM_(\w+)_POINTS\s+(\d+)\s*$", s)
            if m:
                declared[m.group(1)] = int(m.group(2))
                continue
            if s.startswith("MONTHLY_FIT_TYPE"):
                continue
            m = re.match(r"^BEGIN\s+(\w+)\s*$", s)
            if m:
                name = m.group(1)
                if name in CSSI_BLOCKS:
                    block = name
                    found[name] = 0
                    blocks_seen.append(name)
                elif name in CSSI_SKIPPED_BLOCKS:
                    skipping = name
                    warnings.append(f"block {name} (line {ln}) not stored: it repeats monthly predictions "
                                    "from a fitted cycle; MONTHLY_PREDICTED is used")
                else:
                    raise IngestError(fname, ln, f"unknown block BEGIN {name}",
                                      "BEGIN OBSERVED / DAILY_PREDICTED / MONTHLY_PREDICTED")
                continue
            raise IngestError(fname, ln, f"unexpected line outside a data block: {s[:60]!r}",
                              "comment, NUM_*_POINTS n, BEGIN <block>")
        cur = block or skipping
        if s.startswith("END"):
            if s.split()[1:2] != [cur]:
                raise IngestError(fname, ln, f"{s!r} closes block {cur}", f"END {cur}")
            block = skipping = None
            continue
        if skipping:
            continue
        if not s:
            continue
        if len(s) < 92 or len(s) > CSSI_LINE_CHARS:
            raise IngestError(fname, ln, f"record of {len(s)} characters in block {block}",
                              f"{CSSI_FORMAT}: 130 characters")
        p = s.ljust(CSSI_LINE_CHARS)
        v = {}
        for nm, a, b in _SLICES:
            fld = p[a:b]
            v[nm] = _num(fld, fname, ln, nm, integer=nm not in (
                "cp", "f107_adj", "adj_ctr81", "adj_lst81", "f107_obs", "obs_ctr81", "obs_lst81"))
        try:
            d = _dt.date(int(v["year"]), int(v["month"]), int(v["day"]))
        except (TypeError, ValueError):
            raise IngestError(fname, ln, f"bad date in columns 1-10: {p[:10]!r}", "yyyy mm dd") from None
        status = CSSI_BLOCKS[block]
        flags = None
        q = v["q"]
        code = "" if q is None else f"Q={int(q)}"
        if block == "OBSERVED" and q is not None:
            if int(q) in (2, 3, 4):
                status = "interpolated"
            elif int(q) == 1:
                flags = "burst_adjusted"
            elif int(q) != 0:
                raise IngestError(fname, ln, f"flux qualifier Q={int(q)} unknown", "0, 1, 2, 3 or 4")
        out["date_utc"].append(d)
        line_nos.append(ln)
        found[block] += 1
        out["status"].append(status)
        out["f107_data_type"].append(code or None)
        out["f107_obs_sfu"].append(v["f107_obs"])
        out["f107_adj_sfu"].append(v["f107_adj"])
        out["f107_obs_ctr81_sfu"].append(v["obs_ctr81"])
        out["f107_obs_lst81_sfu"].append(v["obs_lst81"])
        out["f107_adj_ctr81_sfu"].append(v["adj_ctr81"])
        out["f107_adj_lst81_sfu"].append(v["adj_lst81"])
        out["ap_daily"].append(v["ap_avg"])
        for i in range(1, 9):
            out[f"ap_3h_{i}"].append(v[f"ap{i}"])
            out[f"kp_3h_{i}"].append(kp_from_tenths(v[f"kp{i}"]))
        out["kp_sum"].append(None if v["kp_sum"] is None else v["kp_sum"] / 10.0)
        out["cp"].append(v["cp"])
        out["c9"].append(None if v["c9"] is None else int(v["c9"]))
        out["sunspot_number"].append(None if v["isn"] is None else int(v["isn"]))
        out["bartels_rotation"].append(None if v["bsrn"] is None else int(v["bsrn"]))
        out["flags"].append(flags)
        out["issued_utc"].append(issued)
    if block or skipping:
        raise IngestError(fname, len(lines), f"file ends inside block {block or skipping} (truncated)",
                          f"END {block or skipping}")
    if "OBSERVED" not in found:
        raise IngestError(fname, len(lines), "no BEGIN OBSERVED block", "BEGIN OBSERVED ... END OBSERVED")
    for name, n in found.items():
        if name in declared and declared[name] != n:
            raise IngestError(fname, 0, f"NUM_{name}_POINTS says {declared[name]} but the block holds {n} "
                              "records (truncated or corrupted)", f"{declared[name]} records")
    _check_increasing(out["date_utc"], line_nos, fname)
    t = build_table(out, source, "celestrak_cssi")
    counts = {s: out["status"].count(s) for s in sws.STATUSES}
    start, end = _span(t)
    return ParseResult(tables={"space_weather": t}, warnings=warnings, time_start_utc=start,
                       time_end_utc=end, meta={"dialect": "cssi", "status_counts": counts,
                                               "blocks": blocks_seen, "partition": "year", **sws.INGEST_META})
