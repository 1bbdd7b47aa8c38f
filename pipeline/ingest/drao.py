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

import numpy as np

from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile
from pipeline.ingest.celestrak_sw import _dates, build_table, to_float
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
    recs, lns = [], []
    for k in range(2, len(lines)):
        s = lines[k]
        if not s.strip():
            continue
        if len(s.rstrip()) > 90 or len(s.split()) != 7:
            raise IngestError(fname, k + 1, f"expected 7 fixed-width fields, got {len(s.split())}", HEADER)
        recs.append(s.ljust(90))
        lns.append(k + 1)
    if not recs:
        raise IngestError(fname, 3, "no flux readings after the header", HEADER)
    lns = np.array(lns)
    fld = {key: [r[a:b] for r in recs] for key, (a, b) in _SLICES.items()}
    for key, what, width in (("date", "fluxdate", 8), ("time", "fluxtime", 6)):
        bad = [i for i, x in enumerate(fld[key]) if not (x.strip().isdigit() and len(x.strip()) == width)]
        if bad:
            i = bad[0]
            raise IngestError(fname, int(lns[i]), f"{what} {fld[key][i].strip()!r} not "
                              f"{'YYYYMMDD' if key == 'date' else 'HHMMSS'}", HEADER)
    ymd = to_float(fld["date"], lns, fname, "fluxdate", integer=True).astype(np.int64)
    hms = to_float(fld["time"], lns, fname, "fluxtime", integer=True).astype(np.int64)
    day = _dates((ymd // 10000).astype(float), (ymd // 100 % 100).astype(float), (ymd % 100).astype(float),
                 lns, fname)
    hh, mm, ss = hms // 10000, hms // 100 % 100, hms % 100
    badt = (hh > 23) | (mm > 59) | (ss > 59)
    if badt.any():
        i = int(np.flatnonzero(badt)[0])
        raise IngestError(fname, int(lns[i]), f"fluxtime {fld['time'][i].strip()!r} not HHMMSS", HEADER)
    tod = (hh * 3600 + mm * 60 + ss).astype(float)
    jd = to_float(fld["jd"], lns, fname, "Julian date")
    obs = to_float(fld["obs"], lns, fname, "observed flux")
    adj = to_float(fld["adj"], lns, fname, "adjusted flux")
    to_float(fld["ursi"], lns, fname, "URSI flux")
    to_float(fld["carr"], lns, fname, "Carrington rotation")
    for name, v in (("Julian date", jd), ("observed flux", obs), ("adjusted flux", adj)):
        if np.isnan(v).any():
            i = int(np.flatnonzero(np.isnan(v))[0])
            raise IngestError(fname, int(lns[i]), f"{name} missing", HEADER + " (fixed columns)")
    oor = ~((obs > 0.0) & (obs < 10000.0))
    if oor.any():
        i = int(np.flatnonzero(oor)[0])
        raise IngestError(fname, int(lns[i]), f"observed flux {obs[i]} sfu out of range", "0 < F10.7 < 10000 sfu")
    dnum = day.astype(np.int64)
    key = dnum * 86400.0 + tod
    dk = np.diff(key)
    if (dk < 0).any():
        i = int(np.flatnonzero(dk < 0)[0]) + 1
        raise IngestError(fname, int(lns[i]), f"reading {fld['date'][i].strip()} {fld['time'][i].strip()} before "
                          "the previous one", "readings in increasing time order")
    repeated = lns[1:][dk == 0].tolist()
    jd_expect = 2440587.5 + dnum + tod / 86400.0
    jd_mismatch = lns[np.abs(jd - jd_expect) > 0.1].tolist()

    # group readings by day
    start = np.flatnonzero(np.r_[True, dnum[1:] != dnum[:-1]])
    stop = np.r_[start[1:], len(dnum)]
    udays = dnum[start]
    nread = stop - start
    gid = np.repeat(np.arange(len(start)), nread)
    # the reading nearest 20:00 UT (tie: the earlier one, then the first in the file)
    dist = np.abs(tod - DAILY_TIME_S)
    order = np.lexsort((np.arange(len(tod)), tod, dist, gid))
    sel = order[np.r_[True, gid[order][1:] != gid[order][:-1]]]
    # flare suspicion: > 1.5 × median of the day's other readings, or > 2 × the 27-day running median
    obs_l = obs.tolist()
    suspect = np.zeros(len(obs), bool)
    med = np.empty(len(start))
    for g, (a, b) in enumerate(zip(start.tolist(), stop.tolist())):
        vals = obs_l[a:b]
        med[g] = _median(vals)
        if b - a > 1:
            for j in range(a, b):
                others = vals[:j - a] + vals[j - a + 1:]
                if obs_l[j] > RATIO_OTHERS * _median(others):
                    suspect[j] = True
    running = _running_median(udays, med, RUNNING_DAYS)
    suspect |= obs > RATIO_RUNNING * np.repeat(running, nread)
    sel_susp = suspect[sel]
    other_susp = np.bincount(gid, weights=suspect.astype(float), minlength=len(start)) - sel_susp > 0
    flags = [(";".join(x for x, on in (("flare_suspect_selected", a), ("flare_suspect_other", b)) if on) or None)
             for a, b in zip(sel_susp.tolist(), other_susp.tolist())]
    meas = (day[sel].astype("datetime64[s]") + tod[sel].astype(np.int64).astype("timedelta64[s]"))
    out = {"date_utc": day[sel], "status": ["observed"] * len(sel), "f107_obs_sfu": obs[sel],
           "f107_adj_sfu": adj[sel], "f107_measurement_utc": meas.astype("datetime64[ns]"),
           "n_measurements": nread.tolist(), "flags": flags, "f107_data_type": ["DRAO"] * len(sel)}
    span_days = int(udays[-1] - udays[0]) + 1
    missing = span_days - len(udays)
    warnings = []
    d0, d1 = str(day[0]), str(day[-1])
    if missing:
        warnings.append(f"{missing} day(s) without a flux reading between {d0} and {d1}; no row for them")
    n_flag_sel, n_flag_other = int(sel_susp.sum()), int(other_susp.sum())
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
    start_t = np.datetime64(d0, "ns")
    end_t = np.datetime64(d1, "ns") + np.timedelta64(1, "D")
    return ParseResult(tables={"space_weather": t}, warnings=warnings, time_start_utc=start_t, time_end_utc=end_t,
                       meta={"readings": len(recs), "days": len(udays), "missing_days": missing,
                             "rule": "reading nearest 20:00 UT", "partition": "year", **sws.INGEST_META})


def _median(v: list) -> float:
    s = sorted(v)
    n = len(s)
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def _running_median(day_num: np.ndarray, med: np.ndarray, width: int) -> np.ndarray:
    """Centred running median over ``width`` calendar days of the daily medians (days without readings
    are skipped), evaluated at each day with readings."""
    half = width // 2
    dense = np.full(int(day_num[-1] - day_num[0]) + 1 + 2 * half, np.nan)
    dense[day_num - day_num[0] + half] = med
    win = np.lib.stride_tricks.sliding_window_view(dense, width)
    return np.nanmedian(win[day_num - day_num[0]], axis=1)
