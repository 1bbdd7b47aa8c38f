"""The analytical mean-element model (ops.meanmodel) against the seed papers' published numbers.

- TMLA (seed 000) Table 5 runs 3-4 (DLONG 23.0762551 deg, i 97.0116 deg, e ~ 0) with Figure 14's mean
  SMA of 6759.62 km (../shared/reference/seed_tables.md, "The mean SMA paired with runs 3-4 is
  6759.62 km (Figure 14)"): our mean SMA for that DLONG within metres, checked against a first-order
  J2 formula written in this file; ``ops.repeat``'s design path is the same computation at equal
  inclination, and its 92 m lower SMA is entirely its Sun-synchronous inclination (96.962 deg).
- Lee et al. (seed 001) Table 4, all three density rows: decay -5.5 / -20.8 / -56.0 m/day from eq. 14
  with Table 3's spacecraft (mean SMA 7063.270 km, 8.25 m^2, 400 kg, Cd 2.2).
- Secular J2 rates of the model against Orekit's Eckstein-Hechler propagator (J2 only) over 1 day.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ops.elements import J2_EARTH, MU_EARTH_M3PS2, RE_EARTH_M, Nonsingular
from ops.meanmodel import (dlong_deg, drag_decay_rate_mps, node_longitude_drift_deg, propagate_mean,
                           sma_for_dlong_m)


MU_M3PS2, RE_M, OMEGA_E_RADPS = 3.986004418e14, 6378137.0, 7.292115146706979e-5   # EGM2008 GM, Re; IERS ωe


def _dlong_first_order_deg(a_m, i_rad, e, re_m=RE_M, we_radps=OMEGA_E_RADPS):
    """DLONG = (ωe − Ω̇)·P_nodal [deg], P_nodal = 2π/(Ṁ + ω̇), first-order J2 secular rates (Vallado 4th
    ed. eq. 9-41): Ω̇ = −3/2 n J2 (Re/p)² cos i, ω̇ = 3/4 n J2 (Re/p)² (4 − 5 sin²i),
    Ṁ = n + 3/4 n J2 (Re/p)² √(1−e²)(2 − 3 sin²i). Written here, independent of ops/."""
    n = math.sqrt(MU_M3PS2 / a_m ** 3)
    k = 0.75 * n * J2_EARTH * (re_m / (a_m * (1 - e * e))) ** 2
    s2 = math.sin(i_rad) ** 2
    node, argp, mdot = -2 * k * math.cos(i_rad), k * (4 - 5 * s2), n + k * math.sqrt(1 - e * e) * (2 - 3 * s2)
    return math.degrees((we_radps - node) * 2 * math.pi / (argp + mdot))


def _sma_first_order_m(dlong, i_rad, e, **kw):
    return brentq(lambda a: _dlong_first_order_deg(a, i_rad, e, **kw) - dlong, 6.6e6, 6.9e6, xtol=1e-6)


def test_tmla_table5_runs34_dlong_pairs_with_figure14_mean_sma():
    """TMLA Table 5 runs 3-4 (DLONG 23.0762551 deg, i 97.0116 deg, e 0.000001 / 0.001398): Figure 14's
    mean SMA 6759.62 km. Truth: the paper, and the first-order formula above (not ops/)."""
    i = math.radians(97.0116)                        # Table 5, runs 3-9
    a = sma_for_dlong_m(23.0762551, i, 1e-5)
    a_ref = _sma_first_order_m(23.0762551, i, 1e-5)
    print(f"mean SMA for DLONG 23.0762551 deg: {a / 1e3:.4f} km (TMLA Figure 14: 6759.62 km, printed to "
          f"10 m), difference {a - 6759.62e3:.1f} m; independent formula {a_ref / 1e3:.4f} km")
    # measured 3.8 m below the paper: Figure 14 prints 6759.62 km (±5 m of rounding); the remainder is
    # TMLA's unstated Re/J2. 8 m = 2x the measured difference.
    assert abs(a - 6759.62e3) < 8.0
    assert abs(a - a_ref) < 1e-3                       # same theory, same constants: measured 2e-9 m
    assert abs(dlong_deg(a, i, 1e-5) - 23.0762551) < 1e-9
    # Figure 14 pairs with runs 3-4, not runs 6-9 (DLONG 23.0775680): that orbit is 256 m higher,
    # dS/da = 3S/(2a) gives the same 256 m within 2 %.
    a69 = sma_for_dlong_m(23.0775680, i, 1e-5)
    assert np.isclose(a69 - a, (23.0775680 - 23.0762551) / (1.5 * 23.0762551 / a), rtol=0.02)
    assert abs(a69 - 6759.62e3) > 200.0
    # a 100 m lower orbit drifts east relative to the grid
    assert node_longitude_drift_deg(a - 100.0, i, 0.0, 23.0762551) > 0


def test_repeat_design_path_is_meanmodel_at_equal_inclination():
    """``ops.repeat`` (the design path: R = 78, k = 5, 5.8 km spacing → DLONG 23.0762551) and
    ``ops.meanmodel.sma_for_dlong_m`` are one computation: at the design's own inclination they agree
    to < 0.2 m (measured 9 cm, from ops.repeat's constants: Re 6378136.3 m vs 6378137 m, ωe rounded to
    7.292115e-5). The design gives 6759.524 km, 92 m below Table 5's i = 97.0116 deg, because it solves
    the Sun-synchronous inclination (96.962 deg): at fixed DLONG, Δa = −(∂DL/∂i)/(∂DL/∂a)·Δi, computed
    here with the independent first-order formula, reproduces the 92 m to < 1 m."""
    from ops import repeat as rp

    cand = [c for c in rp.design_repeat(6000.0, 200.0, (300e3, 400e3), (78, 78))
            if c.days == 5 and c.direction == "eastward"]
    assert len(cand) == 1
    c = cand[0]
    assert abs(c.dlong_deg - 23.0762551) < 1e-7        # Table 5 prints 1e-7 deg
    i_sso = math.radians(c.inclination_deg)
    # the design's inclination is Sun-synchronous: independent Ω̇ = 2π / tropical year (365.2421897 d)
    n = math.sqrt(rp.MU_M3PS2 / c.mean_sma_m ** 3)
    node = -1.5 * n * J2_EARTH * (rp.RE_GRAV_M / c.mean_sma_m) ** 2 * math.cos(i_sso)
    assert abs(node / (2 * math.pi / (365.2421897 * 86400.0)) - 1.0) < 1e-9
    # one computation: meanmodel at the design's inclination and constants gives the design's SMA
    a_mm_same = sma_for_dlong_m(c.dlong_deg, i_sso, 0.0, re_m=rp.RE_GRAV_M, omega_earth_radps=rp.OMEGA_EARTH_RADPS)
    assert abs(a_mm_same - c.mean_sma_m) < 1e-3        # measured 8e-9 m
    a_mm = sma_for_dlong_m(c.dlong_deg, i_sso, 0.0)   # meanmodel's own constants
    print(f"design {c.mean_sma_m / 1e3:.4f} km at i {c.inclination_deg:.5f} deg; meanmodel at that i "
          f"{a_mm / 1e3:.4f} km ({a_mm - c.mean_sma_m:+.3f} m)")
    assert abs(a_mm - c.mean_sma_m) < 0.2               # 2x the measured 9 cm (the constants' difference)
    assert abs(_sma_first_order_m(c.dlong_deg, i_sso, 0.0, re_m=rp.RE_GRAV_M, we_radps=rp.OMEGA_EARTH_RADPS)
               - c.mean_sma_m) < 1e-3
    # the 92 m: Table 5's inclination vs the Sun-synchronous one, at the same DLONG
    i5 = math.radians(97.0116)
    gap = sma_for_dlong_m(c.dlong_deg, i5, 0.0) - a_mm
    h = 1e-6
    d_di = (_dlong_first_order_deg(a_mm, i_sso + h, 0.0) - _dlong_first_order_deg(a_mm, i_sso - h, 0.0)) / (2 * h)
    d_da = (_dlong_first_order_deg(a_mm + 1.0, i_sso, 0.0) - _dlong_first_order_deg(a_mm - 1.0, i_sso, 0.0)) / 2.0
    predicted = -d_di / d_da * (i5 - i_sso)
    print(f"SMA at i 97.0116 deg minus design: {gap:.2f} m; linearised -dDL/di / dDL/da * di: {predicted:.2f} m")
    assert 85.0 < gap < 100.0                           # measured 91.8 m
    assert abs(gap - predicted) < 1.0                   # measured 0.02 m (linearisation)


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
