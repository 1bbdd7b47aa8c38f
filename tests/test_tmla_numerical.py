"""TMLA closed loop at numerical fidelity (ops/control.py lag compensation, ops/tmla_sim.py node
signature): why the eq. 14 computed gains lost the track with the numerical propagator, and that the
corrected loop holds it (seed 000 sections 3-5, Table 5 run 8)."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from ops import repeat as rp  # noqa: E402
from ops.control import TmlaController  # noqa: E402
from ops.tmla_sim import (HOHMANN_LAG_FRACTION, FluxHistory, fit_node_signature, hohmann_dv_mps,  # noqa: E402
                          simulate_numerical)
from test_tmla_sim import run8_params  # noqa: E402


@pytest.fixture(scope="module")
def daily_flux():
    from pipeline.cli.cmd_simulate import builtin_space_weather
    s = builtin_space_weather()
    return FluxHistory(s.mjd0 + np.arange(len(s.f107_sfu)), s.f107_sfu)


def test_hohmann_pair_lag_fraction_vs_propagator():
    # A Hohmann raise, half at the ascending node and half at the next descending node, lengthens the
    # next node-to-node interval by 3/4 of the full period change and the one after by all of it
    # (Kepler: the first half-orbit is half a transfer-orbit period at a + da/2). Measured with the
    # numerical propagator (J2, no drag) against the same arc without burns: 0.7497, 3e-4 from Kepler
    # (J2 short-period terms change the period change of a 200 m raise by < 0.5 %); tolerance 6e-4 (2x).
    from ops import propagator as prop
    from ops.elements import keplerian_to_cartesian
    a, inc = 6759.7e3, math.radians(97.0116)
    r0, v0 = keplerian_to_cartesian(a, 1e-5, inc, 0.3, math.radians(90.0), -math.radians(90.0))
    r0 = np.asarray(r0, float).reshape(3); v0 = np.asarray(v0, float).reshape(3)
    fm = prop.ForceModel.from_dict({"gravity": {"model": "j2"}})
    sc = prop.Spacecraft(230.0, 1.0, 2.2)
    pn = float(rp.nodal_period_s(a, 0.0, inc))
    kw = dict(events=("ascending_node",), rtol=1e-12)
    t0 = 0.0
    ev = prop.propagate(t0, r0, v0, [t0 + 1.2 * pn], fm, sc, **kw).events
    n0 = next(e for e in ev if e.kind == "ascending_node")
    da = 200.0
    dv1, dv2 = hohmann_dv_mps(a, a + da)
    burns = [prop.ImpulsiveBurn(n0.t_tt_s, (0.0, dv1, 0.0)),
             prop.ImpulsiveBurn.at_event(("descending_node"), 1, (0.0, dv2, 0.0))]

    def node_times(b):
        tr = prop.propagate(n0.t_tt_s, n0.r_m, n0.v_mps, [n0.t_tt_s + 2.3 * pn], fm, sc, burns=b, **kw)
        t = [e.t_tt_s for e in tr.events if e.kind == "ascending_node" and e.t_tt_s > n0.t_tt_s + 60]
        return np.diff([n0.t_tt_s] + t[:2])

    d = node_times(burns) - node_times([])
    frac = d[0] / d[1]
    print(f"\nHohmann pair of {da:.0f} m: node intervals longer by {d[0]:.4f} s and {d[1]:.4f} s; "
          f"first-orbit fraction {frac:.4f} (Kepler 0.75)")
    assert frac == pytest.approx(1.0 - HOHMANN_LAG_FRACTION, abs=6e-4)   # measured 0.7497: 3e-4 off (2x)
    # the full change is the period change of da: dP/da = 3P/(2a)
    assert d[1] == pytest.approx(1.5 * pn / a * da, rel=0.01)


def _linear_loop(lag_plant, lag_ctrl, kd=0.12, kr=0.001, n=1500, linear=True):
    """The node-error dynamics of the controller (ops.control docstring) in degrees: drag g per orbit²,
    a raise u = sens·da reaching the coming step by (1 − w) and the next by w; constant gain, no noise.
    Returns the mode-2 errors (deg)."""
    i = math.radians(97.0116)
    a = 6759.7e3
    sens = float(rp.dlong_sensitivity_deg_per_m(a, 0.0, i))
    dl = 23.0775680
    c = TmlaController(dl, gain=kd, rate_gain=kr, computed_gains=False, start_mode=2, lag_fraction=lag_ctrl)
    g = 1e-4                       # deg/orbit² of eastward drift acceleration (drag), keeps raises > 0
    e, drift, u_prev = 1.3 * g / kd, 0.0, g    # 30 % above the steady state g/k_d: raises stay > 0
    lon = 0.0
    out = []
    c.step(lon, a, i, 150.0, 381.0)
    for _ in range(n):
        lon = lon - dl
        dec = c.step(lon + e, a, i, 150.0, 381.0)
        assert dec.delta_a_m > 0.0 or not linear   # stays in the linear (two-sided) regime
        u = sens * dec.delta_a_m
        drift = drift + g - (1 - lag_plant) * u - lag_plant * u_prev
        e, u_prev = e + drift, u
        out.append(dec.error_deg)
    return np.array(out)


def _decay_per_orbit(err):
    # envelope decay of the oscillation about its steady state, from the late part of the run
    x = err[200:] - err[-200:].mean()
    a1 = np.abs(x[:300]).max()
    a2 = np.abs(x[600:900]).max()
    return (a2 / a1) ** (1.0 / 600.0)


def test_lag_compensation_restores_pc_loop_roots():
    # Closed form (reference): the PC-model loop e_{j+1} - 2e_j + e_{j-1} = -u_j with
    # u_j = k_d e_j + c (e_j - e_{j-1}) has z^2 - (2 - k_d - c) z + (1 - c) = 0: complex roots of modulus
    # sqrt(1 - c), c = k_r * 86400 s / P. The Hohmann-lag plant with the compensated law must decay at that
    # rate; with the uncompensated law it grows (|z| = 1.0074 for k_d = 0.12, k_r = 0.001).
    # Tolerance 5e-4 per orbit on the modulus: the envelope estimate over 600 orbits with the ~18-orbit
    # oscillation sampled once per orbit (peak-sampling error < 3 % of the amplitude -> 5e-5 per orbit).
    pn = float(rp.nodal_period_s(6759.7e3, 0.0, math.radians(97.0116)))
    c = 0.001 * 86400.0 / pn
    z_pc = math.sqrt(1.0 - c)
    pc = _decay_per_orbit(_linear_loop(0.0, 0.0))
    comp = _decay_per_orbit(_linear_loop(HOHMANN_LAG_FRACTION, HOHMANN_LAG_FRACTION))
    x = _linear_loop(HOHMANN_LAG_FRACTION, 0.0, n=400, linear=False)
    growth = np.abs(x[300:] - x[300:].mean()).max() / np.abs(x[50:150] - x[50:150].mean()).max()
    print(f"\nloop root modulus per orbit: closed form {z_pc:.5f}, PC plant {pc:.5f}, Hohmann plant with "
          f"compensation {comp:.5f}; without: amplitude x{growth:.2f} over 250 orbits")
    # measured: the PC plant equals the closed form to the 5 printed digits, the compensated Hohmann
    # plant is 5e-5 below it: limit 1e-4 (2x)
    assert pc == pytest.approx(z_pc, abs=1e-4)
    assert comp == pytest.approx(z_pc, abs=1e-4)
    # Uncompensated: the same loop with the raise reaching the next step by w = HOHMANN_LAG_FRACTION,
    # e_{j+1} - 2e_j + e_{j-1} = -(1-w)u_j - w u_{j-1}, has the cubic
    # z^3 + ((1-w)(k_d+c) - 2) z^2 + (1 - (1-w)c + w(k_d+c)) z - wc = 0, written here (README: 1.0074).
    w, kd = HOHMANN_LAG_FRACTION, 0.12
    z_unc = float(np.abs(np.roots([1.0, (1 - w) * (kd + c) - 2.0, 1.0 - (1 - w) * c + w * (kd + c), -w * c])).max())
    print(f"uncompensated closed-form root {z_unc:.5f} per orbit: {z_unc ** 250:.2f}x over 250 orbits")
    assert z_unc == pytest.approx(1.0074, abs=5e-5)
    # the controller's loop diverges at that rate: measured x5.20 against the closed form's 6.39 over 250
    # orbits (window peaks of an 18-orbit oscillation with its transient); limit a factor 2 either way
    # (the root within +-0.0028 per orbit; a damped loop gives < 1, a doubled lag ~x40)
    assert z_unc ** 250 / 2.0 < growth < 2.0 * z_unc ** 250


def test_node_signature_fit_recovers_constructed_harmonics():
    # Constructed node sequence: lambda_j = l0 - j DLONG + drift terms + known harmonics in lambda_j
    # (m = 1..8, up to 200 m) + 30 m noise, 47 nodes (3 days). The fit must return each harmonic to < 20 m:
    # the noise over 47 points gives sigma ~ 30 m * sqrt(2/47) ~ 6 m per coefficient, and the largest of
    # 16 such errors is ~2 sigma; 20 m is ~3 sigma (a wrong model or aliasing gives errors of ~100 m).
    rng = np.random.default_rng(3)
    m_per_deg = math.radians(1.0) * rp.RE_TMLA_M
    dl = 23.0775680
    n = 47
    j = np.arange(n)
    amp_c = rng.uniform(-200, 200, 8) / m_per_deg
    amp_s = rng.uniform(-200, 200, 8) / m_per_deg
    base = 40.0 - j * dl + (2e-4 * j + 3e-5 * j * j)
    lon = base.copy()
    for _ in range(5):   # the harmonics are functions of the node longitude itself
        mm = np.radians(lon)[:, None] * np.arange(1, 9)
        lon = base + np.cos(mm) @ amp_c + np.sin(mm) @ amp_s
    lon = lon + rng.normal(0, 30.0, n) / m_per_deg
    lon = (lon + 180) % 360 - 180
    sig = fit_node_signature(lon, dl, 8)
    err_m = np.abs(np.r_[sig.cos_deg - amp_c, sig.sin_deg - amp_s]) * m_per_deg
    print(f"\nnode signature fit: max coefficient error {err_m.max():.1f} m")
    assert err_m.max() < 20.0


@pytest.mark.slow
def test_numerical_run8_computed_gains_hold_the_track(daily_flux):
    # Table 5 run 8 (mode 1 from the Table 5 elements, computed gains eq. 14, rate gain 0.001, 30 m noise,
    # DAILY1 flux) with the numerical propagator (8x8 EGM2008, Harris-Priester, Sun/Moon), 400 orbits
    # (26 days). Corrected loop: the error stays in |e| < 550 m — the paper's Figure 10 range with all
    # perturbations is about 0.8 km (+-400 m) and we allow 150 m for the different noise draw and flux.
    # The uncorrected law (both corrections off) must leave that band by kilometres (it did: 69-76 %
    # coverage over the cycle, westward excursions of 10-40 km): < -2000 m within the same 400 orbits.
    p = run8_params(n_orbits=400, n_crossings=799)
    fm = {"gravity": {"model": "field", "degree": 8, "order": 8}, "drag": {"model": "harris_priester"},
          "third_body": ["sun", "moon"]}
    fixed = simulate_numerical(p, daily_flux, seed=0, force_model=fm)
    import dataclasses
    raw = simulate_numerical(dataclasses.replace(p, lag_compensation=False, signature_days=0.0), daily_flux,
                             seed=0, force_model=fm)
    ef, er = fixed.node_error_m, raw.node_error_m
    sf, sr = fixed.summary(), raw.summary()
    print(f"\nnumerical run 8, 400 orbits: corrected error {np.nanmin(ef):.0f}..{np.nanmax(ef):.0f} m, "
          f"{sf['maneuver_orbit_fraction'] * 100:.1f} % orbits with a raise (paper 64.2 %), mean da "
          f"{sf['mean_delta_a_m']:.1f} m (paper 18.26); uncorrected {np.nanmin(er):.0f}..{np.nanmax(er):.0f} m, "
          f"{sr['maneuver_orbit_fraction'] * 100:.1f} %, mean da {sr['mean_delta_a_m']:.1f} m")
    assert np.nanmax(np.abs(ef)) < 550.0
    assert np.nanmin(er) < -2000.0
    # the corrected loop flies small raises like the paper's run 8 (mean 18.26 m, 1-79 m; loose +-50 %:
    # 26 days only, with the start transient); the uncorrected one chases the tesseral signature with a
    # few big ones (> 50 m mean)
    assert abs(sf["mean_delta_a_m"] - 18.26) / 18.26 < 0.5
    assert sr["mean_delta_a_m"] > 50.0


# ---- the README's numerical-fidelity closed loop, on a shortened run ---------------------------------
# The README's configuration (examples/tmla_run8.toml with control.fidelity=numerical: 8x8 EGM2008,
# NRLMSISE-00 from the CSSI flux history, Sun/Moon, both loop corrections) for 1000 orbits (64 days) of
# the 3579-orbit cycle, noise seed 0 — a full cycle of each run costs ~40 s, two would break the suite's
# budget. Equator coverage after 1000 of the cycle's orbits is ~28 % by construction, so the figure
# checked is the coverage of the part of the equator the run's tracks span, written here (not
# ops.coverage): sort the 1999 crossing longitudes, keep the spacings d < 2 x 5.6 km (neighbouring tracks;
# the larger ones are the not-yet-filled bands), coverage = 1 - sum(max(0, d - swath)) / sum(d). For a
# full cycle every spacing is a neighbour spacing and this is TMLA's coverage.
N_ORBITS_SHORT = 1000


def _spanned_coverage_percent(crossing_lon_deg, spacing_km=5.6, swath_km=6.0, radius_m=6378140.0):
    lon = np.sort((np.asarray(crossing_lon_deg, float) + 180.0) % 360.0 - 180.0)
    d_km = np.radians(np.diff(np.r_[lon, lon[:1] + 360.0])) * radius_m / 1e3
    inner = d_km < 2.0 * spacing_km
    gaps = np.clip(d_km[inner] - swath_km, 0.0, None)
    return 100.0 * (1.0 - gaps.sum() / d_km[inner].sum()), float(gaps.max()), int(inner.sum())


def _short_numerical_run(eccentricity):
    from pipeline import config as cfgmod
    from pipeline.cli.cmd_simulate import result_summary, run_config

    n = N_ORBITS_SHORT
    cfg = cfgmod.load_mission(str(Path(__file__).resolve().parents[1] / "examples" / "tmla_run8.toml"),
                              ["control.fidelity=numerical", f"control.n_orbits={n}",
                               f"coverage.n_crossings={2 * n - 1}", f"orbit.eccentricity={eccentricity}"])
    res = run_config(cfg, seed=0)
    s = result_summary(cfg, res)
    cov, gap_max_km, n_inner = _spanned_coverage_percent(res.crossing_lon_deg[: 2 * n - 1])
    print(f"\nnumerical, e {eccentricity}, {n} orbits, seed 0: spanned coverage {cov:.4f} % ({n_inner} neighbour "
          f"spacings, largest gap {gap_max_km * 1e3:.0f} m), dV {s['dv_total_mps']:.2f} m/s, "
          f"{s['maneuver_orbit_fraction'] * 100:.1f} % orbits with a raise, error {s['error_min_m']:.0f}.."
          f"{s['error_max_m']:.0f} m")
    return s, cov, gap_max_km, n_inner


@pytest.mark.slow
def test_numerical_run8_short_run_coverage():
    """Table 5 run 8 (e 0.00001, not frozen), 1000 orbits. Measured: spanned coverage 99.855 % (largest
    gap 339 m), dV 6.48 m/s, 65.8 % of orbits with a raise, error -390..362 m. Limits: uncovered at most
    2x the measured 0.145 % (99.71 %); |error| < 550 m (TMLA Figure 10's ±400 m with all perturbations,
    +150 m for a different noise draw and flux, as the 400-orbit test above); dV ±10 % (seeded and
    deterministic; a density model change moves it by a few %). The full cycle's 98.9-99.1 % is lower:
    the descending crossings' ±1.9 km swing over the ~95-day eccentricity cycle (README) is only
    two-thirds sampled in 64 days."""
    s, cov, gap_max_km, n_inner = _short_numerical_run(0.00001)
    assert s["n_orbits"] == N_ORBITS_SHORT and n_inner > 1800
    assert cov > 100.0 - 2 * 0.145
    assert gap_max_km < 2 * 0.337          # the largest gap, 2x the measured 337-339 m
    assert s["max_abs_error_m"] < 550.0
    assert abs(s["dv_total_mps"] - 6.48) / 6.48 < 0.10
    assert abs(s["maneuver_orbit_fraction"] - 0.656) < 0.10


@pytest.mark.slow
def test_numerical_run9_frozen_short_run_coverage():
    """Table 5 run 9 (frozen, e 0.001398), 1000 orbits. Measured: spanned coverage 99.9992 % (largest
    gap 22 m), dV 6.36 m/s, error -367..377 m. Limits: largest gap < 50 m and uncovered < 0.002 %
    (2x); the frozen orbit has no descending-node swing, so the gaps stay tens of metres where run 8's
    reach 339 m — the reason run 9 holds 99.54 % over the full cycle (paper 99.610 %)."""
    s, cov, gap_max_km, n_inner = _short_numerical_run(0.001398)
    assert s["n_orbits"] == N_ORBITS_SHORT and n_inner > 1800
    assert gap_max_km < 0.050
    assert cov > 100.0 - 0.002
    assert s["max_abs_error_m"] < 550.0
    assert abs(s["dv_total_mps"] - 6.36) / 6.36 < 0.10
