"""TMLA closed-loop simulation (ops/control.py, ops/tmla_sim.py, ops/montecarlo.py) against the paper's
Table 5 / Table 6 runs 8 and 11 and section-5 maneuver statistics (seed_tables.md)."""
import dataclasses
import math

import numpy as np
import pytest

from ops import montecarlo as mc
from ops import repeat as rp
from ops.control import TmlaController, displacement_gain_eq14
from ops.tmla_sim import FluxHistory, SimParams, hohmann_dv_mps, simulate_pc


@pytest.fixture(scope="module")
def daily_flux():
    """Real observed daily F10.7 (CSSI, packaged) — the DAILY1 history of the runs."""
    from pipeline.cli.cmd_simulate import builtin_space_weather
    s = builtin_space_weather()
    return FluxHistory(s.mjd0 + np.arange(len(s.f107_sfu)), s.f107_sfu)


def run8_params(**kw):
    # TMLA Table 5 run 8 (seed_tables.md row 8): 5.6 km, DLONG 23.0775680, COMP gains, rate gain 0.001,
    # osculating SMA 6769.34 km, e 0.00001, i 97.0116 deg, 230 kg, 1 m^2, Cd 2.2, epoch 1999-06-01,
    # DAILY1; 30 m noise (TMLA section 5: "all GMAS simulations"); Isp 250 s (Table 6).
    base = dict(dlong_deg=23.0775680, computed_gains=True, rate_gain=0.001, sma_m=6769340.0,
                sma_is_osculating=True, eccentricity=0.00001, inclination_deg=97.0116, mass_kg=230.0,
                area_m2=1.0, cd=2.2, isp_s=250.0, epoch_mjd_utc=51330.0, noise_sigma_m=30.0,
                flux_delay_days=1, n_orbits=3579, n_crossings=7157, swath_m=6000.0, start_mode=1)
    base.update(kw)
    return SimParams(**base)


@pytest.fixture(scope="module")
def run8(daily_flux):
    return simulate_pc(run8_params(), daily_flux, seed=0)


def test_run8_full_cycle_coverage(run8):
    s = run8.summary()
    print(f"\nrun 8 (PC model, DAILY1 1999-2000 observed flux): coverage {s['coverage_percent']:.3f} % "
          f"(paper 99.051 %), dV {s['dv_total_mps']:.2f} m/s (paper 23.78), fuel {s['fuel_kg']:.2f} kg "
          f"(Table 6: 2.22 at Isp 250 s), maneuvers {s['maneuver_orbit_fraction'] * 100:.1f} % of orbits "
          f"(paper 64.2 %), mean da {s['mean_delta_a_m']:.2f} m (paper 18.26), error "
          f"{s['error_min_m']:.0f}..{s['error_max_m']:.0f} m, {s['n_gaps']} gaps {s['uncovered_km']:.0f} km")
    assert s["n_crossings"] == 7157
    assert s["coverage_percent"] > 99.0          # issue 7 done-when; the paper: 99.051 %
    # one cycle is 3579 orbits at the 5.6 km spacing: ~229 days (TMLA: 220-230 days)
    assert 225.0 < s["duration_days"] < 232.0


def test_run8_delta_v_and_fuel_loose(run8):
    # Loose reference: the paper's DAILY1 was an older solar cycle's daily flux "approximating" the
    # Schatten prediction (not given), the GMAS density was Harris-Priester; ours is the observed
    # 1999-2000 flux with the eq. 12-13 fits. The decay (and so the dV) scales with the density, which
    # differs by tens of percent between such histories. Measured 25.56 m/s, 7.5 % above 23.78: limit 15 %.
    s = run8.summary()
    assert abs(s["dv_total_mps"] - 23.78) / 23.78 < 0.15
    # fuel: the rocket equation m0 (1 - exp(-dV / (Isp g0))), g0 = 9.80665 m/s^2, written here; it is the
    # paper's own relation: TMLA Table 6 run 8 prints 2.22 kg for 23.78 m/s at Isp 250 s, 230 kg
    def rocket_kg(dv):
        return 230.0 * (1 - math.exp(-dv / (250.0 * 9.80665)))
    assert abs(rocket_kg(23.78) - 2.22) < 0.005           # Table 6 prints 0.01 kg
    assert s["fuel_kg"] == pytest.approx(rocket_kg(s["dv_total_mps"]), rel=1e-9)
    # maneuver statistics of run 8 (TMLA section 5: 64.2 % of nodes, mean da 18.26 m, 1-79 m): the
    # control-law behaviour, loose because the noise draws and flux differ. Measured 57.3 % (6.9 points
    # off) and 21.95 m (20 % off): limits 14 points, 40 % (2x)
    assert abs(s["maneuver_orbit_fraction"] - 0.642) < 0.14
    assert abs(s["mean_delta_a_m"] - 18.26) / 18.26 < 0.4
    dv_sum = sum(m["dv_mps"] for m in run8.maneuvers)
    assert dv_sum == pytest.approx(s["dv_total_mps"], rel=1e-12)


def test_run11_dlong_off_collapses(daily_flux, run8):
    # Table 5 run 11: same elements, DLONG 23.0766006 (0.001 deg off): the paper gets 52.173 %
    # (155 gaps averaging 123.6 km). With this DLONG the grid steps 2.8 km instead of 5.6 km.
    r11 = simulate_pc(run8_params(dlong_deg=23.0766006), daily_flux, seed=0)
    s = r11.summary()
    print(f"\nrun 11: coverage {s['coverage_percent']:.3f} % (paper 52.173 %), {s['n_gaps']} gaps averaging "
          f"{s['gap_mean_km']:.1f} km (paper 155, 123.6 km); run 8: {run8.summary()['coverage_percent']:.3f} %")
    # measured 51.268 % (0.905 points below the paper), 156 gaps, 125.2 km: limits 2x those differences
    assert abs(s["coverage_percent"] - 52.173) < 1.8
    assert abs(s["n_gaps"] - 155) <= 3           # paper 155
    assert abs(s["gap_mean_km"] - 123.6) < 3.5   # paper 123.6 km


def test_mode1_then_fixed_grid(run8):
    # mode 1 only until the nominal altitude: the grid exists within the first 50 orbits and mode 2 holds
    modes = run8.node_mode
    first2 = int(np.argmax(modes == 2))
    assert 0 < first2 < 50 and np.all(modes[first2:] == 2)
    # the error after the grid is fixed stays inside the 0.4 km overlap budget most of the time
    e = run8.node_error_m[np.isfinite(run8.node_error_m)]
    assert np.mean(np.abs(e) < 400.0) > 0.9


def test_controller_sign_and_eq5():
    # a node east of the grid (positive error = orbit low) raises; west does not (TMLA section 3)
    i = math.radians(97.0)
    a = 6759.78e3
    c = TmlaController(23.0775680, gain=0.025, rate_gain=0.0, computed_gains=False, start_mode=2)
    c.step(10.0, a, i, 150.0, 381.6)                       # grid starts here
    d = c.step(10.0 - 23.0775680 + 0.001, a, i, 150.0, 381.6)
    sens = rp.dlong_sensitivity_deg_per_m(a, 0.0, i)
    assert d.mode == 2 and d.error_deg == pytest.approx(0.001, abs=1e-9)
    assert d.delta_a_m == pytest.approx(0.025 * 0.001 / sens, rel=1e-9)   # eq. 5 without rate term
    d2 = c.step(d.grid_lon_deg - 23.0775680 - 0.001, a, i, 150.0, 381.6)
    assert d2.error_deg < 0 and d2.delta_a_m == 0.0
    # eq. 14 at F10.7 = 150, H = 400 km: 0.08 + 150*(0.0083 - 0.013 + 0.0048) = 0.095
    assert displacement_gain_eq14(150.0, 400.0) == pytest.approx(0.095, abs=1e-12)


def test_hohmann_small_raise():
    # total dV of a small Hohmann raise -> (da/2a)*v (TMLA: half at each node); 18.26 m at 6760 km
    a = 6759.78e3
    dv1, dv2 = hohmann_dv_mps(a, a + 18.26)
    v = math.sqrt(rp.MU_M3PS2 / a)
    assert dv1 + dv2 == pytest.approx(18.26 / (2 * a) * v, rel=1e-5)
    assert dv1 == pytest.approx(dv2, rel=1e-5)


def test_montecarlo_members_independent(daily_flux):
    p = run8_params(n_orbits=400, n_crossings=799)
    members = [mc.Member(seed=s, flux_scale=f) for s, f in ((1, 1.0), (2, 1.0), (1, 1.2))]
    serial = mc.run_members(p, daily_flux, members, workers=1)
    again = mc.run_members(p, daily_flux, members[::-1], workers=2)[::-1]
    assert serial == again                       # pure function of (params, member): order/process free
    assert serial[0] != serial[1]                # the seed matters
    assert serial[2]["dv_total_mps"] > serial[0]["dv_total_mps"] * 1.05   # more flux, more drag, more dV
    summ = mc.summarize(serial)
    assert summ["n_runs"] == 3 and summ["coverage_percent"]["min"] <= summ["coverage_percent"]["max"]


def test_flux_history_gaps_fail_loudly():
    f = FluxHistory([51330, 51331, 51333], [150.0, 151.0, 152.0])
    assert f.at(51331.7) == 151.0
    with pytest.raises(ValueError, match="51332"):
        f.at(51332.2)


@pytest.mark.slow
def test_numerical_fidelity_short(daily_flux):
    # 40 orbits with the numerical propagator (4x4 gravity, Harris-Priester drag, Sun/Moon): the loop
    # closes (grid fixed, error bounded) and the node step agrees with DLONG. The node step of a
    # J2-designed orbit under 4x4 gravity differs from DLONG by up to ~1e-3 deg per orbit (tesserals):
    # 5e-3 deg tolerance on the mean step.
    from ops.tmla_sim import simulate_numerical
    p = run8_params(n_orbits=40, n_crossings=80)
    r = simulate_numerical(p, daily_flux, seed=0, force_model={
        "gravity": {"model": "field", "degree": 4, "order": 4}, "drag": {"model": "harris_priester"},
        "third_body": ["sun", "moon"]})
    step = -np.diff(np.unwrap(np.radians(r.node_lon_deg))) * 180 / math.pi
    print(f"\nnumerical: mean node step {step[5:].mean():.6f} deg vs DLONG 23.077568, "
          f"{len(r.maneuvers)} raises, dV {r.dv_total_mps:.3f} m/s, max |error| "
          f"{np.nanmax(np.abs(r.node_error_m)):.0f} m")
    assert abs(step[5:].mean() - 23.0775680) < 5e-3
    assert np.any(r.node_mode == 2)
    assert np.nanmax(np.abs(r.node_error_m)) < 5000.0
    assert r.dv_total_mps == pytest.approx(sum(m["dv_mps"] for m in r.maneuvers))
    asc = r.crossing_lon_deg[0::2]; desc = r.crossing_lon_deg[1::2]
    # descending node ~180 deg - DLONG/2 east of the ascending node of the same orbit
    off = (desc - asc - (180.0 - 23.0775680 / 2) + 180) % 360 - 180
    assert np.all(np.abs(off) < 0.05)


def test_itrf_longitude_grid_vs_frames():
    # the hourly-grid GCRF->ITRF used for node longitudes in the numerical fidelity against the full
    # IAU 2006/2000A transformation of ops.frames at 50 epochs over 10 days: linear interpolation of
    # Q and W over 1 h (nutation periods >= 5 days) leaves < 1e-9 rad; 1 cm at 6770 km is 1.5e-9 rad.
    from ops import frames
    from ops.tmla_sim import ItrfLongitude
    t0 = 1.5e8
    g = ItrfLongitude(t0, t0 + 10 * 86400.0)
    rng = np.random.default_rng(5)
    t = t0 + np.sort(rng.uniform(0, 10 * 86400.0, 50))
    r = rng.normal(size=(50, 3)); r[:, 2] *= 0.01
    r *= 6.77e6 / np.linalg.norm(r, axis=1)[:, None]
    ri, _ = frames.transform_state(t, r, np.zeros_like(r), "GCRF", "ITRF")
    lon_ref = np.degrees(np.arctan2(ri[:, 1], ri[:, 0]))
    lon = np.array([g.lon_deg(tk, rk) for tk, rk in zip(t, r)])
    err_m = np.radians(np.abs((lon - lon_ref + 180) % 360 - 180)) * 6.77e6
    print(f"\ngrid ITRF longitude vs ops.frames: max {err_m.max() * 1e3:.3f} mm at orbit radius")
    assert err_m.max() < 0.01
