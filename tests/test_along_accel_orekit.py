"""The empirical along-track acceleration (``Spacecraft.along_accel_mps2``, ops.propagator) against
Orekit 13.1's ``ParametricAcceleration`` with a degree-0 ``PolynomialAccelerationModel`` along the X axis
of a ``LofOffset(GCRF, TNW)`` attitude (X = the inertial velocity direction), and its estimation by the
orbit fit (ops.orbit_fit) on a constructed truth. Orbit: Jason-2-like, 1336 km, 66°, epoch 2008-09-01
(the replay's day: the term is there for Jason-2's 24-h prediction, README Real orbits)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ops import orbit_fit as of
from ops import propagator as P
from ops import timescales as ts

T0 = float(ts.utc_to_tt_s(np.datetime64("2008-09-01T00:00:00"))[0])
DAY = 86400.0
A_T = 2e-8          # m/s²: ~60x Jason-2's fitted value, so the day's effect (224 m) dwarfs both integrators' noise
SC = P.Spacecraft(510.0, 20.0, 2.2)
BASE = P.ForceModel(degree=20, order=20, third_body=("sun", "moon"))


def _state():
    from orekit_prop import frozen_state

    return frozen_state(T0, alt_m=1336e3, inc_deg=66.04, raan_deg=40.0, e=0.0008)


def _orekit_along(ok):
    from org.orekit.forces.empirical import ParametricAcceleration, PolynomialAccelerationModel

    model = PolynomialAccelerationModel("along", ok.date(T0), 0)   # degree 0: the date only anchors t
    force = ParametricAcceleration(ok.Vector3D(1.0, 0.0, 0.0), False, model)
    [drv] = list(force.getParametersDrivers())
    drv.setValue(float(A_T))
    return force


def _tnw(ok):
    from org.orekit.attitudes import LofOffset
    from org.orekit.frames import LOFType

    return LofOffset(ok.gcrf, LOFType.TNW)


@pytest.mark.oracle
@pytest.mark.xdist_group("orekit")
def test_along_track_acceleration_and_one_day_orbit_vs_orekit():
    """The acceleration at 48 states of a day: ours (total with the term minus total without, the
    same compiled model the integrator uses) against Orekit's ParametricAcceleration at those states;
    then one day with and without the term in both, compared like with like (each program's own
    difference, so the two force models' other differences cancel)."""
    from oracle import orekit
    from orekit_prop import orekit_propagator, run

    ok = orekit()
    from org.orekit.orbits import CartesianOrbit
    from org.orekit.propagation import SpacecraftState
    from org.orekit.utils import PVCoordinates

    r0, v0 = _state()
    tq = T0 + np.arange(0.0, DAY + 1, 1800.0)
    base = P.propagate(T0, r0, v0, tq, BASE, SC)
    with_term = replace(SC, along_accel_mps2=A_T)
    a_ours = (P.accelerations(tq, base.r_m, base.v_mps, BASE, with_term)
              - P.accelerations(tq, base.r_m, base.v_mps, BASE, SC))
    force, att = _orekit_along(ok), _tnw(ok)
    a_ok = np.empty_like(a_ours)
    for k in range(tq.size):
        orb = CartesianOrbit(PVCoordinates(ok.Vector3D(*map(float, base.r_m[k])), ok.Vector3D(*map(float, base.v_mps[k]))),
                             ok.gcrf, ok.date(tq[k]), 3.986004415e14)
        st = SpacecraftState(orb, att.getAttitude(orb, orb.getDate(), ok.gcrf)).withMass(float(SC.mass_kg))
        a_ok[k] = ok.vec(force.acceleration(st, force.getParameters(st.getDate())))
    da = np.linalg.norm(a_ours - a_ok, axis=1).max()
    print(f"\nalong-track acceleration {A_T:.1e} m/s²: ours vs Orekit ParametricAcceleration/TNW max |Δa| "
          f"{da:.2e} m/s² ({da / A_T:.1e} relative)")
    # the same unit vector v/|v| in both; ours is the difference of two totals of ~5.7 m/s², so float64
    # round-off of those (~1 ulp = 9e-16 m/s²) is what is left: measured 4.8e-16 m/s² (2.4e-8 relative)
    assert da < 1e-15

    prop, _mu = orekit_propagator(ok, T0, r0, v0, third_body=("sun", "moon"), mass_kg=SC.mass_kg)
    base_ok, _ = run(ok, prop, tq)
    prop, _mu = orekit_propagator(ok, T0, r0, v0, third_body=("sun", "moon"), mass_kg=SC.mass_kg)
    prop.setAttitudeProvider(_tnw(ok))
    prop.addForceModel(_orekit_along(ok))
    with_ok, _ = run(ok, prop, tq)
    with_ours = P.propagate(T0, r0, v0, tq, BASE, with_term).r_m
    effect = np.linalg.norm(with_ok - base_ok, axis=1)
    d_eff = np.linalg.norm((with_ours - base.r_m) - (with_ok - base_ok), axis=1)
    print(f"1 day: the term moves the orbit by {effect.max():.2f} m (Orekit); ours reproduces that within "
          f"{d_eff.max() * 1e3:.4f} mm")
    assert effect.max() > 50.0
    # measured 224 m of effect reproduced within 0.0058 mm (the two integrators' tolerances); limit 2x
    assert d_eff.max() < 1.2e-5


def test_fit_recovers_a_constructed_along_track_acceleration():
    """Truth: one day propagated with a_T = -3e-10 m/s² (Jason-2's fitted size), positions every 60 s
    with 5 cm white noise (seeded). The fit (state + a_T, started from a_T = 0 and a 10 m / 1 cm/s
    displaced state) recovers a_T within 3x its formal sigma (measured -2.989e-10, sigma 1.6e-12) and the
    epoch state to 2.5 mm."""
    r0, v0 = _state()
    t = T0 + np.arange(-DAY, 1.0, 60.0)
    truth = P.propagate(T0, r0, v0, t, BASE, replace(SC, along_accel_mps2=-3e-10))
    rng = np.random.default_rng(7)
    y = truth.r_m + rng.normal(0.0, 0.05, truth.r_m.shape)
    f = of.fit_orbit(t, y, T0, r0 + 10.0, v0 + 0.01, BASE, SC, estimate_drag_scale=False, estimate_cr=False,
                     estimate_along_accel=True, partials_force=P.ForceModel(gravity_model="j2"))
    sig = float(np.sqrt(f.covariance[6, 6]))
    print(f"\nfitted a_T {f.along_accel_mps2:.4e} m/s² (truth -3e-10, formal sigma {sig:.1e}); "
          f"RMS {f.rms_m * 1e3:.1f} mm; state {np.linalg.norm(f.r_gcrf_m - r0) * 1e3:.1f} mm")
    assert f.estimate_along_accel and f.covariance.shape == (7, 7)
    assert abs(f.along_accel_mps2 + 3e-10) < 3 * sig
    assert sig < 1e-11                                  # resolved: the term is ~30x its sigma at least
    assert f.rms_m < 0.1                                # 5 cm per axis noise: 3-D RMS ~8.7 cm
    assert np.linalg.norm(f.r_gcrf_m - r0) < 0.005      # measured 2.5 mm (seeded noise): 2x
