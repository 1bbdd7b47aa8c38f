"""Solar radiation pressure (ops.srp) and solid Earth tides (ops.tides), as the propagator integrates
them, against Orekit 13.1: ``SolarRadiationPressure`` + ``IsotropicRadiationSingleCoefficient`` (conical
shadow, same P☉ and AU) and ``SolidTidesField`` with the IERS 2010 Love numbers, step 1 only (the
frequency-dependent step 2 and the pole tide off). Orbit: Sentinel-3A-like, 800 km, 98.6°, epoch
2018-12-25 (observed EOP), chosen so that the day crosses the Earth's shadow 14 times."""
from __future__ import annotations

import numpy as np
import pytest

from ops import frames, srp, thirdbody, tides
from ops import propagator as P
from ops import timescales as ts

T0 = float(ts.utc_to_tt_s(np.datetime64("2018-12-25T00:00:00"))[0])
DAY = 86400.0
# a large area-to-mass ratio (0.01 m²/kg) so that SRP moves the orbit by tens of metres in a day
SC = P.Spacecraft(1000.0, 10.0, 2.2, cr=1.3)
BASE = P.ForceModel(degree=20, order=20, third_body=("sun", "moon"))
WITH_SRP = P.ForceModel(degree=20, order=20, third_body=("sun", "moon"), srp_model="cannonball")
WITH_TIDES = P.ForceModel(degree=20, order=20, third_body=("sun", "moon"), solid_tides="iers2010_step1")

pytestmark = [pytest.mark.oracle, pytest.mark.xdist_group("orekit")]


def _state():
    from orekit_prop import frozen_state

    return frozen_state(T0, alt_m=800e3, inc_deg=98.6, raan_deg=80.0)


def _orekit_srp(ok):
    from org.orekit.bodies import CelestialBodyFactory, OneAxisEllipsoid
    from org.orekit.forces.radiation import IsotropicRadiationSingleCoefficient, SolarRadiationPressure
    from org.orekit.utils import Constants

    earth = OneAxisEllipsoid(Constants.WGS84_EARTH_EQUATORIAL_RADIUS, 0.0, ok.itrf_simple)  # spherical occulter
    return SolarRadiationPressure(srp.AU_M, srp.P_SUN_NPM2, CelestialBodyFactory.getSun(), earth,
                                  IsotropicRadiationSingleCoefficient(float(SC.area_m2), float(SC.cr)))


def _orekit_tides(ok, mu, re, degree2_only):
    """Orekit's SolidTidesField (package-private: constructed by reflection) with step 2 returning zeros
    and no pole tide, wrapped in a Holmes-Featherstone model on the ITRF."""
    import jpype
    from jpype import JImplements, JOverride
    from org.orekit.bodies import CelestialBodyFactory
    from org.orekit.forces.gravity import HolmesFeatherstoneAttractionModel
    from org.orekit.forces.gravity.potential import TideSystem
    from org.orekit.utils import IERSConventions, LoveNumbers

    @JImplements("org.orekit.time.TimeVectorFunction")
    class Zero:
        @JOverride
        def value(self, date):
            if isinstance(date, jpype.JClass("org.orekit.time.AbsoluteDate")):
                return jpype.JArray(jpype.JDouble)([0.0] * 5)
            f = date.getField()
            return jpype.JArray(jpype.JClass("org.hipparchus.CalculusFieldElement"))([f.getZero()] * 5)

    love = IERSConventions.IERS_2010.getLoveNumbers()
    if degree2_only:
        def tab(get):
            return [[float(get(n, m)) if n == 2 else 0.0 for m in range(n + 1)] for n in range(0, 4)]
        love = LoveNumbers(tab(love.getReal), tab(love.getImaginary), [[0.0] * (n + 1) for n in range(0, 4)])
    cls = jpype.JClass("java.lang.Class").forName("org.orekit.forces.gravity.SolidTidesField")
    ctor = cls.getDeclaredConstructors()[0]
    ctor.setAccessible(True)
    bodies = jpype.JArray(jpype.JClass("org.orekit.bodies.CelestialBody"))(
        [CelestialBodyFactory.getSun(), CelestialBodyFactory.getMoon()])
    field = ctor.newInstance(love, Zero(), IERSConventions.IERS_2010.getPermanentTide(), None, ok.itrf_simple,
                             float(re), float(mu), TideSystem.TIDE_FREE, bodies)
    return HolmesFeatherstoneAttractionModel(ok.itrf_simple, field), field


def _orekit_state(ok, t, r, v, mu):
    from org.orekit.orbits import CartesianOrbit
    from org.orekit.propagation import SpacecraftState
    from org.orekit.utils import PVCoordinates

    orb = CartesianOrbit(PVCoordinates(ok.Vector3D(*map(float, r)), ok.Vector3D(*map(float, v))), ok.gcrf,
                         ok.date(t), mu)
    return SpacecraftState(orb).withMass(float(SC.mass_kg))


def _one_day_states():
    r0, v0 = _state()
    tq = T0 + np.arange(0.0, DAY, 20.0)
    tr = P.propagate(T0, r0, v0, tq, BASE, SC)
    return tq, tr.r_m, tr.v_mps


def test_srp_acceleration_and_shadow_vs_orekit():
    from oracle import orekit

    ok = orekit()
    model = _orekit_srp(ok)
    fld = BASE.field()
    tq, r, v = _one_day_states()
    ours = P.accelerations(tq, r, v, WITH_SRP, SC) - P.accelerations(tq, r, v, BASE, SC)
    nu_ours = np.array([srp.shadow_factor(*r[k], *thirdbody.sun_position_gcrf_m(tq[k])[0], srp.R_SUN_M,
                                          srp.R_EARTH_SHADOW_M) for k in range(len(tq))])
    theirs = np.empty_like(ours)
    nu_ok = np.empty(len(tq))
    for k in range(len(tq)):
        st = _orekit_state(ok, tq[k], r[k], v[k], fld.mu_m3ps2)
        theirs[k] = ok.vec(model.acceleration(st, model.getParameters(st.getDate())))
        nu_ok[k] = model.getLightingRatio(st)
    pen = (nu_ok > 1e-6) & (nu_ok < 1 - 1e-6)
    lit = nu_ok >= 1 - 1e-6
    da = np.linalg.norm(ours - theirs, axis=1)
    amax = np.linalg.norm(theirs, axis=1).max()
    print(f"SRP over one day at 20 s: |a| up to {amax:.3e} m/s², max |Δa| sunlit {da[lit].max():.2e} m/s² "
          f"({da[lit].max() / amax:.1e} relative); {pen.sum()} penumbra samples, max |Δν| there "
          f"{np.abs(nu_ours - nu_ok)[pen].max():.2e}; umbra samples {int((nu_ok < 1e-6).sum())}")
    assert pen.sum() >= 14 and (nu_ok < 1e-6).sum() > 500     # the day does cross the shadow
    # sunlit: ERFA epv00 vs DE440 Sun direction and distance: measured 3.1e-8 relative
    assert da[lit].max() < 6e-8 * amax
    # penumbra: both conical (M&G 3.4) with the same radii (R☉ 6.957e8 m, spherical Earth 6378137 m);
    # what is left is the Sun position (ERFA vs DE440) moving the ~10 s penumbra: measured |Δν| 1.12e-6
    # (14 samples): limit ~2x
    assert np.abs(nu_ours - nu_ok)[pen].max() < 2.5e-6
    assert np.all(nu_ours[nu_ok < 1e-6] == 0.0)


def _one_day_with_and_without(ok, orekit_force, ours_model):
    """Positions (GCRF m, every 30 min over a day) of Orekit without and with ``orekit_force`` and of
    ours with BASE and with ``ours_model`` — the one-day effect of one force, compared like with like."""
    from orekit_prop import orekit_propagator, run

    r0, v0 = _state()
    tq = T0 + np.arange(0.0, DAY + 1, 1800.0)
    prop, _mu = orekit_propagator(ok, T0, r0, v0, third_body=("sun", "moon"), mass_kg=SC.mass_kg)
    base_ok, _ = run(ok, prop, tq)
    prop, _mu = orekit_propagator(ok, T0, r0, v0, third_body=("sun", "moon"), mass_kg=SC.mass_kg)
    prop.addForceModel(orekit_force)
    with_ok, _ = run(ok, prop, tq)
    base_ours = P.propagate(T0, r0, v0, tq, BASE, SC).r_m
    with_ours = P.propagate(T0, r0, v0, tq, ours_model, SC).r_m
    return base_ok, with_ok, base_ours, with_ours


@pytest.mark.slow
def test_srp_one_day_orbit_vs_orekit():
    from oracle import orekit

    ok = orekit()
    base_ok, srp_ok, base_ours, srp_ours = _one_day_with_and_without(ok, _orekit_srp(ok), WITH_SRP)
    effect = np.linalg.norm(srp_ok - base_ok, axis=1)
    d = np.linalg.norm(srp_ours - srp_ok, axis=1)
    d_eff = np.linalg.norm((srp_ours - base_ours) - (srp_ok - base_ok), axis=1)
    print(f"1 day with SRP (A/m 0.01 m²/kg, C_R 1.3): SRP moves the orbit by {effect.max():.2f} m; "
          f"ours vs Orekit {d.max() * 1e3:.1f} mm, the SRP effect itself differs by {d_eff.max() * 1e3:.2f} mm")
    assert effect.max() > 5.0
    # Measured: the SRP effect is 15.6 m after a day and ours differs from Orekit's by 0.19 m (1.2 %),
    # growing ~t². Not the integration: ours (arcs ended at every shadow kink) agrees with scipy DOP853 at a
    # 5-s maximum step to 0.2 mm over the day, and without the kink splitting it was 1.2 m off; not the
    # acceleration either (3e-8 sunlit, 1e-6 in ν, test above). Left open (Orekit's eclipse-event
    # handling is the remaining suspect); the limit is 2x the measured difference.
    assert d_eff.max() < 0.4
    assert d.max() < 0.45


def test_solid_tides_acceleration_vs_orekit():
    from oracle import orekit

    ok = orekit()
    fld = BASE.field()
    tq, r, v = _one_day_states()
    tq, r, v = tq[::9], r[::9], v[::9]
    ours = P.accelerations(tq, r, v, WITH_TIDES, SC) - P.accelerations(tq, r, v, BASE, SC)
    res = {}
    for name, d2 in (("degree 2", True), ("full step 1", False)):
        model, _f = _orekit_tides(ok, fld.mu_m3ps2, fld.re_m, d2)
        th = np.empty_like(ours)
        for k in range(len(tq)):
            st = _orekit_state(ok, tq[k], r[k], v[k], fld.mu_m3ps2)
            th[k] = ok.vec(model.acceleration(st, model.getParameters(st.getDate())))
        res[name] = th
    amax = np.linalg.norm(res["degree 2"], axis=1).max()
    d2 = np.linalg.norm(ours - res["degree 2"], axis=1).max()
    dfull = np.linalg.norm(ours - res["full step 1"], axis=1).max()
    print(f"solid tides: |a| up to {amax:.3e} m/s²; vs Orekit step 1 degree 2 only: max |Δa| {d2:.2e} m/s² "
          f"({d2 / amax:.1e}); vs Orekit full step 1 (degrees 2-3, k+ degree 4): {dfull:.2e} ({dfull / amax:.1e})")
    assert amax > 5e-8
    # like with like: eq. 6.6 degree 2 with ERFA moon98 vs DE440 (moon98 ~1e-5 in distance, cubed): measured 3.3e-5
    assert d2 < 7e-5 * amax
    # the omitted degree-3 and k+ degree-4 terms (module docstring: < 1 %): measured 6.5e-3
    assert dfull < 1.3e-2 * amax


@pytest.mark.slow
def test_solid_tides_one_day_orbit_vs_orekit():
    from oracle import orekit

    ok = orekit()
    fld = BASE.field()
    base_ok, tid_ok, base_ours, tid_ours = _one_day_with_and_without(
        ok, _orekit_tides(ok, fld.mu_m3ps2, fld.re_m, False)[0], WITH_TIDES)
    effect = np.linalg.norm(tid_ok - base_ok, axis=1)
    d_eff = np.linalg.norm((tid_ours - base_ours) - (tid_ok - base_ok), axis=1)
    print(f"1 day with solid tides: the tides move the orbit by {effect.max():.2f} m (Orekit, full step 1); "
          f"our degree-2 step 1 reproduces that within {d_eff.max() * 1e3:.1f} mm")
    assert effect.max() > 1.0
    # the omitted degree-3/k+ terms (the acceleration test above: 0.65 %): the 28.6-m effect is reproduced
    # within 10.3 cm (0.36 %); limit 2x that
    assert d_eff.max() < 0.0075 * effect.max()


def test_tides_closed_form_matches_eq_6_6_spherical_harmonics():
    """The Cartesian quadratic form against the ΔC̄/ΔS̄ of eq. 6.6 put through the package's own
    spherical-harmonic gravity code (an independent evaluation of the same coefficients)."""
    from ops import gravity

    fld = BASE.field()
    t = T0 + np.array([0.0, 3 * 3600.0, 9 * 3600.0])
    r0, v0 = _state()
    r_itrf = frames.transform_position(t, np.tile(r0, (3, 1)), "GCRF", "ITRF")
    s = frames.transform_position(t, thirdbody.sun_position_gcrf_m(t), "GCRF", "ITRF")
    m = frames.transform_position(t, thirdbody.moon_position_gcrf_m(t), "GCRF", "ITRF")
    a = tides.tide_acceleration_itrf(r_itrf, s, m, fld.mu_m3ps2, fld.re_m, thirdbody.GM_SUN_M3PS2,
                                     thirdbody.GM_MOON_M3PS2)
    n20, n21, n22 = np.sqrt(5.0), np.sqrt(5.0 / 3.0), np.sqrt(5.0 / 12.0)
    for k in range(3):
        d = np.empty(5)
        tides.delta_c2(s[k], m[k], fld.mu_m3ps2, fld.re_m, thirdbody.GM_SUN_M3PS2, thirdbody.GM_MOON_M3PS2, d)
        c = np.zeros((3, 3))
        sn = np.zeros((3, 3))
        c[2, 0], c[2, 1], sn[2, 1], c[2, 2], sn[2, 2] = d[0] / n20, d[1] / n21, d[2] / n21, d[3] / n22, d[4] / n22
        out = np.empty(3)
        gravity.accel_field_one(*r_itrf[k], fld.mu_m3ps2, fld.re_m, c, sn, 2, 2, out)
        rr = r_itrf[k]
        out += fld.mu_m3ps2 * rr / np.linalg.norm(rr) ** 3      # remove the central term
        assert np.linalg.norm(out - a[k]) < 1e-9 * np.linalg.norm(a[k])
