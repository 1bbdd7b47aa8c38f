"""GFZ Potsdam ``Kp_ap_Ap_SN_F107`` files (``Kp_ap_Ap_SN_F107_since_YYYY.txt`` and the nowcast file;
the same layout): one ``space_weather`` row per UT day.

Layout (the file's own header, 40 lines starting with ``#``; ``Kp_ap_Ap_SN_F107_format.txt``):
``YYYY MM DD days days_m Bsr dB Kp1..Kp8 ap1..ap8 Ap SN F10.7obs F10.7adj D`` — blank separated, fixed
length. Missing data are ``-1.000`` (Kp), ``-1`` (ap, Ap, SN) and ``-1.0`` (F10.7): all become nulls.
``D`` is kept in ``kp_definitive_code`` (0 Kp and SN preliminary, 1 Kp definitive, 2 Kp and SN
definitive). F10.7 here is the DRAO local-noon value. Status ``observed`` (the nowcast's incomplete last
day keeps its nulls and is flagged ``incomplete``). ``days`` (days since 1932-01-01) is checked against the
date; a mismatch refuses the file.
"""
from __future__ import annotations

import datetime as _dt

import numpy as np

from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile
from pipeline.ingest.celestrak_sw import build_table
from schemas import space_weather as sws

FORMAT = "gfz_kp_ap"
COLUMNS = ("YYYY MM DD days days_m Bsr dB Kp1 Kp2 Kp3 Kp4 Kp5 Kp6 Kp7 Kp8 ap1 ap2 ap3 ap4 ap5 ap6 ap7 ap8 "
           "Ap SN F10.7obs F10.7adj D")
_EPOCH_1932 = _dt.date(1932, 1, 1)


def detect(head: bytes, name: str) -> bool:
    h = head[:8000]
    return h.startswith(b"#") and (b"Kp_ap_Ap_SN_F107" in h or (
        b"GFZ German Research Centre for Geosciences" in h and b"three-hour index Kp" in h))


def parse(data: bytes, source: SourceFile, options: IngestOptions | None = None) -> ParseResult:
    fname = source.name
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise IngestError(fname, data[:e.start].count(b"\n") + 1, "undecodable byte (corrupted file)",
                          COLUMNS) from None
    out = {k: [] for k in ("date_utc", "status", "f107_obs_sfu", "f107_adj_sfu", "ap_daily", *sws.AP_3H_COLS,
                           *sws.KP_3H_COLS, "kp_sum", "sunspot_number", "bartels_rotation",
                           "kp_definitive_code", "flags", "f107_data_type")}
    prev = None
    n_missing = 0
    for k, raw in enumerate(text.splitlines()):
        ln = k + 1
        s = raw.strip()
        if not s or s.startswith("#"):
            continue
        f = s.split()
        if len(f) != 28:
            raise IngestError(fname, ln, f"{len(f)} fields instead of 28 (truncated or corrupted line)", COLUMNS)
        try:
            d = _dt.date(int(f[0]), int(f[1]), int(f[2]))
            days = int(f[3])
            kp = [float(x) for x in f[7:15]]
            ap = [int(x) for x in f[15:23]]
            apd, sn = int(f[23]), int(f[24])
            fobs, fadj = float(f[25]), float(f[26])
            dflag = int(f[27])
            bsr = int(f[5])
        except (ValueError, OverflowError) as e:
            raise IngestError(fname, ln, f"field not a number ({e})", COLUMNS) from None
        ints = [days, bsr, apd, sn, *ap]
        if not all(map(np.isfinite, kp + [fobs, fadj])) or any(abs(v) > 2**31 - 1 for v in ints):
            raise IngestError(fname, ln, "field not finite or out of range (NaN, inf, beyond int32)", COLUMNS)
        if any(v != -1.0 and not 0.0 <= v <= 9.0 for v in kp):      # Kp is 0 .. 9 (-1: missing)
            raise IngestError(fname, ln, "Kp out of 0..9", "Kp1..Kp8 in 0.000 .. 9.000, -1.000 missing")
        if any(v != -1.0 and not 0.0 <= v < 1.0e4 for v in (fobs, fadj)):
            raise IngestError(fname, ln, "F10.7 out of range", "F10.7obs/F10.7adj in 0 .. 10000 sfu, -1.0 missing")
        if (d - _EPOCH_1932).days != days:
            raise IngestError(fname, ln, f"days={days} does not match the date {d} "
                              f"(expected {(d - _EPOCH_1932).days})", "days since 1932-01-01")
        if prev is not None and d <= prev:
            raise IngestError(fname, ln, f"date {d} does not follow {prev}", "one line per day, increasing")
        if dflag not in (0, 1, 2):
            raise IngestError(fname, ln, f"D flag {dflag} unknown", "0, 1 or 2")
        prev = d

        def miss(v, marker):
            return None if v == marker else v

        kpn = [miss(v, -1.0) for v in kp]
        apn = [None if v == -1 else float(v) for v in ap]
        row_missing = any(v is None for v in kpn + apn) or apd == -1 or fobs == -1.0
        n_missing += row_missing
        out["date_utc"].append(d)
        out["status"].append("observed")
        out["f107_obs_sfu"].append(miss(fobs, -1.0))
        out["f107_adj_sfu"].append(miss(fadj, -1.0))
        out["ap_daily"].append(None if apd == -1 else float(apd))
        for i in range(8):
            out[f"ap_3h_{i + 1}"].append(apn[i])
            out[f"kp_3h_{i + 1}"].append(kpn[i])
        out["kp_sum"].append(None if any(v is None for v in kpn) else float(np.sum(kpn)))
        out["sunspot_number"].append(None if sn == -1 else sn)
        out["bartels_rotation"].append(bsr)
        out["kp_definitive_code"].append(dflag)
        out["flags"].append("incomplete" if row_missing else None)
        out["f107_data_type"].append(f"D={dflag}")
    if not out["date_utc"]:
        raise IngestError(fname, 0, "no data lines after the # header", COLUMNS)
    warnings = []
    if n_missing:
        warnings.append(f"{n_missing} day(s) with missing values (-1 markers stored as nulls)")
    t = build_table(out, source, "gfz")
    start = np.datetime64(out["date_utc"][0], "ns")
    end = np.datetime64(out["date_utc"][-1], "ns") + np.timedelta64(1, "D")
    return ParseResult(tables={"space_weather": t}, warnings=warnings, time_start_utc=start, time_end_utc=end,
                       meta={"days": t.num_rows, "partition": "year", **sws.INGEST_META,
                             "d_flags": sorted(set(out["kp_definitive_code"]))})
