"""Maneuver planner speed: the analytic Lee et al. 1997 tools against a numerical baseline.

Run: ``.venv/bin/python bench/bench_maneuvers.py``. Measured in this process:
1. ``plan_maintenance`` (Lee section 4.2, Table 3/4 inputs), per call;
2. ``plan_acquisition`` (section 4.1, Table 1 inputs, 5 burns, non-linear refinement), per call;
3. ``size_burns`` for the five Table 2 burns, per call;
4. the baseline: one ``ops.propagator.propagate`` of a single revolution (J2 + constant drag) — what a
   purely numerical planner would pay per trial orbit; printed as the ratio to each analytic call.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from ops import maneuvers as mv  # noqa: E402
from ops.propagator import ForceModel, Spacecraft, propagate  # noqa: E402


def timeit(fn, n):
    fn()
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n


def main() -> None:
    inc = math.radians(98.127)
    dec = float(mv.decay_rate_mps(7063.27e3, 8.25, 400.0, 2.2, 1e-13))
    t_m = timeit(lambda: mv.plan_maintenance(7063.27e3, 0.0010486, inc, math.pi / 2, dec, 5000.0, 4800.0, 400.0,
                                             16.7, 180.0, mode="apsis"), 2000)
    t_a = timeit(lambda: mv.plan_acquisition(7055.76e3, 0.0025, math.radians(94), inc, -35e3, 7063.27e3, 0.0010486,
                                             math.pi / 2, 4.8e3, 5, 28, dec, 500.0, 16.7, 180.0), 20)
    t_b = timeit(lambda: mv.size_burns([1544, 1381, 2918, 1209, 322], 7055.76e3, 500.0, 16.7, 180.0), 2000)
    a = 7063.27e3
    r0 = np.array([a, 0.0, 0.0])
    v0 = math.sqrt(mv.MU_M3PS2 / a) * np.array([0.0, math.cos(inc), math.sin(inc)])
    fm = ForceModel.from_dict({"gravity": {"model": "j2"}, "drag": {"model": "constant", "density_kgpm3": 1e-13}})
    sc = Spacecraft(400.0, 8.25, 2.2)
    per = float(mv.nodal_period_s(a, inc))
    t0 = 6.0e8
    t_p = timeit(lambda: propagate(t0, r0, v0, np.array([t0 + per]), force=fm, spacecraft=sc), 5)
    print(f"plan_maintenance : {t_m * 1e6:9.1f} us/call   ({t_p / t_m:8.0f}x faster than one propagated rev)")
    print(f"plan_acquisition : {t_a * 1e3:9.2f} ms/call   ({t_p / t_a:8.1f}x)")
    print(f"size_burns (5)   : {t_b * 1e6:9.1f} us/call   ({t_p / t_b:8.0f}x)")
    print(f"baseline: propagate 1 rev (J2 + drag): {t_p * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
