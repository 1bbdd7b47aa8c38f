"""The propagator against Orekit's NumericalPropagator (issue 3 done-when), the numba integrator against
scipy's DOP853, burns against the vis-viva / plane-change relations, and event kinds against their
defining geometry. Orbit: ~590 km, 94°, frozen (e = 0.0012, ω = 90°), epoch 2025-10-01 (observed EOP)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ops import frames, thirdbody
from ops import propagator as P
from ops import timescales as ts

T0 = float(ts.utc_to_tt_s(np.datetime64("2025-10-01T00:00:00"))[0])
DAY = 86400.0
SC = P.Spacecraft(970.0, 4.0, 2.2)
FULL = P.ForceModel(gravity_model="field", degree=20, order=20, drag_model="harris_priester", hp_n=6,
                    third_body=("sun", "moon"))


def _state():
    from orekit_prop import frozen_state

    return frozen_state(T0)


def _lon_deg(t, r_gcrf):
    r = frames.transform_position(np.atleast_1d(t), np.atleast_2d(r_gcrf), "GCRF", "ITRF")
    return np.degrees(np.arctan2(r[:, 1], r[:, 0]))


@pytest.mark.oracle
@pytest.mark.slow
@pytest.mark.xdist_group("orekit")
def test_one_day_j2_vs_orekit():
    from oracle import orekit
    from orekit_prop import orekit_propagator, run

    ok = orekit()
    r0, v0 = _state()
    tq = T0 + np.arange(0.0, DAY + 1, 1800.0)
    prop, _mu = orekit_propagator(ok, T0, r0, v0, degree=2, order=0)
    ro, vo = run(ok, prop, tq)
    tr = P.propagate(T0, r0, v0, tq, P.ForceModel(gravity_model="j2"), SC)
    d = np.linalg.norm(tr.r_m - ro, axis=1)
    dv = np.linalg.norm(tr.v_mps - vo, axis=1)
    print(f"1 day, J2 only (EGM2008 C̄20, same μ, Re): max |Δr| = {d.max():.2e} m, max |Δv| = {dv.max():.2e} m/s")
    # issue: < 1 m. Measured 3.09e-5 m before the sub-daily EOP terms (issue 17) entered both frames; with
    # them 1.27e-4 m (0.13 mm: the two EOP interpolations and Orekit's missing libration, which move the
    # J2 axis by ~1e-9 rad, as in tests/test_frames_orekit.py): limit 2.5e-4 m (~2x the present figure)
    assert d.max() < 2.5e-4


@pytest.mark.oracle
@pytest.mark.slow
@pytest.mark.xdist_group("orekit")
def test_one_day_full_model_and_nodes_vs_orekit():
    from oracle import orekit
    from orekit_prop import orekit_propagator, run

    ok = orekit()
    from org.orekit.propagation.events import EventsLogger, NodeDetector
    from org.orekit.propagation.events.handlers import ContinueOnEvent
    r0, v0 = _state()
    tq = T0 + np.arange(0.0, DAY + 1, 1800.0)
    prop, _mu = orekit_propagator(ok, T0, r0, v0, degree=20, order=20, drag_hp_n=6, third_body=("sun", "moon"))
    logger = EventsLogger()
    from org.orekit.orbits import CartesianOrbit
    from org.orekit.utils import PVCoordinates

    orb = CartesianOrbit(PVCoordinates(ok.Vector3D(*map(float, r0)), ok.Vector3D(*map(float, v0))), ok.gcrf,
                         ok.date(T0), _mu)
    prop.addEventDetector(logger.monitorDetector(NodeDetector(orb, ok.itrf).withThreshold(1e-7).withHandler(ContinueOnEvent())))
    ro, vo = run(ok, prop, tq)
    tr = P.propagate(T0, r0, v0, tq, FULL, SC, events=["ascending_node", "descending_node"])
    d = np.linalg.norm(tr.r_m - ro, axis=1)
    like = P.ForceModel(degree=20, order=20, drag_model="harris_priester", hp_n=6, third_body=("sun", "moon"),
                        hp_height="geocentric_ellipsoid")
    d_like = np.linalg.norm(P.propagate(T0, r0, v0, tq, like, SC).r_m - ro, axis=1)
    print(f"1 day, EGM2008 20x20 + Harris-Priester n=6 + Sun/Moon: max |Δr| = {d.max():.3f} m "
          f"(at 24 h {d[-1]:.3f} m); with Orekit's H-P height definition {d_like.max()*1e3:.2f} mm")
    # Sun/Moon: ERFA epv00/moon98 (ours) vs DE440 (Orekit) at the epochs of the run
    worst_moon = worst_sun = 0.0
    for t in tq[::12]:
        date = ok.date(t)
        from org.orekit.bodies import CelestialBodyFactory
        ms = ok.vec(CelestialBodyFactory.getMoon().getPosition(date, ok.gcrf))
        ss = ok.vec(CelestialBodyFactory.getSun().getPosition(date, ok.gcrf))
        worst_moon = max(worst_moon, np.linalg.norm(thirdbody.moon_position_gcrf_m(t)[0] - ms))
        worst_sun = max(worst_sun, np.linalg.norm(thirdbody.sun_position_gcrf_m(t)[0] - ss))
    print(f"  ERFA vs DE440: Moon {worst_moon/1e3:.1f} km, Sun {worst_sun/1e3:.1f} km")
    # Measured 1.1 cm (2.5 cm = ~2x); the H-P height definition (test_atmosphere) and ERFA Sun/Moon
    # (~1 mm here) are the known model differences
    assert d.max() < 0.025
    assert d_like.max() < 0.003   # like with like: ERFA Sun/Moon and integration only (measured 1.41 mm)
    # nodes: Orekit NodeDetector on the ITRF equator
    ok_ev = [(e.getState().getDate().durationFrom(ok.date(0.0)), bool(e.isIncreasing()),
              ok.vec(e.getState().getPVCoordinates(ok.itrf).getPosition()))
             for e in logger.getLoggedEvents()]
    ours = [e for e in tr.events]
    assert len(ours) == len(ok_ev) >= 28
    dt_max = dlon_max = 0.0
    for e, (t_ok, inc, p_ok) in zip(ours, ok_ev):
        assert (e.kind == "ascending_node") == inc
        dt_max = max(dt_max, abs(e.t_tt_s - t_ok))
        lon_ok = math.degrees(math.atan2(p_ok[1], p_ok[0]))
        dlon_max = max(dlon_max, abs(((_lon_deg(e.t_tt_s, e.r_m)[0] - lon_ok) + 180) % 360 - 180))
    print(f"  {len(ours)} nodes: max |Δt| = {dt_max*1e6:.2f} µs, max |Δlon| = {dlon_max:.2e} deg")
    # measured 1.43 µs and 1.11e-8 deg (1.2 mm at the equator); limits ~2x: the two root finders'
    # tolerances (ours 1e-7 s, Orekit's 1e-7 s) and 1.1 cm of trajectory difference at 7.6 km/s
    assert dt_max < 3e-6
    assert dlon_max < 2.5e-8


def test_numba_integrator_matches_scipy_dop853():
    r0, v0 = _state()
    tq = T0 + np.arange(0.0, DAY / 4 + 1, 600.0)
    a = P.propagate(T0, r0, v0, tq, FULL, SC)
    b = P.propagate(T0, r0, v0, tq, FULL, SC, integrator="scipy")
    d = np.linalg.norm(a.r_m - b.r_m, axis=1)
    print(f"6 h full model, numba DOP853 vs scipy DOP853 (both with the 7th-order dense output): {d.max()*1e3:.3f} mm")
    # same method, tolerances and max step; different step-size sequences (error norms): measured
    # 0.007 mm (as the README), limit 0.015 mm (2x)
    assert d.max() < 1.5e-5


def test_backward_propagation_returns_to_start():
    r0, v0 = _state()
    evs = ["ascending_node", "descending_node"]
    fwd = P.propagate(T0, r0, v0, [T0 + 7200.0], FULL, SC, events=evs)
    back = P.propagate(T0 + 7200.0, fwd.r_m[0], fwd.v_mps[0], [T0], FULL, SC, events=evs)
    err = np.linalg.norm(back.r_m[0] - r0)
    print(f"2 h forward then back: {err*1e3:.3f} mm")
    assert err < 1e-3   # two integrations at rtol 1e-11: ~1e-4 m each
    # the same nodes, with the same directions, found on the backward arc
    assert [e.kind for e in back.events] == [e.kind for e in fwd.events] and len(fwd.events) >= 2
    assert max(abs(a.t_tt_s - b.t_tt_s) for a, b in zip(fwd.events, back.events)) < 1e-5


def test_tangential_burn_matches_vis_viva():
    mu = 3.986004415e14
    a0 = 6968137.0
    r0 = np.array([a0, 0.0, 0.0])
    v0 = np.array([0.0, math.sqrt(mu / a0), 0.0])
    dv = 1.5
    tb = T0 + 1000.0
    tr = P.propagate(T0, r0, v0, [T0 + 5000.0], P.ForceModel(gravity_model="two_body"),
                     P.Spacecraft(970.0, 4.0, 2.2, isp_s=220.0), burns=[P.ImpulsiveBurn(tb, (0.0, dv, 0.0))])
    r, v = tr.r_m[0], tr.v_mps[0]
    a1 = 1.0 / (2.0 / np.linalg.norm(r) - v @ v / mu)
    vc = math.sqrt(mu / a0)
    a_expected = 1.0 / (2.0 / a0 - (vc + dv) ** 2 / mu)       # vis-viva after a tangential Δv
    print(f"tangential burn {dv} m/s: Δa = {a1 - a0:.4f} m (vis-viva {a_expected - a0:.4f} m)")
    assert abs(a1 - a_expected) < 1e-3     # the integrator conserves energy to ~1e-4 m in a
    m_expected = 970.0 * math.exp(-dv / (220.0 * P.G0_MPS2))
    assert tr.mass_kg == pytest.approx(m_expected, rel=1e-14)


def test_normal_burn_at_ascending_node_changes_inclination():
    mu = 3.986004415e14
    a0 = 6968137.0
    vc = math.sqrt(mu / a0)
    i0 = math.radians(94.0)
    # start a quarter orbit before the GCRF ascending node: build at the node and step back
    rn, vn = np.array([a0, 0.0, 0.0]), vc * np.array([0.0, math.cos(i0), math.sin(i0)])
    f2 = P.ForceModel(gravity_model="two_body")
    start = P.propagate(T0, rn, vn, [T0 - 1500.0], f2)
    r0, v0 = start.r_m[0], start.v_mps[0]
    dvn = 10.0
    tr = P.propagate(T0 - 1500.0, r0, v0, [T0 + 3000.0], f2,
                     burns=[P.ImpulsiveBurn.at_event(("ascending_node", "GCRF"), 1, (0.0, 0.0, dvn))],
                     events=[("ascending_node", "GCRF")])
    assert abs(tr.burns[0].t_tt_s - T0) < 1e-6        # the node of the reference orbit
    h = np.cross(tr.r_m[0], tr.v_mps[0])
    inc = math.acos(h[2] / np.linalg.norm(h))
    # at the node of a circular orbit v ⟂ r: h' = h + Δv r × N̂ with N̂ = ĥ, so
    # cos i' = (cos i - ε sin i)/sqrt(1 + ε²), ε = Δv/v, i.e. i' = i + atan(ε)
    expected = i0 + math.atan(dvn / vc)
    print(f"normal burn {dvn} m/s at the ascending node: Δi = {math.degrees(inc - i0):.6f}° "
          f"(expected {math.degrees(expected - i0):.6f}°)")
    assert abs(inc - expected) < 1e-9


def test_event_kinds_geometry():
    mu = 3.986004415e14
    f2 = P.ForceModel(gravity_model="two_body")
    a0, e0 = 6968137.0, 0.01
    rp = a0 * (1 - e0)
    vp = math.sqrt(mu * (1 + e0) / rp)
    i0 = math.radians(60.0)
    r0 = np.array([rp, 0.0, 0.0])                      # periapsis on the node line, ω = 0
    v0 = vp * np.array([0.0, math.cos(i0), math.sin(i0)])
    period = 2 * math.pi * math.sqrt(a0 ** 3 / mu)
    t_end = T0 + 2.5 * period

    def z_at_1000km(t, r, v):
        return r[2] - 1.0e6

    t_end = T0 + 2.6 * period
    first = P.propagate(T0, r0, v0, [T0 + 10.0], f2)
    evs = ["periapsis", "apoapsis", ("argument_of_latitude", 90.0), ("ascending_node", "GCRF"), z_at_1000km]
    tr = P.propagate(T0 + 10.0, first.r_m[0], first.v_mps[0], [t_end], f2, events=evs)
    grid = np.arange(T0 + 10.0, t_end, 1.0)
    zg = tr.interpolate(grid)[0][:, 2] - 1.0e6
    n_cross = int(np.sum(np.sign(zg[1:]) != np.sign(zg[:-1])))
    kinds = {}
    for e in tr.events:
        kinds.setdefault(e.kind, []).append(e)
    assert len(kinds["periapsis"]) == 2 and len(kinds["apoapsis"]) == 3   # 2.6 revolutions from periapsis
    # Kepler: periapsis at whole periods from T0, apoapsis at half periods, r = a(1 ∓ e). Measured: times
    # within 0.095 µs (one float64 step of t_tt_s near 8e8 s is 0.12 µs, so 0.25 µs = 2 steps), radii
    # within 4.6 µm (integration at rtol 1e-11; limit 10 µm)
    for e in kinds["periapsis"]:
        assert abs(np.linalg.norm(e.r_m) - rp) < 1e-5
        assert abs((e.t_tt_s - T0) / period - round((e.t_tt_s - T0) / period)) * period < 2.5e-7
    for e in kinds["apoapsis"]:
        assert abs(np.linalg.norm(e.r_m) - a0 * (1 + e0)) < 1e-5
        assert abs((e.t_tt_s - T0) / period - 0.5 - round((e.t_tt_s - T0) / period - 0.5)) * period < 2.5e-7
    for e in kinds["argument_of_latitude_90"]:
        # u = 90°: the point of the orbit farthest from the equator (z maximal, r̂·ẑ = sin i)
        assert abs(e.r_m[2] / np.linalg.norm(e.r_m) - math.sin(i0)) < 1e-12
    assert len(kinds["ascending_node"]) == 2
    # root tolerance 1e-7 s (the float64 resolution of t_tt_s in 2025: 0.12 µs) × |v_z| ≤ 7 km/s → < 1 mm
    # (measured 0.89 mm at a node, |v_z| 6.6 km/s: one time step; 0.32 mm at z = 1000 km)
    for e in kinds["ascending_node"]:
        assert abs(e.r_m[2]) < 1e-3
    for e in kinds["z_at_1000km"]:
        assert abs(e.r_m[2] - 1.0e6) < 1e-3
    assert len(kinds["z_at_1000km"]) == n_cross == 6
    print("event kinds: periapsis/apoapsis radii, u = 90°, nodes and a custom g checked to < 1 mm")


def test_msis_per_step_approximation():
    """NRLMSISE-00 as q(t)·ρ_HP(x) with q tabulated every 60 s (numba path) vs MSIS at every stage (scipy)."""
    r0, v0 = _state()
    fm = P.ForceModel(drag_model="nrlmsise00", space_weather={"f107_sfu": 150.0, "f107a_sfu": 150.0, "ap": 15.0})
    tq = T0 + np.array([0.0, 3 * 3600.0])
    a = P.propagate(T0, r0, v0, tq, fm, SC)
    b = P.propagate(T0, r0, v0, tq, fm, SC, integrator="scipy")
    nodrag = P.propagate(T0, r0, v0, tq, P.ForceModel(), SC)
    d = np.linalg.norm(a.r_m[-1] - b.r_m[-1])
    eff = np.linalg.norm(b.r_m[-1] - nodrag.r_m[-1])
    print(f"3 h NRLMSISE-00: per-step vs per-stage density {d*1e3:.2f} mm (drag effect itself {eff:.2f} m)")
    # measured 0.24 mm of 12.9 m (0.002 %; 3.4 mm with the table interpolated linearly); limit 0.5 mm
    assert d < 5e-4


def test_msis_first_pass_tolerance_is_far_below_the_schemes_own_error(monkeypatch):
    """The first MSIS pass only places the 60 s ratio table, so it runs at rtol 1e-9 with steps up to 600 s
    (issue 15: it was half of every drag propagation's cost). Its effect on the result must stay small
    against the scheme's own approximation, measured as what one more pass (the table re-sampled along the
    final path) would change: 2 days at 590 km, 20×20 field, Sun/Moon, F10.7 150, Ap 15."""
    r0, v0 = _state()
    sw = {"f107_sfu": 150.0, "f107a_sfu": 150.0, "ap": 15.0}
    fm = P.ForceModel(gravity_model="field", degree=20, order=20, drag_model="nrlmsise00", space_weather=sw,
                      third_body=("sun", "moon"))
    tq = T0 + np.arange(0.0, 2 * DAY + 1, 3600.0)
    loose = P.propagate(T0, r0, v0, tq, fm, SC)
    monkeypatch.setattr(P, "_MSIS_PASS1_RTOL", 1e-11)
    monkeypatch.setattr(P, "_MSIS_PASS1_MAX_STEP_S", 120.0)
    tight = P.propagate(T0, r0, v0, tq, fm, SC)
    orig = P._integrate

    def three_pass(ctx, t0, y0, t1, rtol, atol, max_step_s, integrator, h_init):
        seg, h = orig(ctx, t0, y0, t1, rtol, atol, max_step_s, integrator, h_init)
        if integrator != "numba" or ctx.ipar[2] != P.atm.DRAG_MSIS:
            return seg, h
        tg = t0 + P._MSIS_GRID_S * np.arange(int(abs(t1 - t0) // P._MSIS_GRID_S) + 2)
        ctx.qtab = np.ascontiguousarray(P._msis_ratio_many(ctx, tg, seg.states(np.clip(tg, t0, t1))[:, :3]))
        ctx.par[14], ctx.par[15] = float(t0), P._MSIS_GRID_S
        seg, h = orig(ctx, t0, y0, t1, rtol, atol, max_step_s, "numba_hp", h_init)
        ctx.qtab = np.ones(1)
        return seg, h

    monkeypatch.setattr(P, "_integrate", three_pass)
    third = P.propagate(T0, r0, v0, tq, fm, SC)
    d_tol = np.linalg.norm(loose.r_m - tight.r_m, axis=1).max()
    d_scheme = np.linalg.norm(third.r_m - tight.r_m, axis=1).max()
    print(f"\n2 days: loose first pass moves the orbit {d_tol * 1e3:.4f} mm; one more pass {d_scheme * 1e3:.3f} mm")
    # measured 0.059 mm vs 6.0 mm (1 %; on the demo's 20-day planning horizon 0.046 vs 1.8 mm after 2 days).
    # Limits: 0.1 mm (far below a 1 arcsec pointing error, 2.9 m at 590 km) and 2 % of the scheme's own change
    assert d_tol < 1e-4
    assert d_tol < 0.02 * d_scheme



def test_msis_steps_converge_and_the_planning_cap():
    """The step's truncation error on the demo's 20-day planning horizon (590 km frozen, 20×20 field,
    NRLMSISE-00 fast path with F10.7 = F10.7a = 150, Ap = 15, Sun/Moon), against the same propagation at
    rtol 1e-13 with 60 s steps (which agrees with 45 s steps to 2 mm):

    - the propagator's default 120 s cap: 0.07 m. With the ratio table interpolated linearly it was
      6.6 m: the interpolant's slope jumps at every 60 s sample, and 120 s steps straddle one in phase,
      step after step (the two references then differed by 0.34 m). The table's cubic interpolant
      (``propagator._qval``, C1) removed that; limit 0.15 m;
    - the planning cap ``plan_verify.PLAN_MAX_STEP_S`` (the step left to the error control, 28 % fewer
      steps): 0.6 m, against a band of hundreds of metres and a 20-day drag forecast worth kilometres;
      limit 1.25 m."""
    from ops.plan_verify import PLAN_MAX_STEP_S

    r0, v0 = _state()
    sw = {"f107_sfu": 150.0, "f107a_sfu": 150.0, "ap": 15.0}
    fm = P.ForceModel(gravity_model="field", degree=20, order=20, drag_model="nrlmsise00", space_weather=sw,
                      third_body=("sun", "moon"))
    tq = T0 + np.arange(0.0, 20 * DAY + 1, 3600.0)
    ref = P.propagate(T0, r0, v0, tq, fm, SC, rtol=1e-13, max_step_s=60.0)
    default = P.propagate(T0, r0, v0, tq, fm, SC)
    plan = P.propagate(T0, r0, v0, tq, fm, SC, max_step_s=PLAN_MAX_STEP_S)
    d_def = np.linalg.norm(default.r_m - ref.r_m, axis=1).max()
    d_plan = np.linalg.norm(plan.r_m - ref.r_m, axis=1).max()
    print(f"\n20 days: 120 s cap {d_def:.3f} m ({default.n_steps} steps), planning cap {d_plan:.3f} m "
          f"({plan.n_steps} steps), reference {ref.n_steps} steps")
    assert d_def < 0.15
    assert d_plan < 1.25

@pytest.mark.oracle
@pytest.mark.slow
@pytest.mark.xdist_group("orekit")
def test_one_day_msis_fast_path_vs_exact_and_orekit():
    """Issue 17: 590 km 94° frozen, 1 day, EIGEN-6S 8×8 (Orekit's own file, read by both), NRLMSISE-00 with
    constant F10.7 = F10.7a = 150 sfu and Ap = 15, Sun and Moon, Cd·A/m = 2.2·4/970. The fast path
    (q(t)·ρ_HP(x), q tabulated every 60 s) against the scipy path calling pymsis at every stage, and
    both against Orekit 13.1.9's NumericalPropagator with its NRLMSISE00 (default switches: daily Ap).

    What remains against Orekit (4.7 m, 0.7 % of the 690 m drag displacement): Orekit's NRLMSISE00 takes
    the *apparent* local solar time from the Sun's true position, pymsis the *mean* one (UT + λ/15) of the
    NRLMSISE-00 reference code. On 2025-10-01 the equation of time is 10.3 min (2.6° of local time):
    pymsis point densities at 600 km differ from Orekit's by −4.1 … +4.7 %, and by −0.6 … +0.6 % once
    their longitude is moved by that 2.6° (measured while fixing this issue; not asserted here)."""
    from oracle import orekit
    from orekit_prop import orekit_propagator, run

    ok = orekit()
    gf = str(ok.data_dir / "Potential" / "eigen-6s.gfc")
    sw = {"f107_sfu": 150.0, "f107a_sfu": 150.0, "ap": 15.0}
    fm = P.ForceModel(gravity_file=gf, degree=8, order=8, drag_model="nrlmsise00", space_weather=sw,
                      third_body=("sun", "moon"))
    r0, v0 = _state()
    tq = T0 + np.array([0.0, 6 * 3600.0, 12 * 3600.0, DAY])
    fast = P.propagate(T0, r0, v0, tq, fm, SC)
    exact = P.propagate(T0, r0, v0, tq, fm, SC, integrator="scipy")
    nodrag = P.propagate(T0, r0, v0, tq, P.ForceModel(gravity_file=gf, degree=8, order=8,
                                                      third_body=("sun", "moon")), SC)
    prop, _mu = orekit_propagator(ok, T0, r0, v0, 8, 8, third_body=("sun", "moon"), drag_msis=(150.0, 150.0, 15.0),
                                  gravity_file=gf, mass_kg=SC.mass_kg, area_m2=SC.area_m2, cd=SC.cd)
    ro, _vo = run(ok, prop, tq)
    d_exact = np.linalg.norm(fast.r_m - exact.r_m, axis=1)
    d_ok = np.linalg.norm(fast.r_m - ro, axis=1)
    d_exact_ok = np.linalg.norm(exact.r_m - ro, axis=1)
    eff = np.linalg.norm(exact.r_m - nodrag.r_m, axis=1)
    print(f"\n1 day NRLMSISE-00 (EIGEN-6S 8x8, Sun/Moon): fast path vs MSIS at every stage {d_exact[-1]:.3f} m; "
          f"vs Orekit {d_ok[-1]:.2f} m (exact path {d_exact_ok[-1]:.2f} m) at 24 h; drag displacement {eff[-1]:.1f} m")
    # issue acceptance < 1 m; measured 0.005 m (the 60 s table of q along a first pass at fixed q,
    # interpolated by a cubic; 0.13 m when it was interpolated linearly); limit 0.01 m
    assert d_exact.max() < 0.01
    # issue acceptance < 5 m; measured 4.72 m (the apparent/mean local solar time, docstring); before this
    # issue the constant Ap ran MSIS's 3-hour ap mode (+4 % density against the daily mode): 19.3 m
    assert d_ok.max() < 5.0 and d_exact_ok.max() < 5.0
    assert eff[-1] > 500.0            # the drag is there to be compared: 685 m in the day


def test_msis_with_real_flux_history_records_what_it_used():
    """NRLMSISE-00 fed by the CSSI history (observed rows at 2025-10-01): the trajectory says so."""
    from pipeline.spaceweather_io import builtin_series

    r0, v0 = _state()
    sw = builtin_series()
    tr = P.propagate(T0, r0, v0, [T0 + 1800.0], P.ForceModel(drag_model="nrlmsise00"), SC, space_weather=sw)
    print("notes:", tr.notes)
    assert tr.notes and "observed" in tr.notes[0] and "predicted" not in tr.notes[0]
    with pytest.raises(ValueError, match="space-weather series"):
        P.propagate(T0, r0, v0, [T0 + 60.0], P.ForceModel(drag_model="nrlmsise00"), SC)
