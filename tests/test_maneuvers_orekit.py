"""Lee et al. 1997 drift model (eqs. 1-3) and decay (eq. 14) against Orekit numerical propagation.

Orekit (tests/oracle.py, tests/orekit_prop.py) propagates the Lee Table 3 orbit (mean elements turned
osculating with ops.elements.mean_to_osculating, J2 first order) with a J2-only field; the node times
and ITRF longitudes of the Orekit trajectory give the nodal period (eq. 2) and the ground-track shift
per revolution (eq. 1) that the analytic model predicts, and two runs 100 m apart in mean SMA give the
drift slope dS/da of eq. 12 that sizes every maintenance burn.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from ops import elements, geodesy
from ops import maneuvers as mv
from ops.nodes import find_nodes


@pytest.mark.slow
@pytest.mark.xdist_group("orekit")
def test_lee_eqs_1_2_vs_orekit_j2():
    from oracle import orekit
    from orekit_prop import orekit_propagator, run

    ok = orekit()   # an Orekit or Java error fails the test: Orekit is a locked test dependency
    a, e, inc, w = 7063.270e3, 0.0010486, math.radians(98.127), math.radians(90.0)   # Lee Table 3
    mean = elements.Nonsingular(np.array([a]), np.array([e * math.cos(w)]), np.array([e * math.sin(w)]),
                                np.array([inc]), np.array([0.3]), np.array([-0.2]))
    r0, v0 = elements.mean_to_osculating(mean)
    t0 = 600_000_000.0
    prop, _mu = orekit_propagator(ok, t0, r0.reshape(3), v0.reshape(3), degree=2, order=0)
    t = t0 + np.arange(0.0, 86400.0 + 1, 30.0)
    r, v = run(ok, prop, t)
    nc = find_nodes(t, r, v)
    ta = nc.t_tt_s[nc.ascending]
    lon = nc.lon_deg[nc.ascending]
    p_ore = float(np.mean(np.diff(ta)))
    s_ore = -float(np.mean(geodesy.wrap_lon_deg(np.diff(lon))))            # westward shift per rev, deg
    p_lee = float(mv.nodal_period_s(a, inc))
    s_lee = math.degrees(float(mv.track_shift_rad_per_rev(a, e, inc)))
    ds_m = float(geodesy.equatorial_arc_m(s_ore - s_lee))
    print(f"\nnodal period: Orekit {p_ore:.4f} s, Lee eq. 2 {p_lee:.4f} s (diff {p_ore - p_lee:+.4f} s); "
          f"shift per rev: Orekit {s_ore:.6f} deg, eq. 1 {s_lee:.6f} deg (diff {ds_m:+.2f} m/rev)")
    # eq. 2 drops the O(e²) and J2·e terms and the mean elements are first order in J2: 0.05 s of
    # period is 3.6 m/rev of shift and ~8 m of SMA
    assert abs(p_ore - p_lee) < 0.05
    # eq. 3 is the first-order J2 node rate; the numerical node rate of this orbit is 0.46 % slower
    # (the J2² secular terms), which is ~30 m/rev of shift (an offset of ~50 m in the "ideal" mean
    # SMA, which the planner from a prediction does not use: it measures the drift and uses the slope)
    assert abs(ds_m) < 40.0
    # the slope dS/da of eq. 12 against a second Orekit run 100 m higher (mean SMA)
    mean.a_m = np.array([a + 100.0])
    r1, v1 = elements.mean_to_osculating(mean)
    prop1, _ = orekit_propagator(ok, t0, r1.reshape(3), v1.reshape(3), degree=2, order=0)
    rr, vv = run(ok, prop1, t)
    n1 = find_nodes(t, rr, vv)
    s1 = -float(np.mean(geodesy.wrap_lon_deg(np.diff(n1.lon_deg[n1.ascending]))))
    slope_ore = float(geodesy.equatorial_arc_m(s1 - s_ore)) / 100.0          # m/rev per m of SMA
    slope_lee = mv.RE_M * mv.linearize_drift(a, e, inc).dS_da_rad_per_rev_per_m
    print(f"drift slope: Orekit {slope_ore:.5f}, eq. 12 {slope_lee:.5f} (m/rev)/m")
    # 0.2 % of the slope (measured 2e-5): Table 4's bias, cycle and ΔV scale with it
    assert slope_ore == pytest.approx(slope_lee, rel=0.002)
