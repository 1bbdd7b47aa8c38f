"""Elements (ops.elements): round trips and J2 mean elements against Orekit's Eckstein-Hechler theory.

- Cartesian -> Keplerian -> Cartesian and Cartesian -> nonsingular -> Cartesian to round-off, including
  e = 0 (nonsingular) and the Vallado example 2-6 state (Vallado, Fundamentals of Astrodynamics, 4th ed.,
  example 2-5/2-6: r = [6524.834, 6862.875, 6448.296] km, v = [4.901327, 5.533756, -1.976341] km/s,
  p = 11067.790 km, e = 0.83285, i = 87.87 deg, RAAN = 227.89 deg, argp = 53.38 deg, nu = 92.335 deg).
- Mean elements vs Orekit's EcksteinHechlerPropagator.computeMeanOrbit with J2 only (c30..c60 = 0), the
  mean theory ../shared/ORACLE.md calls reliable for near-circular orbits; and mean -> osculating ->
  mean closes.
"""
from __future__ import annotations

import numpy as np
import pytest

from ops.elements import (J2_EARTH, MU_EARTH_M3PS2, RE_EARTH_M, cartesian_to_keplerian,
                          cartesian_to_nonsingular, j2_secular_rates, keplerian_to_cartesian,
                          mean_to_osculating, nodal_period_s, nonsingular_to_cartesian,
                          osculating_to_mean, u_mean_to_true, u_true_to_mean)


def test_vallado_example_2_5():
    mu = 398600.4418e9
    r = np.array([6524.834, 6862.875, 6448.296]) * 1e3
    v = np.array([4.901327, 5.533756, -1.976341]) * 1e3
    k = cartesian_to_keplerian(r, v, mu)
    p = k.a_m * (1 - k.e ** 2)
    # the book prints 5-6 significant digits: tolerances are half a unit of its last digit
    assert abs(p / 1e3 - 11067.790) < 0.01
    assert abs(k.e - 0.83285) < 1e-5
    assert abs(np.degrees(k.i_rad) - 87.870) < 1e-3
    assert abs(np.degrees(k.raan_rad) - 227.89) < 0.01
    assert abs(np.degrees(k.argp_rad) - 53.38) < 0.01
    assert abs(np.degrees(k.nu_rad) - 92.335) < 1e-3
    r2, v2 = keplerian_to_cartesian(k.a_m, k.e, k.i_rad, k.raan_rad, k.argp_rad, k.nu_rad, mu)
    assert np.abs(r2 - r).max() < 1e-6 and np.abs(v2 - v).max() < 1e-9


def test_round_trips_vectorized_including_circular():
    """Round trips of ops.elements, and the forward conversion against an independent one written here
    (perifocal position/velocity rotated by R3(-Ω) R1(-i) R3(-ω), Vallado 4th ed. algorithm 10) with the
    elements recovered by vis-viva and the eccentricity vector, so a shared sign error cannot cancel."""
    rng = np.random.default_rng(7)
    N = 500
    a = rng.uniform(6.7e6, 4.2e7, N)
    e = np.concatenate([np.zeros(50), rng.uniform(0, 0.3, N - 50)])
    i = rng.uniform(0.05, np.pi - 0.05, N)
    O, w, nu = (rng.uniform(0, 2 * np.pi, N) for _ in range(3))
    r, v = keplerian_to_cartesian(a, e, i, O, w, nu)
    # independent forward conversion
    mu = MU_EARTH_M3PS2
    p = a * (1 - e * e)
    rr = p / (1 + e * np.cos(nu))
    r_pqw = np.stack([rr * np.cos(nu), rr * np.sin(nu), 0 * nu], -1)
    v_pqw = np.sqrt(mu / p)[:, None] * np.stack([-np.sin(nu), e + np.cos(nu), 0 * nu], -1)
    cO, sO, ci, si, cw, sw = np.cos(O), np.sin(O), np.cos(i), np.sin(i), np.cos(w), np.sin(w)
    rot = np.stack([np.stack([cO * cw - sO * sw * ci, -cO * sw - sO * cw * ci, sO * si], -1),
                    np.stack([sO * cw + cO * sw * ci, -sO * sw + cO * cw * ci, -cO * si], -1),
                    np.stack([sw * si, cw * si, ci], -1)], -2)
    r_ind, v_ind = np.einsum("nij,nj->ni", rot, r_pqw), np.einsum("nij,nj->ni", rot, v_pqw)
    # measured 3.3e-8 m / 6.6e-12 m/s up to GEO radius (float64 round-off of 4e7 m is 7e-9 m): ~3x
    print(f"keplerian_to_cartesian vs the independent conversion: {np.abs(r - r_ind).max():.1e} m, "
          f"{np.abs(v - v_ind).max():.1e} m/s")
    assert np.abs(r - r_ind).max() < 1e-7 and np.abs(v - v_ind).max() < 2e-11
    a_vv = 1.0 / (2.0 / np.linalg.norm(r_ind, axis=1) - np.sum(v_ind ** 2, 1) / mu)        # vis-viva
    e_vec = (np.cross(v_ind, np.cross(r_ind, v_ind)) / mu - r_ind / np.linalg.norm(r_ind, axis=1)[:, None])
    ns = cartesian_to_nonsingular(r, v)
    r2, v2 = nonsingular_to_cartesian(ns)
    # round-off at GEO radius: 1e-6 m and 1e-9 m/s are ~1e-13 relative, a few ulps
    assert np.abs(r2 - r).max() < 1e-5 and np.abs(v2 - v).max() < 1e-8
    k = cartesian_to_keplerian(r[50:], v[50:])
    assert np.allclose(k.a_m, a[50:], rtol=1e-11) and np.allclose(k.e, e[50:], atol=1e-11)
    assert np.allclose(k.a_m, a_vv[50:], rtol=1e-11) and np.allclose(k.e, np.linalg.norm(e_vec, axis=1)[50:], atol=1e-11)
    assert np.allclose(ns.e, e, atol=1e-11)
    lam = u_true_to_mean(ns.u_rad, ns.ex, ns.ey)
    assert np.abs(np.angle(np.exp(1j * (u_mean_to_true(lam, ns.ex, ns.ey) - ns.u_rad)))).max() < 1e-10


def test_nodal_period_matches_lee_eq2_for_circular():
    a, i = 6959e3, np.radians(94.0)
    n = np.sqrt(MU_EARTH_M3PS2 / a ** 3)
    lee = 2 * np.pi / n * (1 - 1.5 * J2_EARTH * (RE_EARTH_M / a) ** 2 * (4 * np.cos(i) ** 2 - 1))  # Lee eq. 2
    # Lee eq. 2 is the first-order expansion of 2pi/(Mdot + wdot): they differ at O(J2^2) ~ 1e-6 P = 6 ms
    assert abs(nodal_period_s(a, 0.0, i) - lee) < 0.02
    Od, _, _ = j2_secular_rates(a, 0.0, i)
    assert np.isclose(Od, -1.5 * J2_EARTH * n * (RE_EARTH_M / a) ** 2 * np.cos(i), rtol=1e-14)   # Lee eq. 3


def _cases():
    rng = np.random.default_rng(1)
    for k in range(6):
        yield (6378137.0 + 590e3, [1e-4, 1.2e-3, 5e-3][k % 3], np.radians([94.0, 97.8, 60.0][k % 3]),
               rng.uniform(0, 2 * np.pi), rng.uniform(0, 2 * np.pi), rng.uniform(0, 2 * np.pi))


@pytest.mark.oracle
@pytest.mark.xdist_group("orekit")
def test_mean_elements_vs_orekit_eckstein_hechler():
    from oracle import orekit

    ok = orekit()
    from org.orekit.orbits import CartesianOrbit
    from org.orekit.propagation.analytical import EcksteinHechlerPropagator

    worst = np.zeros(6)
    for a, e, i, O, w, nu in _cases():
        r, v = keplerian_to_cartesian(a, e, i, O, w, nu)
        orb = CartesianOrbit(ok.PVCoordinates(ok.Vector3D(*map(float, r)), ok.Vector3D(*map(float, v))),
                             ok.gcrf, ok.date(8.0e8), MU_EARTH_M3PS2)
        mo = EcksteinHechlerPropagator.computeMeanOrbit(orb, RE_EARTH_M, MU_EARTH_M3PS2, -J2_EARTH,
                                                        0.0, 0.0, 0.0, 0.0, 1e-13, 200)
        m = osculating_to_mean(r[None], v[None])
        d = np.array([m.a_m[0] - mo.getA(), m.ex[0] - mo.getCircularEx(), m.ey[0] - mo.getCircularEy(),
                      np.degrees(m.i_rad[0] - mo.getI()),
                      np.degrees(np.angle(np.exp(1j * (m.raan_rad[0] - mo.getRightAscensionOfAscendingNode())))),
                      np.degrees(np.angle(np.exp(1j * (m.u_rad[0] - mo.getAlphaM()))))])
        worst = np.maximum(worst, np.abs(d))
        # osculating - mean is ~9 km in a here: the comparison is meaningful only well below that
    print(f"mean vs Orekit Eckstein-Hechler (J2): |da| {worst[0]:.3f} m, |dex| {worst[1]:.2e}, "
          f"|dey| {worst[2]:.2e}, |di| {worst[3]:.2e} deg, |dRAAN| {worst[4]:.2e} deg, "
          f"|dalpha_M| {worst[5]:.2e} deg")
    # Both are first-order J2 theories (ours: exact orbit average; EH: closed form, truncated in e), so
    # they may differ at O(J2^2 a) ~ 8 m and O(J2 e a) ~ 35 m at e = 5e-3; measured <= 3 m. 10 m in a,
    # 1e-5 in e components (7 m in radius), 2e-5 deg in angles (2.4 m), 1e-3 deg in alpha_M (120 m
    # along-track, the EH truncation shows most there).
    assert worst[0] < 10.0
    assert worst[1] < 1e-5 and worst[2] < 1e-5
    assert worst[3] < 2e-5 and worst[4] < 2e-5
    assert worst[5] < 1e-3


def test_mean_to_osculating_inverts():
    a, e, i, O, w, nu = next(_cases())
    r, v = keplerian_to_cartesian(a, e, i, O, w, nu)
    m = osculating_to_mean(r[None], v[None])
    r2, v2 = mean_to_osculating(m)
    print(f"osc -> mean -> osc: {np.abs(r2 - r).max() * 1e3:.3f} mm, {np.abs(v2 - v).max() * 1e6:.3f} um/s")
    # fixed point converged to 1e-4 m in the elements: 1 mm in position, 1 um/s in velocity
    assert np.abs(r2 - r).max() < 1e-3 and np.abs(v2 - v).max() < 1e-6
