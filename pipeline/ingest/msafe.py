"""NASA MSFC "MSAFE" monthly solar-activity forecast (``Jan2011F10.txt``: "TABLE 3 ESTIMATES OF 13-MONTH
SMOOTH SOLAR ACTIVITY"): decimal-year time, month name, F10.7 (sfu) and Ap at the 95 %, 50 % and 5 %
percentiles.

Decision: **ingested** as ``predicted_monthly`` rows of source ``msafe`` at the **50 % level**, dated on
the 1st of the named month (the decimal year ``2010.5003`` is the start of July 2010; the two are checked
against each other). The 13-month smoothed F10.7 is both the daily and the 81-day value
(``f107_obs_sfu`` = ``f107_obs_ctr81_sfu``), Ap goes to ``ap_daily``; flag ``smoothed_13month_p50``. The
95 % and 5 % levels are not stored (rgtops' density models take one value; a campaign can scale F10.7).
"""
from __future__ import annotations

import datetime as _dt
import re

import numpy as np

from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile
from pipeline.ingest.celestrak_sw import build_table
from schemas import space_weather as sws

FORMAT = "msafe_monthly"
TITLE = "ESTIMATES OF 13-MONTH SMOOTH SOLAR ACTIVITY"
ROW = "yyyy.ffff MON f107_95 f107_50 f107_5 ap_95 ap_50 ap_5"
MONTHS = ["JAN", "FEB", "MAR", "APR", "MAY", "JUN", "JUL", "AUG", "SEP", "OCT", "NOV", "DEC"]
_ROW_RE = re.compile(r"^\s*(\d{4}\.\d+)\s+([A-Z]{3})((?:\s+-?\d+(?:\.\d*)?){6})\s*$")


def detect(head: bytes, name: str) -> bool:
    return TITLE.encode() in head[:400]


def parse(data: bytes, source: SourceFile, options: IngestOptions | None = None) -> ParseResult:
    fname = source.name
    try:
        lines = data.decode("ascii").splitlines()
    except UnicodeDecodeError as e:
        raise IngestError(fname, data[:e.start].count(b"\n") + 1, "non-ASCII byte (corrupted)", ROW) from None
    if not any(TITLE in s for s in lines[:3]):
        raise IngestError(fname, 1, "not an MSAFE monthly forecast table", TITLE)
    out = {k: [] for k in ("date_utc", "status", "f107_obs_sfu", "f107_obs_ctr81_sfu", "ap_daily", "flags",
                           "f107_data_type")}
    in_body = False
    for k, s in enumerate(lines):
        ln = k + 1
        if "PERCENTILE" in s or "95.0%" in s or TITLE in s or "CYCLE" in s or "TIME" in s:
            if in_body:
                raise IngestError(fname, ln, "header text inside the table body", ROW)
            continue
        if not s.strip():
            continue
        m = _ROW_RE.match(s)
        if not m:
            raise IngestError(fname, ln, f"row not understood: {s.strip()[:60]!r}", ROW)
        in_body = True
        yf, mon = float(m.group(1)), m.group(2)
        if mon not in MONTHS:
            raise IngestError(fname, ln, f"month {mon!r} unknown", "JAN ... DEC")
        vals = [float(x) for x in m.group(3).split()]
        if not all(np.isfinite(vals + [yf])) or not 1900.0 <= yf < 2200.0:  # 9e999 reads as inf
            raise IngestError(fname, ln, f"value not finite or year out of range: {s.strip()[:60]!r}", ROW)
        year, mi = int(yf), MONTHS.index(mon)
        if abs((yf - year) * 12.0 - mi) > 0.5:
            raise IngestError(fname, ln, f"decimal year {yf} is not the start of {mon} {year}",
                              f"{year + mi / 12:.4f} for {mon}")
        out["date_utc"].append(_dt.date(year, mi + 1, 1))
        out["status"].append("predicted_monthly")
        out["f107_obs_sfu"].append(vals[1])
        out["f107_obs_ctr81_sfu"].append(vals[1])
        out["ap_daily"].append(vals[4])
        out["flags"].append("smoothed_13month_p50")
        out["f107_data_type"].append("MSAFE50")
    if not out["date_utc"]:
        raise IngestError(fname, len(lines), "no forecast rows", ROW)
    d = out["date_utc"]
    for i in range(1, len(d)):
        if d[i] <= d[i - 1]:
            raise IngestError(fname, 0, f"month {d[i]} does not follow {d[i - 1]}", "increasing months")
    t = build_table(out, source, "msafe")
    return ParseResult(tables={"space_weather": t}, warnings=["MSAFE forecast: 50 % level stored; 95 %/5 % "
                                                              "levels not stored"],
                       time_start_utc=np.datetime64(d[0], "ns"), time_end_utc=np.datetime64(d[-1], "ns"),
                       meta={"months": len(d), "level": "50%", "partition": "year", **sws.INGEST_META})
