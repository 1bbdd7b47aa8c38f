"""Density models: Harris-Priester vs Orekit's HarrisPriester (same n, same Sun), NRLMSISE-00 through our
wrapper vs pymsis called directly with astropy's geodetic coordinates, the TMLA fits (seed 000 eqs.
12-13) against the H-P table they were fitted to, and the co-rotating drag acceleration vs Orekit's DragForce."""
from __future__ import annotations

import numpy as np
import pytest

from ops import atmosphere as atm
from ops import frames, thirdbody
from ops import timescales as ts

T_TT = float(ts.utc_to_tt_s(np.datetime64("2025-10-01T06:30:00"))[0])
RNG = np.random.default_rng(7)


def _points(n=40, hmin=150e3, hmax=950e3):
    u = RNG.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    return u * (6378137.0 + RNG.uniform(hmin, hmax, n))[:, None]


@pytest.mark.oracle
@pytest.mark.xdist_group("orekit")
def test_harris_priester_vs_orekit():
    from oracle import orekit

    ok = orekit()
    from org.orekit.bodies import CelestialBodyFactory, OneAxisEllipsoid
    from org.orekit.models.earth.atmosphere import HarrisPriester
    from org.orekit.utils import Constants

    earth = OneAxisEllipsoid(Constants.WGS84_EARTH_EQUATORIAL_RADIUS, Constants.WGS84_EARTH_FLATTENING,
                             ok.itrf_simple)
    sun = CelestialBodyFactory.getSun()
    date = ok.date(T_TT)
    sun_itrf_ok = ok.vec(sun.getPosition(date, ok.itrf_simple))
    m = frames.gcrf_to_itrf_matrix(np.array([T_TT]))[0]
    sun_itrf_erfa = m @ thirdbody.sun_position_gcrf_m(T_TT)[0]
    pts = _points()
    for n in (2.0, 6.0):
        hp = HarrisPriester(sun, earth, n)
        ref = np.array([hp.getDensity(date, ok.Vector3D(*map(float, p)), ok.itrf_simple) for p in pts])
        same_sun = atm.harris_priester_density(pts, sun_itrf_ok, n, height="geocentric_ellipsoid")
        geodetic = atm.harris_priester_density(pts, sun_itrf_ok, n)
        erfa_sun = atm.harris_priester_density(pts, sun_itrf_erfa, n)
        rel = np.abs(same_sun / ref - 1).max()
        rel_geod = np.abs(geodetic / ref - 1).max()
        rel_erfa = np.abs(erfa_sun / ref - 1).max()
        print(f"Harris-Priester n={n:g}: max relative difference {rel:.1e} (Orekit's height definition and "
              f"DE440 Sun), {rel_geod:.1e} (geodetic height, ours by default), {rel_erfa:.1e} (geodetic, ERFA Sun)")
        assert rel < 1e-12       # same table, formula, height and Sun: rounding only
        # Orekit's HarrisPriester takes the height as r minus the ellipsoid radius along the geocentric
        # direction; M&G (and we, by default) use the geodetic height. They differ by up to ~4 m at 45°
        # latitude, < 1e-4 of the 40-150 km scale heights.
        assert rel_geod < 1e-4
        assert rel_erfa < 1e-4
    ang = np.degrees(np.arccos(np.dot(sun_itrf_ok, sun_itrf_erfa) / np.linalg.norm(sun_itrf_ok)
                               / np.linalg.norm(sun_itrf_erfa))) * 3600
    print(f"Sun direction ERFA epv00 vs Orekit DE440: {ang:.3f} arcsec")
    assert ang < 1.0


def test_harris_priester_limits():
    sun = np.array([1.5e11, 0.0, 0.0])
    assert atm.harris_priester_density(np.array([[6378137.0 + 1100e3, 0, 0]]), sun)[0] == 0.0
    assert np.isnan(atm.harris_priester_density(np.array([[6378137.0 + 90e3, 0, 0]]), sun)[0])
    # at a table height under the apex (cos ψ = 1) the density is ρ_max of M&G Table 3.8, row 600 km.
    # The apex is 30° east of the Sun: put the point there on the equator.
    lag = np.radians(30.0)
    p = (6378137.0 + 600e3) * np.array([[np.cos(lag), np.sin(lag), 0.0]])
    assert atm.harris_priester_density(p, sun, 6)[0] == pytest.approx(0.6390e-12, rel=1e-9)


def test_tmla_fits_bracket_the_table_they_approximate():
    """Seed 000: eqs. 12 (F10.7 80) and 13 (F10.7 240) fit the H-P 'intermediate' density
    ρ_min + 0.2 (ρ_max - ρ_min) at 300-400 km; M&G's H-P table is for mean activity (F10.7 ~ 150),
    so its intermediate value must fall between the low- and high-flux fits."""
    h = np.arange(300e3, 401e3, 20e3)
    i = np.searchsorted(atm.HP_H_M, h)
    mid = atm.HP_RHO_MIN[i] + 0.2 * (atm.HP_RHO_MAX[i] - atm.HP_RHO_MIN[i])
    lo = atm.tmla_exponential_density(h, 80)
    hi = atm.tmla_exponential_density(h, 240)
    print("h km, TMLA 80, H-P mean intermediate, TMLA 240 [kg/m3]:")
    for k in range(len(h)):
        print(f"  {h[k]/1e3:.0f} {lo[k]:.3e} {mid[k]:.3e} {hi[k]:.3e}")
    assert np.all(lo < mid) and np.all(mid < hi)
    with pytest.raises(ValueError):
        atm.tmla_exponential_density(h, 150)


@pytest.mark.slow
def test_nrlmsise00_wrapper_vs_pymsis_direct():
    import pymsis
    from astropy import units as u
    from astropy.coordinates import EarthLocation

    pts = _points(20, 200e3, 900e3)
    loc = EarthLocation.from_geocentric(pts[:, 0] * u.m, pts[:, 1] * u.m, pts[:, 2] * u.m)
    lon, lat, hgt = loc.to_geodetic("WGS84")
    date = ts.tt_s_to_utc(np.array([T_TT]))[0]
    ap7 = np.array([15.0, 12, 9, 18, 22, 14.0, 11.0])
    ref = pymsis.calculate(np.full(len(pts), date), lon.deg, lat.deg, hgt.to_value(u.km),
                           np.full(len(pts), 120.0), np.full(len(pts), 135.0), np.tile(ap7, (len(pts), 1)),
                           version=0, geomagnetic_activity=-1)[..., 0]
    ours = atm.nrlmsise00_density(np.full(len(pts), T_TT), pts, 120.0, 135.0, ap7)
    rel = np.abs(ours / ref - 1).max()
    print(f"NRLMSISE-00 wrapper vs pymsis direct: max relative {rel:.1e}")
    assert rel < 1e-6   # identical model; geodetic heights agree to < 1 mm (scale height ≥ 30 km)


@pytest.mark.oracle
@pytest.mark.xdist_group("orekit")
def test_drag_acceleration_vs_orekit():
    """Total drag acceleration (co-rotating atmosphere, H-P n=6) vs Orekit DragForce + IsotropicDrag."""
    from oracle import orekit

    ok = orekit()
    from org.orekit.bodies import CelestialBodyFactory, OneAxisEllipsoid
    from org.orekit.forces.drag import DragForce, IsotropicDrag
    from org.orekit.models.earth.atmosphere import HarrisPriester
    from org.orekit.orbits import CartesianOrbit
    from org.orekit.propagation import SpacecraftState
    from org.orekit.utils import Constants, PVCoordinates

    from ops.propagator import ForceModel, Spacecraft, accelerations

    earth = OneAxisEllipsoid(Constants.WGS84_EARTH_EQUATORIAL_RADIUS, Constants.WGS84_EARTH_FLATTENING,
                             ok.itrf_simple)
    drag = DragForce(HarrisPriester(CelestialBodyFactory.getSun(), earth, 6.0), IsotropicDrag(4.0, 2.2))
    r = np.array([[6968e3, 120e3, -40e3], [1.0e6, -2.0e6, 6.6e6], [-3e6, 5.5e6, 2.5e6]])
    v = np.cross([0, 0, 1.0], r)
    v = v / np.linalg.norm(v, axis=1)[:, None] * 7560.0 + np.array([0, 0, 300.0])
    sc = Spacecraft(970.0, 4.0, 2.2)
    a_hp = accelerations(T_TT, r, v, ForceModel(gravity_model="two_body", drag_model="harris_priester",
                                                hp_height="geocentric_ellipsoid"), sc)
    a_0 = accelerations(T_TT, r, v, ForceModel(gravity_model="two_body"), sc)
    worst = 0.0
    for k in range(len(r)):
        orb = CartesianOrbit(PVCoordinates(ok.Vector3D(*map(float, r[k])), ok.Vector3D(*map(float, v[k]))),
                             ok.gcrf, ok.date(T_TT), 3.986004415e14)
        st = SpacecraftState(orb).withMass(970.0)
        ref = ok.vec(drag.acceleration(st, drag.getParameters()))
        ours = a_hp[k] - a_0[k]
        worst = max(worst, np.linalg.norm(ours - ref) / np.linalg.norm(ref))
    print(f"drag acceleration vs Orekit DragForce (H-P n=6): max relative {worst:.1e}")
    # same H-P height definition; left: Sun ERFA vs DE440 (0.004") and ω⊕ along the CIP vs Orekit's
    # exact frame rate
    assert worst < 1e-6
