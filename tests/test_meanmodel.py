"""The analytical mean-element model (ops.meanmodel) against the seed papers' published numbers.

- TMLA (seed 000) Table 5 runs 6-9 (DLONG 23.0775680 deg, i 97.0116 deg, e ~ 0) with Figure 14's mean
  SMA of 6759.62 km (../shared/reference/seed_tables.md, "The mean SMA paired with runs 3-4 is
  6759.62 km (Figure 14)"): our mean SMA for that DLONG within 0.5 km (issue 3 done-when).
- Lee et al. (seed 001) Table 4, all three density rows: decay -5.5 / -20.8 / -56.0 m/day from eq. 14
  with Table 3's spacecraft (mean SMA 7063.270 km, 8.25 m^2, 400 kg, Cd 2.2).
- Secular J2 rates of the model against Orekit's Eckstein-Hechler propagator (J2 only) over 1 day.
"""
from __future__ import annotations

import numpy as np
import pytest

from ops.elements import J2_EARTH, MU_EARTH_M3PS2, RE_EARTH_M, Nonsingular
from ops.meanmodel import (dlong_deg, drag_decay_rate_mps, node_longitude_drift_deg, propagate_mean,
                           sma_for_dlong_m)


def test_tmla_table5_dlong_pairs_with_figure14_mean_sma():
    i = np.radians(97.0116)                    # Table 5, runs 6-9
    a = sma_for_dlong_m(23.0775680, i, 1e-5)   # Table 5 run 6: DLONG, e 0.00001
    print(f"mean SMA for DLONG 23.0775680 deg: {a / 1e3:.3f} km (TMLA Figure 14: 6759.62 km), "
          f"difference {(a / 1e3 - 6759.62) * 1e3:.0f} m")
    # done-when: within 0.5 km. The remaining ~250 m is the paper's unstated constants (Re 6378.14 km,
    # J2, mean vs osculating i) — first-order theories differ by tens of m in mean a.
    assert abs(a / 1e3 - 6759.62) < 0.5
    assert abs(dlong_deg(a, i, 1e-5) - 23.0775680) < 1e-9
    # runs 3-4 DLONG 23.0762551 (5.8 km spacing) must pair with a lower orbit: dS/da = 3S/(2a)
    a34 = sma_for_dlong_m(23.0762551, i)
    assert np.isclose(a - a34, (23.0775680 - 23.0762551) / (1.5 * 23.0775680 / a), rtol=0.02)
    # a 100 m lower orbit drifts east relative to the grid
    assert node_longitude_drift_deg(a - 100.0, i, 0.0, 23.0775680) > 0


@pytest.mark.parametrize("rho, decay_mpd", [(2.63e-14, -5.5), (1.00e-13, -20.8), (2.69e-13, -56.0)])
def test_lee_table4_decay_rates(rho, decay_mpd):
    d = drag_decay_rate_mps(7063.270e3, rho, 2.2, 8.25, 400.0) * 86400.0
    # Lee Table 4 prints 0.1 m/day
    assert abs(d - decay_mpd) < 0.05 + 1e-9


def test_propagate_mean_decay_is_eq14_integrated():
    m0 = Nonsingular(np.array(7063.270e3), np.array(0.0), np.array(1.0486e-3), np.radians(98.127),
                     np.array(0.0), np.array(0.0))
    tr = propagate_mean(0.0, m0, np.array([0.0, 41 * 86400.0]), cd=2.2, area_m2=8.25, mass_kg=400.0,
                        density_kgpm3=2.63e-14)
    # Lee Table 4, minimum density: -5.5 m/day over the 41-day cycle = -225.5 m (rate nearly constant)
    da = tr.elements.a_m[-1] - tr.elements.a_m[0]
    print(f"41-day mean SMA change at minimum density: {da:.1f} m")
    assert abs(da - (-5.5 * 41)) < 0.05 * 41


@pytest.mark.oracle
@pytest.mark.xdist_group("orekit")
def test_secular_rates_vs_orekit_numerical_j2():
    """Mean model (J2 secular rates) vs Orekit's numerical propagator with J2OnlyPerturbation (same mu,
    Re, J2, pole = GCRF z) over 1 day; both ends reduced to mean elements by ops.elements (checked
    against Orekit's Eckstein-Hechler means in test_elements)."""
    from oracle import orekit

    ok = orekit()
    from org.hipparchus.ode.nonstiff import DormandPrince853Integrator
    from org.orekit.forces.gravity import J2OnlyPerturbation
    from org.orekit.orbits import CartesianOrbit, OrbitType
    from org.orekit.propagation import SpacecraftState
    from org.orekit.propagation.numerical import NumericalPropagator

    from ops.elements import keplerian_to_cartesian, osculating_to_mean

    r0, v0 = keplerian_to_cartesian(6968e3, 1.2e-3, np.radians(94.0), 0.5, np.radians(90.0), 0.3)
    orbit = CartesianOrbit(ok.PVCoordinates(ok.Vector3D(*map(float, r0)), ok.Vector3D(*map(float, v0))),
                           ok.gcrf, ok.date(8e8), MU_EARTH_M3PS2)
    prop = NumericalPropagator(DormandPrince853Integrator(1e-3, 300.0, 1e-9, 1e-12))
    prop.setOrbitType(OrbitType.CARTESIAN)
    prop.setInitialState(SpacecraftState(orbit))
    prop.addForceModel(J2OnlyPerturbation(MU_EARTH_M3PS2, RE_EARTH_M, J2_EARTH, ok.gcrf))
    pv = prop.propagate(ok.date(8e8 + 86400.0)).getPVCoordinates(ok.gcrf)
    r1, v1 = ok.vec(pv.getPosition()), ok.vec(pv.getVelocity())
    m0 = osculating_to_mean(r0[None], v0[None])
    m1 = osculating_to_mean(r1[None], v1[None])
    tr = propagate_mean(8e8, m0, np.array([8e8 + 86400.0]))
    el = tr.elements
    d_raan = np.degrees(np.angle(np.exp(1j * (el.raan_rad[0] - m1.raan_rad[0]))))
    d_alpha = np.degrees(np.angle(np.exp(1j * (el.u_rad[0] - m1.u_rad[0]))))
    d_e = np.hypot(el.ex[0] - m1.ex[0], el.ey[0] - m1.ey[0])
    print(f"1 day, J2 mean model vs Orekit numerical J2 (averaged): dRAAN {d_raan:.2e} deg, "
          f"dalpha {d_alpha:.2e} deg ({np.radians(d_alpha) * 6968e3:.0f} m), |de| {d_e:.2e}, "
          f"da {el.a_m[0] - m1.a_m[0]:.2f} m")
    # first-order secular rates omit the O(J2^2) secular terms: ~2e-6 of the u rate (over 1 day, 5400 deg
    # of argument of latitude: < 0.02 deg), but ~1e-3 of the RAAN rate near i = 94 deg where the
    # first-order term has the small factor cos i (Brouwer's second-order term ~ J2 (Re/p)^2 x O(1)
    # relative): < 1e-3 deg/day (the node moves 0.47 deg/day here); mean a is conserved under J2
    assert abs(d_raan) < 1e-3
    assert abs(d_alpha) < 0.02
    assert d_e < 2e-5
    assert abs(el.a_m[0] - m1.a_m[0]) < 1.0
    # Brouwer's second-order secular rates (J4 = 0 here, as in the truth) close the RAAN gap
    el2 = propagate_mean(8e8, m0, np.array([8e8 + 86400.0]), theory="brouwer", j4=0.0).elements
    d_raan2 = np.degrees(np.angle(np.exp(1j * (el2.raan_rad[0] - m1.raan_rad[0]))))
    d_alpha2 = np.degrees(np.angle(np.exp(1j * (el2.u_rad[0] - m1.u_rad[0]))))
    print(f"  Brouwer second order: dRAAN {d_raan2:.2e} deg, dalpha {d_alpha2:.2e} deg")
    # what is left is the O(J2^2) difference between averaged and Brouwer mean a (~1e-6 of n): RAAN
    # measured ~2e-6 deg/day; 2e-5 deg/day keeps a 10x margin, 50x below the first-order gap
    assert abs(d_raan2) < 2e-5
    assert abs(d_alpha2) < abs(d_alpha)


def test_sentinel3a_dlong_and_mean_sma_consistent(data_dir):
    """Real orbit: Sentinel-3A (27-day / 385-rev repeat). The observed mean node shift per revolution
    equals 360*27/385 deg, and the mean SMA the model pairs with it agrees with the orbit-averaged mean
    SMA of the DORIS states (ops.elements) — the same pairing as the TMLA test, on real data."""
    from pipeline.ingest.service import read_ephemeris_file

    from ops.elements import osculating_to_mean, osculating_to_mean_true_equator
    from ops.nodes import find_nodes

    e = read_ephemeris_file(data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3")
    n = find_nodes(e.t_tt_s, e.r_gcrf_m, e.v_gcrf_mps)
    lon = np.radians(n.lon_deg[n.ascending])
    observed = float(np.degrees(-np.diff(np.unwrap(lon))).mean())
    idx = np.arange(0, len(e), 97)                 # ~135 states spread over the 9 days
    m = osculating_to_mean_true_equator(e.t_tt_s[idx], e.r_gcrf_m[idx], e.v_gcrf_mps[idx])
    a_avg, inc, ecc = m.a_m.mean(), m.i_rad.mean(), m.e.mean()
    a_model = sma_for_dlong_m(observed, inc, ecc)
    a_brouwer = sma_for_dlong_m(observed, inc, ecc, theory="brouwer")
    mg = osculating_to_mean(e.r_gcrf_m[idx], e.v_gcrf_mps[idx])        # about the GCRF pole instead
    a_gcrf = sma_for_dlong_m(observed, mg.i_rad.mean(), mg.e.mean()) - mg.a_m.mean()
    print(f"Sentinel-3A: observed DLONG {observed:.7f} deg (repeat grid {360 * 27 / 385:.7f}); mean SMA "
          f"averaged {a_avg / 1e3:.3f} km (true equator), from DLONG {a_model / 1e3:.3f} km (first order, "
          f"{a_model - a_avg:+.0f} m), {a_brouwer / 1e3:.3f} km (Brouwer, {a_brouwer - a_avg:+.0f} m); "
          f"with GCRF-pole elements the first-order pairing is off by {a_gcrf:+.0f} m")
    # the ground track is controlled to the 385-rev grid: over 130 revs the mean shift is exact to
    # ~1 km / 130 revs / 111 km per deg ~ 7e-5 deg
    assert abs(observed - 360 * 27 / 385) < 1e-4
    # about the true equator the pairing holds to tens of m (first order omits J2^2/J4 secular terms,
    # ~1e-6 of n, ~10-30 m of a; the averaged mean a carries the tesseral terms' ~4 m scatter);
    # 100 m is 5x below what the 0.1 deg precession tilt of the GCRF pole costs (~180 m)
    assert abs(a_model - a_avg) < 100.0 and abs(a_brouwer - a_avg) < 100.0
    assert abs(a_gcrf) > abs(a_model - a_avg)
