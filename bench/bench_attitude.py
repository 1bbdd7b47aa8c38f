"""A day of 1 Hz command quaternions (issue 5 goal: under 0.5 s).

Run: ``.venv/bin/python bench/bench_attitude.py``. Measured in this process, best of 5, warm (EOP and
leap-second tables already loaded):
1. ``ops.attitude.compute_attitude`` for 86 400 epochs: Sun and β′, yaw regime timeline and yaw profile,
   GCRF→ITRF (60 s grid), geodetic orbit frame, roll/yaw body quaternions, composition — the goal;
2. its parts: Sun/β′, Earth orientation, orbit-frame DCM + quaternion;
3. the baseline in the same process: scipy ``Rotation`` building the same 86 400 quaternions from the
   orbit-frame DCMs and composing them with the roll/yaw rotations (no frames, no Sun);
4. the day's table → AEM text and quaternion load (writer + parse-back verification).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from ops import attitude as A  # noqa: E402
from ops import sun  # noqa: E402
from ops import timescales as ts  # noqa: E402

GOAL_S = 0.5
MU = 3.986004418e14


def best(fn, n=5):
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def states(t):
    a, inc, raan = 6968137.0, np.deg2rad(94.0), np.deg2rad(30.0)
    n = np.sqrt(MU / a**3)
    u = n * (t - t[0])
    p = np.stack([np.cos(u), np.sin(u), 0 * u], 1)
    q = np.stack([-np.sin(u), np.cos(u), 0 * u], 1)
    rot = np.array([[np.cos(raan), -np.sin(raan) * np.cos(inc), np.sin(raan) * np.sin(inc)],
                    [np.sin(raan), np.cos(raan) * np.cos(inc), -np.cos(raan) * np.sin(inc)],
                    [0.0, np.sin(inc), np.cos(inc)]])
    return a * p @ rot.T, a * n * q @ rot.T


def main() -> None:
    t0 = float(ts.utc_to_tt_s(np.array([np.datetime64("2025-10-01T00:00:00", "ns")]))[0])
    t = t0 + np.arange(86400.0)
    r, v = states(t)
    roll = np.deg2rad(300.0 / 3600.0) * np.sin(2 * np.pi * (t - t0) / 5800.0)
    A.compute_attitude(t[:1000], r[:1000], v[:1000], roll[:1000])  # warm: EOP and leap-second tables
    full = best(lambda: A.compute_attitude(t, r, v, roll))
    t_sun = best(lambda: sun.beta_prime_rad(t, r, v))
    t_eo = best(lambda: A.gcrf_to_itrf_matrices(t))
    g = A.gcrf_to_itrf_matrices(t)
    t_of = best(lambda: A.quat_from_dcm(A.orbit_frame_dcm(t, r, v, g)))
    m_o = A.orbit_frame_dcm(t, r, v, g)
    yaw = np.zeros(t.size)

    def scipy_baseline():
        ro = Rotation.from_matrix(m_o.transpose(0, 2, 1))
        rb = Rotation.from_euler("xz", np.stack([roll, yaw], 1))  # extrinsic x then z = intrinsic z∘x
        return (ro * rb).as_quat()

    t_base = best(scipy_baseline)
    print(f"day of 1 Hz quaternions (86 400): compute_attitude {full:.3f} s (goal < {GOAL_S} s: "
          f"{'met' if full < GOAL_S else 'NOT met'})")
    print(f"  parts: Sun + beta' {t_sun:.3f} s, GCRF->ITRF {t_eo:.3f} s, orbit frame + quaternion {t_of:.3f} s")
    print(f"  baseline scipy Rotation DCM->quaternion + composition only: {t_base:.3f} s "
          f"(ratio compute_attitude / baseline = {full / t_base:.2f})")

    from pipeline.config import load_mission
    from pipeline.stages.attitude import render_products

    att = A.compute_attitude(t, r, v, roll)
    cfg = load_mission()
    t_prod = best(lambda: render_products(att, cfg, "L99", "2025-10-01"), n=2)
    aem, load, msgs, ok = render_products(att, cfg, "L99", "2025-10-01")
    print(f"  products: AEM ({len(aem) / 1e6:.1f} MB) + quaternion load ({len(load) / 1e6:.2f} MB) written, parsed "
          f"back and verified in {t_prod:.2f} s; verified={ok}")
    for m in msgs:
        print(f"    {m}")


if __name__ == "__main__":
    main()
