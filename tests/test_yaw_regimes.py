"""Yaw regimes follow the GLAS memo's four β′ cases (seed 002, "Pointing at Targets of Opportunity",
step 4) on a year-long β′ history, with hysteresis and no regime shorter than the minimum dwell.

The β′ history is built from the Sun of ops.sun and the orbit plane of the demo orbit (590 km,
94° inclination) whose node drifts at the J2 secular rate (Vallado 2013 eq. 9-41:
dΩ/dt = −1.5 n J2 (R/p)² cos i) — a realistic history that crosses every boundary.
"""
from __future__ import annotations

import functools

import numpy as np
import pytest

from ops import attitude as A
from ops import sun, timescales as ts
from pipeline.config import load_mission

CFG = load_mission()["attitude"]
T0 = float(ts.utc_to_tt_s(np.array([np.datetime64("2025-10-01T00:00:00", "ns")]))[0])


@functools.lru_cache(maxsize=2)
def _year_history(step_s=600.0):
    mu, j2, re = 3.986004418e14, 1.08262668e-3, 6378137.0
    a, inc = re + 590e3, np.deg2rad(94.0)
    n = np.sqrt(mu / a**3)
    raan_rate = -1.5 * n * j2 * (re / a) ** 2 * np.cos(inc)
    t = T0 + np.arange(0.0, 365.25 * 86400.0, step_s)
    raan = np.deg2rad(90.0) + raan_rate * (t - T0)
    h = np.stack([np.sin(inc) * np.sin(raan), -np.sin(inc) * np.cos(raan), np.cos(inc) + 0 * raan], 1)
    r = np.stack([np.cos(raan), np.sin(raan), 0 * raan], 1) * a
    v = np.cross(h, r) / a * 7.56e3
    return t, sun.beta_prime_deg(t, r, v)


def _reference_rule(t, b, thr, hyst, dwell):
    """The documented rule, sample by sample (a plain loop, independent of the vectorized code)."""
    def case(x):
        return 0 if x <= -thr else 1 if x < 0 else 2 if x < thr else 3
    bounds = {0: (-np.inf, -thr), 1: (-thr, 0.0), 2: (0.0, thr), 3: (thr, np.inf)}
    code, last = case(b[0]), -np.inf
    out = []
    for tk, bk in zip(t, b):
        lo, hi = bounds[code]
        if (bk > hi + hyst or bk < lo - hyst) and tk >= last + dwell:
            code, last = case(bk), tk
        out.append(code)
    return np.array(out)


def test_year_history_follows_memo_cases_with_dwell():
    thr, hyst, dwell = CFG["yaw_beta_threshold_deg"], CFG["hysteresis_deg"], CFG["min_dwell_s"]
    t, b = _year_history()
    tl = A.yaw_regime_timeline(t, b, thr, hyst, dwell)
    print(f"\nbeta' over the year {b.min():.1f}..{b.max():.1f} deg; {len(tl.switches)} switches: "
          + ", ".join(f"{s['from']}->{s['to']}" for s in tl.switches))
    assert b.min() < -thr and b.max() > thr  # the history exercises all four cases
    assert set(tl.names) == set(A.REGIMES)
    # the rule exactly as documented (independent loop)
    assert np.array_equal(tl.codes, _reference_rule(t, b, thr, hyst, dwell))
    # the memo's case holds except within the hysteresis band plus the dwell lag of a boundary
    rate = np.abs(np.diff(b) / np.diff(t)).max()
    band = hyst + rate * dwell + 1e-9
    raw = A.regime_codes_raw(b, thr)
    dist = np.min(np.abs(b[:, None] - np.array([-thr, 0.0, thr])[None, :]), axis=1)
    bad = (tl.codes != raw) & (dist > band)
    print(f"max |dbeta'/dt| {rate * 86400:.3f} deg/day -> allowed lag band {band:.3f} deg; "
          f"{np.count_nonzero(tl.codes != raw)} of {t.size} samples inside it")
    assert not bad.any()
    # yaw of each case (memo step 4)
    for name, yaw in (("neg_high", 90.0), ("neg_low", 180.0), ("pos_low", 0.0), ("pos_high", -90.0)):
        assert np.all(tl.yaw_deg[tl.names == name] == yaw)
    # no regime shorter than the dwell (the first and last runs are cut by the window)
    sw_t = np.array([s["epoch_tt_s"] for s in tl.switches])
    assert np.all(np.diff(sw_t) >= dwell)
    assert len(tl.switches) >= 3


def test_hovering_beta_does_not_flip():
    t = T0 + np.arange(0.0, 3 * 86400.0, 10.0)
    b = 32.0 + 0.4 * np.sin(2 * np.pi * t / 5800.0)  # hovering ±0.4 deg about the boundary
    assert len(A.yaw_regime_timeline(t, b, 32.0, 0.5, 0.0).switches) == 0  # hysteresis alone holds it
    flips = A.yaw_regime_timeline(t, b, 32.0, 0.0, 0.0).switches
    assert len(flips) > 50  # without hysteresis or dwell the boundary flips every half orbit
    held = A.yaw_regime_timeline(t, b, 32.0, 0.0, 86400.0).switches
    assert np.all(np.diff([s["epoch_tt_s"] for s in held]) >= 86400.0)
    assert len(held) <= 3


def test_history_from_previous_day_is_honoured():
    t = T0 + np.arange(0.0, 86400.0, 60.0)
    b = np.full(t.size, 10.0)  # memo case pos_low
    tl = A.yaw_regime_timeline(t, b, 32.0, 0.5, 86400.0, initial_regime="pos_high",
                               last_switch_tt_s=T0 - 43200.0)
    # still inside the dwell of yesterday's switch for 12 h, then pos_low
    j = tl.switches[0]["index"]
    assert tl.switches[0]["epoch_tt_s"] == pytest.approx(T0 + 43200.0)
    assert np.all(tl.names[:j] == "pos_high") and np.all(tl.names[j:] == "pos_low")
    with pytest.raises(ValueError, match="unknown yaw regime"):
        A.yaw_regime_timeline(t, b, initial_regime="sideways")


def test_yaw_slew_rate_and_end_value():
    t = T0 + np.arange(0.0, 4000.0, 1.0)
    b = np.where(t < T0 + 1000.0, 10.0, -10.0)  # pos_low (0 deg) -> neg_low (180 deg)
    tl = A.yaw_regime_timeline(t, b, 32.0, 0.5, 0.0)
    yaw = A.yaw_profile_deg(t, tl, CFG["max_slew_rate_degps"])
    rate = np.abs(np.diff(np.unwrap(np.deg2rad(yaw)))) / np.diff(t)
    assert np.degrees(rate).max() <= CFG["max_slew_rate_degps"] + 1e-9
    assert yaw[0] == 0.0 and yaw[-1] == 180.0
    # the slew takes 180 / rate seconds
    done = np.argmax(yaw == 180.0)
    assert t[done] - (T0 + 1000.0) == pytest.approx(180.0 / CFG["max_slew_rate_degps"], abs=1.0)


def test_day_by_day_equals_one_run():
    """The stage runs one day at a time, passing the last regime and the last change of the previous
    day (pipeline.stages.attitude.history_from_table); with the default dwell (1 day) that gives the
    same timeline as one run over the whole span."""
    import pyarrow as pa

    from pipeline.stages.attitude import history_from_table

    thr, hyst, dwell = CFG["yaw_beta_threshold_deg"], CFG["hysteresis_deg"], CFG["min_dwell_s"]
    t, b = _year_history()  # 600 s: 144 samples a day
    per_day = 144
    first = A.yaw_regime_timeline(t, b, thr, hyst, dwell).switches[0]["index"]
    start = (first // per_day - 30) * per_day
    t, b = t[start: start + 60 * per_day], b[start: start + 60 * per_day]  # 60 days around a change
    whole = A.yaw_regime_timeline(t, b, thr, hyst, dwell)
    assert len(whole.switches) >= 1
    hist, codes = {}, []
    for d in range(60):
        sl = slice(d * per_day, (d + 1) * per_day)
        tl = A.yaw_regime_timeline(t[sl], b[sl], thr, hyst, dwell, hist.get("regime"), hist.get("last_switch_tt_s"))
        codes.append(tl.codes)
        hist = history_from_table(pa.table({"epoch_tt_s": t[sl], "regime": list(tl.names)}))
    assert np.array_equal(np.concatenate(codes), whole.codes)


def test_yaw_slew_continues_across_the_day_boundary():
    from pipeline.stages.attitude import history_from_table
    import pyarrow as pa

    t = T0 + np.arange(0.0, 2000.0, 1.0)
    b = np.where(t < T0 + 900.0, 10.0, -10.0)  # pos_low -> neg_low at 900 s: a 360 s half turn
    rate = CFG["max_slew_rate_degps"]
    whole = A.yaw_profile_deg(t, A.yaw_regime_timeline(t, b, 32.0, 0.5, 0.0), rate)
    cut = 1000  # the "day" ends 100 s into the slew
    tl1 = A.yaw_regime_timeline(t[:cut], b[:cut], 32.0, 0.5, 0.0)
    y1 = A.yaw_profile_deg(t[:cut], tl1, rate)
    hist = history_from_table(pa.table({"epoch_tt_s": t[:cut], "regime": list(tl1.names), "yaw_deg": y1}))
    assert hist["regime"] == "neg_low" and 0.0 < hist["yaw_deg"] < 180.0
    tl2 = A.yaw_regime_timeline(t[cut:], b[cut:], 32.0, 0.5, 0.0, hist["regime"], hist["last_switch_tt_s"])
    y2 = A.yaw_profile_deg(t[cut:], tl2, rate, hist["yaw_deg"], hist["yaw_epoch_tt_s"])
    assert np.abs(np.concatenate([y1, y2]) - whole).max() < 1e-9
