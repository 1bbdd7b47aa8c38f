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
import pyarrow.compute as pc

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


def kp_from_tenths(v):
    """CelesTrak Kp×10 integers → Kp (scalar or array; None/NaN stay missing): values ending in 0/3/7 are
    exact thirds (43 = 4+ → 13/3, 37 = 4- → 11/3), other values (predictions such as 22) are v/10."""
    if v is None:
        return None
    x = np.asarray(v, dtype=float)
    iv = np.round(x)
    rem = np.mod(iv, 10)
    third = np.where(rem == 3, 1.0 / 3.0, np.where(rem == 7, 2.0 / 3.0, 0.0))
    exact = (np.abs(x - iv) < 1e-9) & np.isin(rem, (0, 3, 7))
    out = np.where(exact, np.floor_divide(iv, 10) + third, x / 10.0)
    return float(out) if out.ndim == 0 else out


def to_float(strs, lines, fname: str, field: str, integer: bool = False) -> np.ndarray:
    """Text fields → float64 (empty/blank → NaN, i.e. null). A non-number (or a non-integer where an
    integer is expected) raises IngestError naming the line."""
    try:
        a = strs if isinstance(strs, pa.Array) else pa.array(strs, pa.string())
        a = pc.utf8_trim_whitespace(a)
        a = pc.if_else(pc.equal(a, ""), pa.scalar(None, pa.string()), a)
        x = pc.cast(a, pa.float64()).to_numpy(zero_copy_only=False)   # nulls → NaN
    except (pa.ArrowInvalid, ValueError):
        # a field Arrow cannot read (Python's float() is laxer: "1_000"): find the first one, line-exact
        strs = strs.to_pylist() if isinstance(strs, pa.Array) else list(strs)
        x = np.full(len(strs), np.nan)
        for i, t in enumerate(strs):
            if t is None or not t.strip():
                continue
            try:
                x[i] = float(pa.scalar(t.strip()).cast(pa.float64()).as_py())
            except (pa.ArrowInvalid, ValueError):
                x[i] = np.inf  # marked bad below
                break
    bad = np.isinf(x)
    if integer:  # a non-integer or one beyond int32 (the schema's integer columns)
        bad |= np.isfinite(x) & ((x != np.round(x)) | (np.abs(x) > 2**31 - 1))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        txt = strs[i].as_py() if isinstance(strs, pa.Array) else strs[i]
        raise IngestError(fname, int(lines[i]), f"field {field}: {str(txt).strip()!r} is not a number",
                          "an integer" if integer else "a decimal number")
    return x


def build_table(cols: dict, source: SourceFile, source_name: str) -> pa.Table:
    """Columns (lists, or numpy arrays with NaN/NaT for null) → a ``space_weather`` table conformed to the
    schema, sorted by date. ``date_utc``: datetime.date list or datetime64[D] array."""
    d = np.asarray(cols["date_utc"], dtype="datetime64[D]")
    n = len(d)
    cols = dict(cols)
    cols["date_utc"] = d
    cols["year_start_utc"] = d.astype("datetime64[Y]").astype("datetime64[D]")
    cols["source"] = [source_name] * n
    cols["source_file"] = [source.name] * n
    cols["source_sha256"] = [source.sha256] * n
    spec = sws.SPACE_WEATHER
    arrays, names = [], []
    for f in spec.schema:
        if f.name not in cols:
            continue
        v = cols[f.name]
        if isinstance(v, np.ndarray) and v.dtype.kind == "f":
            arr = pa.array(v, type=pa.float64(), mask=np.isnan(v)).cast(f.type)
        else:
            arr = pa.array(v, type=f.type) if not (isinstance(v, np.ndarray) and v.dtype.kind == "M") else \
                pa.array(v).cast(f.type)
        arrays.append(arr)
        names.append(f.name)
    t = spec.conform(pa.Table.from_arrays(arrays, names=names))
    return t.sort_by([("date_utc", "ascending")])


def _span(t: pa.Table):
    if t.num_rows == 0:
        return None, None
    d = t.column("date_utc").to_numpy(zero_copy_only=False).astype("datetime64[ns]")
    return d.min(), d.max() + np.timedelta64(1, "D")


def _check_increasing(days: np.ndarray, lines, fname: str) -> None:
    bad = np.flatnonzero(np.diff(days.astype(np.int64)) <= 0)
    if len(bad):
        i = int(bad[0]) + 1
        raise IngestError(fname, int(lines[i]), f"date {days[i]} does not follow {days[i - 1]}",
                          "one row per day (or month), dates strictly increasing")


def _dates(y, m, d, lines, fname) -> np.ndarray:
    """Integer year/month/day arrays → datetime64[D] (checked: a bad date names its line)."""
    yi, mi, di = (np.nan_to_num(a, nan=-1).astype(np.int64) for a in (y, m, d))
    ok = (yi >= 1) & (mi >= 1) & (mi <= 12) & (di >= 1) & (di <= 31)
    out = np.full(len(yi), np.datetime64("NaT"), "datetime64[D]")
    out[ok] = (np.array([f"{a:04d}-{b:02d}" for a, b in zip(yi[ok], mi[ok])], "datetime64[M]")
               .astype("datetime64[D]") + (di[ok] - 1))
    # day beyond the month's end rolls over: detect it
    ok &= ~np.isnat(out)
    ok[ok] &= out[ok].astype("datetime64[M]").astype(np.int64) == \
        ((yi[ok] - 1970) * 12 + mi[ok] - 1)
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        raise IngestError(fname, int(lines[i]), f"bad date {yi[i]} {mi[i]} {di[i]}", "yyyy mm dd")
    return out


_OUT_NUMERIC = {  # output column → (CSV header, CSSI field)
    "f107_obs_sfu": ("F10.7_OBS", "f107_obs"), "f107_adj_sfu": ("F10.7_ADJ", "f107_adj"),
    "f107_obs_ctr81_sfu": ("F10.7_OBS_CENTER81", "obs_ctr81"), "f107_obs_lst81_sfu": ("F10.7_OBS_LAST81", "obs_lst81"),
    "f107_adj_ctr81_sfu": ("F10.7_ADJ_CENTER81", "adj_ctr81"), "f107_adj_lst81_sfu": ("F10.7_ADJ_LAST81", "adj_lst81"),
    "ap_daily": ("AP_AVG", "ap_avg"), "cp": ("CP", "cp"), "c9": ("C9", "c9"), "sunspot_number": ("ISN", "isn"),
    "bartels_rotation": ("BSRN", "bsrn"),
    **{f"ap_3h_{i}": (f"AP{i}", f"ap{i}") for i in range(1, 9)},
}
_FLOAT_FIELDS = {"CP", "F10.7_OBS", "F10.7_ADJ", "F10.7_OBS_CENTER81", "F10.7_OBS_LAST81", "F10.7_ADJ_CENTER81",
                 "F10.7_ADJ_LAST81", "cp", "f107_adj", "adj_ctr81", "adj_lst81", "f107_obs", "obs_ctr81",
                 "obs_lst81"}


def _columns_out(v: dict, which: int) -> dict:
    out = {k: v[names[which]] for k, names in _OUT_NUMERIC.items()}
    kp = "KP{}" if which == 0 else "kp{}"
    for i in range(1, 9):
        out[f"kp_3h_{i}"] = kp_from_tenths(v[kp.format(i)])
    out["kp_sum"] = v["KP_SUM" if which == 0 else "kp_sum"] / 10.0
    return out


# --------------------------------------------------------------------------------------------------
def parse(data: bytes, source: SourceFile, options: IngestOptions | None = None) -> ParseResult:
    try:
        text = data.decode("utf-8", errors="strict") if data else ""
    except UnicodeDecodeError as e:
        raise IngestError(source.name, data[:e.start].count(b"\n") + 1, "undecodable byte (corrupted file)",
                          "ASCII text") from None
    if text.startswith("\ufeff"):
        text = text[1:]
    if text.startswith("DATE,"):
        return _parse_csv(text, source)
    if text.startswith("DATATYPE CssiSpaceWeather"):
        return _parse_cssi(text, source)
    raise IngestError(source.name, 1, "not a CelesTrak space-weather file",
                      f"first line {CSV_HEADER[:40]}... or 'DATATYPE CssiSpaceWeather'")


def _parse_csv(text: str, source: SourceFile) -> ParseResult:
    fname = source.name
    lines = text.splitlines()
    if lines[0].strip() != CSV_HEADER:
        raise IngestError(fname, 1, "CelesTrak CSV header does not match the 31-column layout", CSV_HEADER)
    hdr = CSV_HEADER.split(",")
    cols, lns = _csv_columns_fast(text, hdr)
    if cols is None:  # slow path: exact line numbers for every problem
        rows, lns = [], []
        for k, row in enumerate(csv.reader(lines[1:])):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != 31:
                raise IngestError(fname, k + 2, f"{len(row)} fields instead of 31 (truncated or corrupted row)",
                                  CSV_HEADER)
            rows.append(row)
            lns.append(k + 2)
        if not rows:
            raise IngestError(fname, 2, "no data rows after the header", "daily rows YYYY-MM-DD,...")
        cols = list(zip(*rows))
        lns = np.array(lns)
    ds = [x.strip() for x in cols[0]]
    try:
        days = np.array(ds, dtype="datetime64[D]")
        bad = np.array([len(x) != 10 for x in ds])
    except ValueError:
        days = np.array([np.datetime64(x) if len(x) == 10 and _ok_date(x) else np.datetime64("NaT") for x in ds],
                        "datetime64[D]")
        bad = np.isnat(days)
    bad |= np.isnat(days)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise IngestError(fname, int(lns[i]), f"DATE {cols[0][i]!r} is not YYYY-MM-DD", "YYYY-MM-DD")
    dtype = [x.strip() for x in cols[26]]
    status = [CSV_STATUS.get(x) for x in dtype]
    if None in status:
        i = status.index(None)
        raise IngestError(fname, int(lns[i]), f"F10.7_DATA_TYPE {dtype[i]!r} unknown", "OBS, INT, PRD or PRM")
    v = {h: to_float(cols[i], lns, fname, h, integer=h not in _FLOAT_FIELDS)
         for i, h in enumerate(hdr) if i not in (0, 26)}
    _check_increasing(days, lns, fname)
    out = {"date_utc": days, "status": status, "f107_data_type": dtype, **_columns_out(v, 0)}
    t = build_table(out, source, "celestrak_csv")
    counts = {s: status.count(s) for s in sws.STATUSES}
    start, end = _span(t)
    return ParseResult(tables={"space_weather": t}, warnings=[], object_id=None, time_start_utc=start,
                       time_end_utc=end, meta={"dialect": "csv", "status_counts": counts,
                                               "partition": "year", **sws.INGEST_META})


def _csv_columns_fast(text: str, hdr: list[str]):
    """All 31 columns as strings via pyarrow's CSV reader, when the file has no blank lines and parses
    cleanly; otherwise (None, None) and the caller takes the line-by-line path."""
    import pyarrow.csv as pacsv

    body = text.split("\n", 1)[1] if "\n" in text else ""
    if not body.strip() or "\n\n" in body.replace("\r", "") or body.rstrip("\r\n").endswith("\n"):
        return None, None
    try:
        t = pacsv.read_csv(io.BytesIO(text.encode()), read_options=pacsv.ReadOptions(autogenerate_column_names=False),
                           convert_options=pacsv.ConvertOptions(column_types={h: pa.string() for h in hdr},
                                                                strings_can_be_null=False))
    except (pa.ArrowInvalid, ValueError):
        return None, None
    if t.column_names != hdr:
        return None, None
    return [t.column(h).combine_chunks().to_pylist() if i in (0, 26) else t.column(h).combine_chunks()
            for i, h in enumerate(hdr)], np.arange(2, t.num_rows + 2)


def _ok_date(x: str) -> bool:
    try:
        _dt.date.fromisoformat(x)
        return True
    except ValueError:
        return False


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
    recs: list[str] = []
    rec_ln: list[int] = []
    rec_block: list[str] = []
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
                        if not 1900 <= issued.year <= 2261:   # the ns timestamps of the table end in 2262
                            issued = None
                            raise ValueError(s)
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
        if skipping or not s:
            continue
        if len(s) < 92 or len(s) > CSSI_LINE_CHARS:
            raise IngestError(fname, ln, f"record of {len(s)} characters in block {block}",
                              f"{CSSI_FORMAT}: 130 characters")
        recs.append(s.ljust(CSSI_LINE_CHARS))
        rec_ln.append(ln)
        rec_block.append(block)
        found[block] += 1
    if block or skipping:
        raise IngestError(fname, len(lines), f"file ends inside block {block or skipping} (truncated)",
                          f"END {block or skipping}")
    if "OBSERVED" not in found or not recs:
        raise IngestError(fname, len(lines), "no BEGIN OBSERVED block", "BEGIN OBSERVED ... END OBSERVED")
    for name, n in found.items():
        if name in declared and declared[name] != n:
            raise IngestError(fname, 0, f"NUM_{name}_POINTS says {declared[name]} but the block holds {n} "
                              "records (truncated or corrupted)", f"{declared[name]} records")
    lns = np.array(rec_ln)
    v = {nm: to_float([r[a:b] for r in recs], lns, fname, nm, integer=nm not in _FLOAT_FIELDS)
         for nm, a, b in _SLICES}
    days = _dates(v["year"], v["month"], v["day"], lns, fname)
    blk = np.array(rec_block)
    status = np.array([CSSI_BLOCKS[b] for b in rec_block], dtype=object)
    q = v["q"]
    obs = blk == "OBSERVED"
    unknown = obs & ~np.isnan(q) & ~np.isin(q, (0, 1, 2, 3, 4))
    if unknown.any():
        i = int(np.flatnonzero(unknown)[0])
        raise IngestError(fname, int(lns[i]), f"flux qualifier Q={int(q[i])} unknown", "0, 1, 2, 3 or 4")
    status[obs & np.isin(q, (2, 3, 4))] = "interpolated"
    flags = np.where(obs & (q == 1), "burst_adjusted", None)
    code = [None if np.isnan(x) else f"Q={int(x)}" for x in q]
    _check_increasing(days, lns, fname)
    out = {"date_utc": days, "status": status.tolist(), "f107_data_type": code, "flags": flags.tolist(),
           "issued_utc": [issued] * len(recs), **_columns_out(v, 1)}
    t = build_table(out, source, "celestrak_cssi")
    st = status.tolist()
    counts = {s: st.count(s) for s in sws.STATUSES}
    start, end = _span(t)
    return ParseResult(tables={"space_weather": t}, warnings=warnings, time_start_utc=start,
                       time_end_utc=end, meta={"dialect": "cssi", "status_counts": counts,
                                               "blocks": blocks_seen, "partition": "year", **sws.INGEST_META})
