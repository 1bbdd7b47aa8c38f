"""Benchmark: the day's 1 Hz roll profile against a 1 Hz reference track (86 400 epochs × 86 401 track
points) and the polynomial fits. Plain python: ``.venv/bin/python bench/bench_roll.py``.

Baseline (same process): the naive method — for each epoch, the pointer of *every* track point and the
sign change nearest the satellite (O(N·M)) — timed on a sample of epochs and scaled to the day.
Goal (issue 4): the whole day's roll profile in under 1 s on one core.
"""
from __future__ import annotations

import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from ops import frames, polyfit  # noqa: E402
from ops import timescales as ts  # noqa: E402
from ops.roll import roll_geometry, roll_profile  # noqa: E402
from ops.scenarios import glas_scenario  # noqa: E402


def naive(geo, track, k_idx):
    out = np.empty(k_idx.size)
    for n, k in enumerate(k_idx):
        p = (track - geo.rho_m[k]) @ geo.x_o[k]
        ch = np.flatnonzero((p[:-1] <= 0) & (p[1:] > 0))
        d = np.linalg.norm(track[ch] - geo.rho_m[k], axis=1)
        j = ch[np.argmin(d)]
        f = p[j] / (p[j] - p[j + 1])
        g = track[j] + f * (track[j + 1] - track[j])
        c = g - geo.rho_m[k]
        out[n] = np.arctan2(-c @ geo.y_o[k], c @ geo.n[k])
    return out


def main():
    t0, t1 = ts.utc_day_bounds_tt_s("2025-10-01")
    a = time.perf_counter()
    sc = glas_scenario(t0, 86400.0, 1.0)
    print(f"scenario (two 24 h propagations, {sc.force}): {time.perf_counter() - a:.2f} s")
    t, r, v, track = sc.t_tt_s[:-1], sc.r_cur_gcrf_m[:-1], sc.v_cur_gcrf_mps[:-1], sc.track_itrf_m
    roll_profile(t[:100], r[:100], v[:100], track[:200])           # numba warm-up (cached compile)
    best = {}
    for name, fn in (
        ("frames (GCRF->ITRF matrices)", lambda: frames.gcrf_to_itrf_matrix(t)),
        ("roll profile incl. frames", lambda: roll_profile(t, r, v, track)),
        ("roll profile, matrices given", lambda: roll_profile(t, r, v, track, gcrf_to_itrf=sc.gcrf_to_itrf[:-1])),
    ):
        dt = []
        for _ in range(3):
            a = time.perf_counter()
            fn()
            dt.append(time.perf_counter() - a)
        best[name] = min(dt)
        print(f"{name:34s} {min(dt):7.3f} s  ({t.size} epochs x {track.shape[0]} track points)")
    geo = roll_geometry(t, r, v, sc.gcrf_to_itrf[:-1])
    k = np.linspace(0, t.size - 1, 300).astype(int)
    a = time.perf_counter()
    naive(geo, track, k)
    per = (time.perf_counter() - a) / k.size
    base = per * t.size
    print(f"{'naive O(N*M) baseline (scaled)':34s} {base:7.1f} s  ({per * 1e3:.2f} ms/epoch on {k.size} epochs)")
    print(f"speed-up of the moving window over the naive search: {base / best['roll profile incl. frames']:.0f}x; "
          f"goal < 1 s: {'met' if best['roll profile incl. frames'] < 1.0 else 'NOT met'}")
    y = roll_profile(t, r, v, track, gcrf_to_itrf=sc.gcrf_to_itrf[:-1]).roll_arcsec
    for method in ("lsq", "minimax"):
        a = time.perf_counter()
        segs = polyfit.fit_fixed(t, y, t0, t1, 4320.0, 7, method=method)
        dtf = time.perf_counter() - a
        print(f"fixed 20 x 7 ({method:7s}): {dtf:6.3f} s, max {polyfit.set_errors(segs, t, y)[0]:.3f} arcsec")
    a = time.perf_counter()
    ar = polyfit.fit_adaptive(t, y, 1.0, end_tt_s=t1)
    print(f"adaptive (tol 1 arcsec): {time.perf_counter() - a:6.2f} s, order {ar.order}, {len(ar.segments)} segments, "
          f"{ar.n_coefficients} coefficients (fixed: 160), max {polyfit.set_errors(ar.segments, t, y)[0]:.3f} arcsec")


if __name__ == "__main__":
    main()
