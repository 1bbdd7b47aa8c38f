"""Benchmark: ephemeris interpolation and node search (ops.interpolation, ops.nodes).

Run: ``.venv/bin/python bench/bench_nodes.py``. Prints wall times and the ratio to baselines measured in
the same process:
- interpolation: 86 400 queries (1 s) on a 60 s table — our 6-point Hermite vs scipy's piecewise-cubic
  ``CubicHermiteSpline`` (cheaper and far less accurate: the error of each is printed too);
- node search on the Sentinel-3A SP3 (9.1 days, 60 s): ``find_nodes`` (vectorized safeguarded Newton)
  vs a per-node ``scipy.optimize.brentq`` on the same Hermite interpolant and ITRF transform.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ops import frames  # noqa: E402
from ops.interpolation import hermite  # noqa: E402
from ops.nodes import find_nodes  # noqa: E402

S3A = ROOT.parent / "shared/data/ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"


def best(fn, n=3):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), out


def kepler(t, a=7.0e6, inc=np.radians(98.0)):
    n = np.sqrt(3.986004418e14 / a ** 3)
    c, s = np.cos(n * t), np.sin(n * t)
    return (a * np.stack([c, s * np.cos(inc), s * np.sin(inc)], 1),
            a * n * np.stack([-s, c * np.cos(inc), c * np.sin(inc)], 1))


def main():
    from scipy.interpolate import CubicHermiteSpline
    from scipy.optimize import brentq

    t = np.arange(0.0, 86400.0 + 60, 60.0)
    r, v = kepler(t)
    tq = np.arange(0.0, 86400.0, 1.0)
    rq, _ = kepler(tq)
    t_ours, (rh, _) = best(lambda: hermite(t, r, v, tq, 6))
    t_base, rs = best(lambda: CubicHermiteSpline(t, r, v, axis=0)(tq))
    print(f"interpolation, 86400 queries: Hermite-6 {t_ours:.3f} s (max error {np.abs(rh - rq).max():.1e} m); "
          f"scipy cubic Hermite {t_base:.3f} s (max error {np.abs(rs - rq).max():.1e} m); "
          f"time ratio {t_ours / t_base:.1f}")

    from pipeline.ingest.service import read_ephemeris_file

    e = read_ephemeris_file(S3A)
    t_nodes, n = best(lambda: find_nodes(e.t_tt_s, e.r_gcrf_m, e.v_gcrf_mps))

    def baseline():
        z = frames.transform_position(e.t_tt_s, e.r_gcrf_m, "GCRF", "ITRF")[:, 2]
        k = np.nonzero(np.sign(z[:-1]) != np.sign(z[1:]))[0]

        def f(tt):
            rr, vv = hermite(e.t_tt_s, e.r_gcrf_m, e.v_gcrf_mps, np.array([tt]), 6)
            return frames.transform_position(np.array([tt]), rr, "GCRF", "ITRF")[0, 2]
        return np.array([brentq(f, e.t_tt_s[i], e.t_tt_s[i + 1], xtol=1e-7) for i in k])

    t_b, roots = best(baseline, 1)
    print(f"node search, Sentinel-3A 9.1 days ({len(n)} nodes): find_nodes {t_nodes:.3f} s; per-node brentq "
          f"{t_b:.3f} s; ratio {t_nodes / t_b:.3f}; max |dt| between them {np.abs(roots - n.t_tt_s).max() * 1e6:.2f} us")


if __name__ == "__main__":
    main()
