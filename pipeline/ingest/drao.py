"""DRAO/NRCan Penticton ``fluxtable.txt``: F10.7 measured 1-6 times a day → one ``space_weather`` row a day.

Layout (fixed width, 90 characters, two header lines ``fluxdate fluxtime fluxjulian fluxcarrington
fluxobsflux fluxadjflux fluxursi`` and dashes): columns 1-10 date ``YYYYMMDD``, 13-22 time ``HHMMSS``
(UT), 25-36 Julian date, 39-52 Carrington rotation, 55-65 observed flux, 68-78 adjusted flux (1 AU),
81-90 URSI series D flux (0.9 × adjusted), all in sfu. Until 2007-06-05 the numbers are zero-padded
(``02453307.229``, ``000132.7``); afterwards the decimals vary (JD to 3 or 4 places, flux to 1 or 2).
The times move between 17/20/23 h and 18/20/22 h UT with some odd ones (``164420``).

Daily value rule: the reading **nearest 20:00 UT** (the standard local-noon Penticton measurement; on
a tie the earlier one). Its observed and adjusted flux go to ``f107_obs_sfu`` / ``f107_adj_sfu`` and its
time to ``f107_measurement_utc``; ``n_measurements`` counts the day's readings. Nothing is averaged.

Flare flagging (a day's values that disagree strongly): a reading is *suspect* when it exceeds 1.5 × the
median of the same day's other readings, or 2 × the 27-day running median (centred) of the daily
medians. ``flags`` gets ``flare_suspect_selected`` when the chosen reading is suspect and
``flare_suspect_other`` when another reading of the day is. Days with no reading (12 in the staged file)
produce no row; a warning lists how many. fluxdate/fluxtime define the day: a Julian date more than 0.1
day away from them (5 rows of the staged file are a day off) or a repeated date+time (the 1 645 sfu
reading of 2019-09-17 23:00) is kept and reported in a warning with its line numbers. An unparseable
field or a reading earlier than the previous one refuses the file with its line number.
"""
from __future__ import annotations

import datetime as _dt

import numpy as np

from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile
from pipeline.ingest.celestrak_sw import build_table
from schemas import space_weather as sws

FORMAT = "drao_fluxtable"
HEADER = "fluxdate    fluxtime    fluxjulian    fluxcarrington  fluxobsflux  fluxadjflux  fluxursi"
_SLICES = {"date": (0, 10), "time": (12, 22), "jd": (24, 36), "carr": (38, 52), "obs": (54, 65),
           "adj": (67, 78), "ursi": (80, 90)}
DAILY_TIME_S = 20 * 3600.0
RATIO_OTHERS = 1.5
RATIO_RUNNING = 2.0
RUNNING_DAYS = 27


def detect(head: bytes, name: str) -> bool:
    return head.lstrip().startswith(b"fluxdate") and b"fluxobsflux" in head[:200]


def _f(s: str, fname: str, ln: int, what: str) -> float:
    try:
        return float(s)
    except ValueError:
        raise IngestError(fname, ln, f"{what} {s.strip()!r} is not a number",
                          HEADER + " (fixed columns)") from None


def parse(data: bytes, source: SourceFile, options: IngestOptions | None = None) -> ParseResult:
    fname = source.name
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise IngestError(fname, line, "non-ASCII byte in a DRAO flux table (corrupted)", HEADER) from None
    lines = text.splitlines()
    if not lines or " ".join(lines[0].split()) != " ".join(HEADER.split()):
        raise IngestError(fname, 1, "not a DRAO fluxtable header", HEADER)
    if len(lines) < 2 or set(lines[1].strip()) - {"-", " "}:
        raise IngestError(fname, 2, "second line should be the dashed ruler", "---------- ----------")
    days: dict[_dt.date, list] = {}
    order: list[_dt.date] = []
    prev_t = None
    n_readings = 0
    jd_mismatch: list[int] = []
    repeated: list[int] = []
    for k in range(2, len(lines)):
        ln = k + 1
        s = lines[k]
        if not s.strip():
            continue
        p = s.ljust(90)
        if len(s.rstrip()) > 90 or len(p[0:90].split()) != 7:
            raise IngestError(fname, ln, f"expected 7 fixed-width fields, got {len(s.split())}",
                              HEADER)
        fld = {key: p[a:b] for key, (a, b) in _SLICES.items()}
        ds, ts = fld["date"].strip(), fld["time"].strip()
        try:
            d = _dt.datetime.strptime(ds, "%Y%m%d").date()
            hh, mm, ss = int(ts[0:2]), int(ts[2:4]), int(ts[4:6])
            if len(ts) != 6 or hh > 23 or mm > 59 or ss > 59:
                raise ValueError
        except ValueError:
            raise IngestError(fname, ln, f"date/time {ds!r} {ts!r} not YYYYMMDD HHMMSS", HEADER) from None
        tod_s = hh * 3600 + mm * 60 + ss
        jd = _f(fld["jd"], fname, ln, "Julian date")
        jd_expect = 2440587.5 + (d - _dt.date(1970, 1, 1)).days + tod_s / 86400.0
        if abs(jd - jd_expect) > 0.1:
            jd_mismatch.append(ln)
        obs = _f(fld["obs"], fname, ln, "observed flux")
        adj = _f(fld["adj"], fname, ln, "adjusted flux")
        _f(fld["ursi"], fname, ln, "URSI flux")
        if not (0.0 < obs < 10000.0):
            raise IngestError(fname, ln, f"observed flux {obs} sfu out of range", "0 < F10.7 < 10000 sfu")
        t = (d, tod_s)
        if prev_t is not None and t < prev_t:
            raise IngestError(fname, ln, f"reading {ds} {ts} before the previous one",
                              "readings in increasing time order")
        if t == prev_t:
            repeated.append(ln)
        prev_t = t
        if d not in days:
            days[d] = []
            order.append(d)
        days[d].append((tod_s, obs, adj))
        n_readings += 1
    if not order:
        raise IngestError(fname, 3, "no flux readings after the header", HEADER)

    med = np.array([np.median([r[1] for r in days[d]]) for d in order])
    running = _running_median(order, med, RUNNING_DAYS)
    out = {k: [] for k in ("date_utc", "status", "f107_obs_sfu", "f107_adj_sfu", "f107_measurement_utc",
                           "n_measurements", "flags", "f107_data_type")}
    n_flag_sel = n_flag_other = 0
    for j, d in enumerate(order):
        rs = days[d]
        sel = min(range(len(rs)), key=lambda i: (abs(rs[i][0] - DAILY_TIME_S), rs[i][0]))
        suspect = []
        for i, r in enumerate(rs):
            others = [q[1] for m, q in enumerate(rs) if m != i]
            bad = bool(others) and r[1] > RATIO_OTHERS * float(np.median(others))
            bad = bad or (np.isfinite(running[j]) and r[1] > RATIO_RUNNING * running[j])
            suspect.append(bad)
        flags = []
        if suspect[sel]:
            flags.append("flare_suspect_selected")
            n_flag_sel += 1
        if any(s for i, s in enumerate(suspect) if i != sel):
            flags.append("flare_suspect_other")
            n_flag_other += 1
        tod = rs[sel][0]
        out["date_utc"].append(d)
        out["status"].append("observed")
        out["f107_obs_sfu"].append(rs[sel][1])
        out["f107_adj_sfu"].append(rs[sel][2])
        out["f107_measurement_utc"].append(_dt.datetime(d.year, d.month, d.day, tzinfo=_dt.timezone.utc)
                                           + _dt.timedelta(seconds=tod))
        out["n_measurements"].append(len(rs))
        out["flags"].append(";".join(flags) or None)
        out["f107_data_type"].append("DRAO")
    span_days = (order[-1] - order[0]).days + 1
    missing = span_days - len(order)
    warnings = []
    if missing:
        warnings.append(f"{missing} day(s) without a flux reading between {order[0]} and {order[-1]}; "
                        "no row for them")
    if n_flag_sel or n_flag_other:
        warnings.append(f"flare-suspect readings: {n_flag_sel} day(s) with the selected reading suspect, "
                        f"{n_flag_other} with another reading suspect (flagged, not averaged)")
    if jd_mismatch:
        warnings.append(f"{len(jd_mismatch)} reading(s) whose Julian date is > 0.1 day from fluxdate+fluxtime "
                        f"(lines {', '.join(map(str, jd_mismatch[:8]))}{' ...' if len(jd_mismatch) > 8 else ''}); "
                        "fluxdate/fluxtime used")
    if repeated:
        warnings.append(f"{len(repeated)} reading(s) repeat the previous date and time (lines "
                        f"{', '.join(map(str, repeated[:8]))}); kept as separate readings of that day")
    t = build_table(out, source, "drao")
    start = np.datetime64(order[0], "ns")
    end = np.datetime64(order[-1], "ns") + np.timedelta64(1, "D")
    return ParseResult(tables={"space_weather": t}, warnings=warnings, time_start_utc=start, time_end_utc=end,
                       meta={"readings": n_readings, "days": len(order), "missing_days": missing,
                             "rule": "reading nearest 20:00 UT", "partition": "year", **sws.INGEST_META})


def _running_median(order: list, med: np.ndarray, width: int) -> np.ndarray:
    """Centred running median over ``width`` calendar days (days without readings are skipped)."""
    ords = np.array([d.toordinal() for d in order])
    half = width // 2
    lo = np.searchsorted(ords, ords - half, side="left")
    hi = np.searchsorted(ords, ords + half, side="right")
    return np.array([np.median(med[a:b]) for a, b in zip(lo, hi)])
