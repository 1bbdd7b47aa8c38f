"""SP3-d writer (Hilla 2016, "The Extended Standard Product 3 Orbit Format (SP3-d)") for one satellite.

Used by the demo mission to write its GPS-like ephemerides in the real format. Positions are
Earth-fixed (ITRF) in km (F14.6), velocities in dm/s (F14.6), the clock bad-value ``999999.999999``;
epochs are labels in the named time system (``GPS`` by default). The file is re-read by
:mod:`pipeline.ingest.sp3` in the tests.
"""
from __future__ import annotations

import numpy as np

from ops import timescales as ts

_GPS_EPOCH = np.datetime64("1980-01-06T00:00:00", "ns")


def _epoch_fields(label: np.datetime64) -> tuple[int, int, int, int, int, float]:
    return _fields(np.datetime_as_string(label.astype("datetime64[ns]"), unit="ns"))


def _fields(s: str) -> tuple[int, int, int, int, int, float]:
    date, time = s.split("T")
    y, mo, d = (int(x) for x in date.split("-"))
    hh, mm, ss = time.split(":")
    return y, mo, d, int(hh), int(mm), float(ss)


def write_sp3d(sat_id: str, t_tt_s: np.ndarray, r_itrf_m: np.ndarray, v_itrf_mps: np.ndarray, *,
               time_system: str = "GPS", coord_sys: str = "IGS20", agency: str = "RGTO",
               comments: tuple[str, ...] = (), maneuver=None) -> str:
    """SP3-d text (``#dV``) for one satellite; ``sat_id`` is a 3-character id such as ``L99``.
    ``maneuver``: optional (N,) bool, the orbit-maneuver flag 'M' (P record column 79) of each epoch —
    set on the first epoch after (or at) a maneuver."""
    if len(sat_id) != 3:
        raise ValueError(f"SP3 satellite id must be 3 characters, got {sat_id!r}")
    t = np.asarray(t_tt_s, float)
    labels = ts.tt_s_to_labels(t, time_system)
    n = len(t)
    step = float(np.median(np.diff(t))) if n > 1 else 0.0
    y, mo, d, hh, mm, ss = _epoch_fields(labels[0])
    gps0 = ts.tt_s_to_labels(t[:1], "GPS")[0]
    sec_gps = (gps0 - _GPS_EPOCH) / np.timedelta64(1, "ns") / 1e9
    week, sow = int(sec_gps // 604800), sec_gps % 604800
    mjd = ts.mjd_from_labels(labels[:1])[0]
    lines = [
        f"#dV{y:4d} {mo:2d} {d:2d} {hh:2d} {mm:2d} {ss:11.8f} {n:7d} ORBIT {coord_sys:<5s} FIT  {agency:<4s}",
        f"## {week:4d} {sow:15.8f} {step:14.8f} {int(mjd):5d} {mjd - int(mjd):15.13f}",
        f"+    1   {sat_id}" + "  0" * 16,
    ]
    lines += ["+        " + "  0" * 17] * 4
    lines += ["++       " + "  0" * 17] * 5
    lines += [f"%c L  cc {time_system:<3s} ccc cccc cccc cccc cccc ccccc ccccc ccccc ccccc",
              "%c cc cc ccc ccc cccc cccc cccc cccc ccccc ccccc ccccc ccccc",
              "%f  1.2500000  1.025000000  0.00000000000  0.000000000000000",
              "%f  0.0000000  0.000000000  0.00000000000  0.000000000000000",
              "%i    0    0    0    0      0      0      0      0         0",
              "%i    0    0    0    0      0      0      0      0         0"]
    lines += [("/* " + c)[:80] for c in comments] or ["/* rgtops demo mission ephemeris"]
    man = np.zeros(n, bool) if maneuver is None else np.asarray(maneuver, bool).reshape(n)
    r_km = np.asarray(r_itrf_m, float) / 1e3
    v_dms = np.asarray(v_itrf_mps, float) * 10.0
    texts = np.datetime_as_string(np.asarray(labels).astype("datetime64[ns]"), unit="ns").tolist()  # one C call
    for k in range(n):
        y, mo, d, hh, mm, ss = _fields(texts[k])
        lines.append(f"*  {y:4d} {mo:2d} {d:2d} {hh:2d} {mm:2d} {ss:11.8f}")
        p = f"P{sat_id}{r_km[k, 0]:14.6f}{r_km[k, 1]:14.6f}{r_km[k, 2]:14.6f}{999999.999999:14.6f}"
        lines.append(p + " " * 18 + "M" if man[k] else p)
        lines.append(f"V{sat_id}{v_dms[k, 0]:14.6f}{v_dms[k, 1]:14.6f}{v_dms[k, 2]:14.6f}{999999.999999:14.6f}")
    lines.append("EOF")
    return "\n".join(lines) + "\n"
