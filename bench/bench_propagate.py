"""Propagation benchmark (issue 3): rgtops vs Orekit in the same process.

1. 1-day prediction, EGM2008 20×20 + Harris-Priester (n = 6) + Sun/Moon, output every 1 s.
2. 230 days, 8×8 + Harris-Priester + Sun/Moon, with ascending/descending node events.

Orekit (orekit-jpype 13.1, DP853 with position tolerance 1e-4 m and max step 120 s like ours) is timed
after a warm-up run so that JVM start and JIT are excluded; rgtops after its numba cache is loaded.
Orekit's 1 s output is taken from a generated ephemeris (its dense output), sampled in Java-side
calls from Python. Prints times, ratios (Orekit / rgtops: > 1 means rgtops is faster) and the agreement.

Run: ``.venv/bin/python bench/bench_propagate.py [--days 230] [--no-orekit]``
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from ops import propagator as P  # noqa: E402
from ops import timescales as ts  # noqa: E402


def _timeit(fn, repeat=1):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--days", type=float, default=230.0, help="length of the long run [days]")
    ap.add_argument("--no-orekit", action="store_true")
    args = ap.parse_args()
    from orekit_prop import frozen_state

    t0 = float(ts.utc_to_tt_s(np.datetime64("2025-10-01T00:00:00"))[0])
    r0, v0 = frozen_state(t0)
    sc = P.Spacecraft(970.0, 4.0, 2.2)
    full20 = P.ForceModel(degree=20, order=20, drag_model="harris_priester", hp_n=6, third_body=("sun", "moon"))
    full8 = P.ForceModel(degree=8, order=8, drag_model="harris_priester", hp_n=6, third_body=("sun", "moon"))
    # like-with-like for the long comparison: Orekit's H-P height definition (see tests/test_atmosphere.py)
    full8_ok = P.ForceModel(degree=8, order=8, drag_model="harris_priester", hp_n=6, third_body=("sun", "moon"),
                            hp_height="geocentric_ellipsoid")
    t1s = t0 + np.arange(0.0, 86400.0 + 0.5, 1.0)
    # warm-up (numba cache load, grids)
    P.propagate(t0, r0, v0, t1s[:10], full20, sc)
    P.propagate(t0, r0, v0, t1s[:10], full8, sc, events=["ascending_node"])

    print("== 1 day, 20x20 + Harris-Priester + Sun/Moon, 1 s output (86401 states) ==")
    t_rg, tr = _timeit(lambda: P.propagate(t0, r0, v0, t1s, full20, sc), repeat=3)
    print(f"rgtops numba DOP853 : {t_rg:.3f} s  ({tr.n_steps} steps)")
    t_sp, trs = _timeit(lambda: P.propagate(t0, r0, v0, t1s, full20, sc, integrator="scipy"))
    print(f"rgtops scipy DOP853 : {t_sp:.3f} s  (reference path; ratio scipy/numba {t_sp / t_rg:.1f})")
    print(f"   numba vs scipy    : max |dr| {np.linalg.norm(tr.r_m - trs.r_m, axis=1).max() * 1e3:.3f} mm")

    span = args.days * 86400.0
    print(f"== {args.days:g} days, 8x8 + Harris-Priester + Sun/Moon, node events ==")
    t_long, trl = _timeit(lambda: P.propagate(t0, r0, v0, [t0 + span], full8, sc,
                                               events=["ascending_node", "descending_node"]))
    print(f"rgtops numba DOP853 : {t_long:.2f} s  ({trl.n_steps} steps, {len(trl.events)} nodes)")

    if args.no_orekit:
        return 0
    from oracle import orekit
    from orekit_prop import orekit_propagator

    ok = orekit()
    from org.orekit.orbits import CartesianOrbit
    from org.orekit.propagation.events import EventsLogger, NodeDetector
    from org.orekit.propagation.events.handlers import ContinueOnEvent
    from org.orekit.utils import PVCoordinates

    def orekit_day():
        prop, _ = orekit_propagator(ok, t0, r0, v0, 20, 20, drag_hp_n=6, third_body=("sun", "moon"))
        gen = prop.getEphemerisGenerator()
        prop.propagate(ok.date(t0 + 86400.0))
        return gen.getGeneratedEphemeris()

    orekit_day()  # warm-up (JIT)
    t_ok, eph = _timeit(orekit_day, repeat=2)
    t = time.perf_counter()
    sample = t1s[::60]
    ro = np.array([ok.vec(eph.propagate(ok.date(float(x))).getPVCoordinates(ok.gcrf).getPosition()) for x in sample])
    t_sample = (time.perf_counter() - t) * 60.0   # extrapolated to all 86401 epochs
    d = np.linalg.norm(tr.r_m[::60] - ro, axis=1).max()
    print(f"Orekit propagate    : {t_ok:.3f} s  (+ ~{t_sample:.1f} s to sample its ephemeris at 1 s from Python)")
    print(f"   ratio Orekit/rgtops: {t_ok / t_rg:.1f} (propagation only), {(t_ok + t_sample) / t_rg:.1f} (with 1 s output)")
    print(f"   agreement          : max |dr| {d:.4f} m")

    def orekit_day_loose():
        prop, _ = orekit_propagator(ok, t0, r0, v0, 20, 20, drag_hp_n=6, third_body=("sun", "moon"),
                                    pos_tol_m=1.0, max_step_s=300.0)
        gen = prop.getEphemerisGenerator()
        st = prop.propagate(ok.date(t0 + 86400.0))
        return st

    orekit_day_loose()
    t_okl1, st1 = _timeit(orekit_day_loose, repeat=2)
    d1 = np.linalg.norm(ok.vec(st1.getPVCoordinates(ok.gcrf).getPosition()) - tr.r_m[-1])
    print(f"Orekit at dP = 1 m, max step 300 s: {t_okl1:.3f} s, |dr| at 24 h vs rgtops {d1:.3f} m; "
          f"ratio Orekit/rgtops {t_okl1 / t_rg:.1f}")

    def orekit_long():
        prop, mu = orekit_propagator(ok, t0, r0, v0, 8, 8, drag_hp_n=6, third_body=("sun", "moon"))
        orb = CartesianOrbit(PVCoordinates(ok.Vector3D(*map(float, r0)), ok.Vector3D(*map(float, v0))),
                             ok.gcrf, ok.date(t0), mu)
        logger = EventsLogger()
        prop.addEventDetector(logger.monitorDetector(
            NodeDetector(orb, ok.itrf).withThreshold(1e-7).withHandler(ContinueOnEvent())))
        st = prop.propagate(ok.date(t0 + span))
        return st, logger

    t_okl, (st, logger) = _timeit(orekit_long)
    rl = ok.vec(st.getPVCoordinates(ok.gcrf).getPosition())
    evs = list(logger.getLoggedEvents())
    print(f"Orekit propagate    : {t_okl:.2f} s  ({len(evs)} nodes)")
    print(f"   ratio Orekit/rgtops: {t_okl / t_long:.1f}")
    print(f"   final |dr| after {args.days:g} days: {np.linalg.norm(trl.r_m[0] - rl):.2f} m")
    n = min(len(evs), len(trl.events))
    dts = [abs(trl.events[k].t_tt_s - evs[k].getState().getDate().durationFrom(ok.date(0.0))) for k in range(n)]
    print(f"   node times: max |dt| {max(dts) * 1e3:.3f} ms over {n} nodes (first day {max(dts[:30]) * 1e6:.2f} us)")
    trk = P.propagate(t0, r0, v0, [t0 + span], full8_ok, sc, events=["ascending_node", "descending_node"])
    dts = [abs(trk.events[k].t_tt_s - evs[k].getState().getDate().durationFrom(ok.date(0.0))) for k in range(n)]
    print(f"   with Orekit's H-P height definition: final |dr| {np.linalg.norm(trk.r_m[0] - rl):.2f} m, "
          f"node times max |dt| {max(dts) * 1e3:.3f} ms")
    # the long-run difference is drag: Orekit's H-P height (r minus the ellipsoid radius along the
    # geocentric direction) vs our geodetic height changes ρ by up to 4e-5 (tests/test_atmosphere.py);
    # without drag the same 30-day comparison isolates gravity + Sun/Moon
    nod = P.ForceModel(degree=8, order=8, third_body=("sun", "moon"))
    t30 = t0 + 30 * 86400.0
    t_nd, trn = _timeit(lambda: P.propagate(t0, r0, v0, [t30], nod, sc))
    prop, _ = orekit_propagator(ok, t0, r0, v0, 8, 8, third_body=("sun", "moon"))
    t_okn, stn = _timeit(lambda: prop.propagate(ok.date(t30)))
    dn = np.linalg.norm(ok.vec(stn.getPVCoordinates(ok.gcrf).getPosition()) - trn.r_m[0])
    print(f"30 days 8x8 + Sun/Moon, no drag: rgtops {t_nd:.2f} s, Orekit {t_okn:.2f} s (ratio {t_okn / t_nd:.1f}), "
          f"final |dr| {dn:.3f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
