"""Batch least-squares orbit fit (ops.orbit_fit).

- Synthetic truth (J2 + constant-density drag, drag scale 1.3): positions with 1 m white noise and 10
  gross outliers; the fit from a guess 100 m / 0.1 m/s off recovers the state and drag scale within
  the noise's formal uncertainty and rejects exactly the outliers.
- Failures: too few points, and non-convergence, raise OrbitFitError.
- Real data: the Sentinel-3A DORIS orbit (IDS/CNES SP3): fit 2018-12-25, predict 2018-12-26 with
  EGM2008 40x40 + Harris-Priester + Sun/Moon, and print the along-track error after 24 h.
"""
from __future__ import annotations

import numpy as np
import pytest

from ops import propagator as prop
from ops import timescales
from ops.elements import keplerian_to_cartesian
from ops.orbit_fit import OrbitFitError, fit_orbit, initial_state_from_ephemeris, to_rtn

T0 = 6.0e8


@pytest.fixture(scope="module")
def synthetic():
    force = prop.ForceModel(gravity_model="j2", drag_model="constant", density_kgpm3=5e-13)
    sc_true = prop.Spacecraft(500.0, 5.0, 2.2, drag_scale=1.3)
    r0, v0 = keplerian_to_cartesian(6378137.0 + 450e3, 1.2e-3, np.radians(94.0), 0.3, np.radians(90), 0.2)
    t = T0 - 86400.0 + np.arange(0, 86400.0 + 1, 60.0)
    tr = prop.propagate(T0, r0, v0, t, force, sc_true)
    rng = np.random.default_rng(42)
    y = tr.r_m + rng.normal(0.0, 1.0, tr.r_m.shape)
    bad = rng.choice(t.size, 10, replace=False)
    y[bad] += rng.normal(0, 200.0, (10, 3)) + 100.0
    return force, r0, v0, t, y, bad


def test_synthetic_truth_recovered_within_noise(synthetic):
    force, r0, v0, t, y, bad = synthetic
    guess_sc = prop.Spacecraft(500.0, 5.0, 2.2, drag_scale=1.0)
    f = fit_orbit(t, y, T0, r0 + [100.0, -60.0, 40.0], v0 + [0.1, -0.05, 0.08], force, guess_sc,
                  outlier_sigma=4.0)
    dr = np.linalg.norm(f.r_gcrf_m - r0)
    dv = np.linalg.norm(f.v_gcrf_mps - v0)
    sig = np.sqrt(np.diag(f.covariance))
    print(f"synthetic: {f.iterations} iterations, RMS {f.rms_m:.3f} m (1.73 m expected), |dr| {dr:.3f} m "
          f"(sigma {np.linalg.norm(sig[:3]):.3f}), |dv| {dv * 1e3:.4f} mm/s (sigma {np.linalg.norm(sig[3:6]) * 1e3:.4f}), drag scale {f.drag_scale:.4f} "
          f"+- {sig[6]:.4f} (truth 1.3), rejected {f.n_rejected}")
    assert set(np.nonzero(~f.used)[0]) == set(bad)
    # 3-D RMS of unit white noise per axis is sqrt(3); 1441 points pin it to a few %
    assert abs(f.rms_m - np.sqrt(3)) < 0.1
    # state and drag scale within 5 formal sigma (a chi-square tail of ~1e-5 for 7 parameters)
    assert np.all(np.abs(f.r_gcrf_m - r0) < 5 * sig[:3])
    assert np.all(np.abs(f.v_gcrf_mps - v0) < 5 * sig[3:6])
    assert abs(f.drag_scale - 1.3) < 5 * sig[6]
    assert dr < 1.0        # 1 m noise over 1441 points: the epoch position is known to decimetres
    assert np.allclose((f.rms_rtn_m ** 2).sum(), f.rms_m ** 2, rtol=1e-9)
    # cheaper state partials (J2 without drag) steer the iterations but cannot move the solution
    f2 = fit_orbit(t, y, T0, r0 + [100.0, -60.0, 40.0], v0 + [0.1, -0.05, 0.08], force, guess_sc,
                   partials_force=prop.ForceModel(gravity_model="j2"))
    print(f"J2-only partials: {f2.iterations} iterations, state difference "
          f"{np.linalg.norm(f2.r_gcrf_m - f.r_gcrf_m) * 1e3:.2f} mm")
    # converged to 1 mm RMS change: measured 0.06 mm apart; the limit is that convergence threshold
    # (README "same solution to < 1 mm"), wider than 2x because either fit may stop anywhere within it
    assert np.linalg.norm(f2.r_gcrf_m - f.r_gcrf_m) < 1e-3 and abs(f2.drag_scale - f.drag_scale) < sig[6]


def test_reused_partials_reach_the_same_solution(synthetic, monkeypatch):
    """The design matrix is recomputed only while a correction moves the position by more than
    ``REUSE_PARTIALS_M`` (10 m; issue 15). Against recomputing it every iteration (threshold 0), from a
    start 130 m / 0.14 m/s off: the same solution, within a small fraction of the formal sigma."""
    import ops.orbit_fit as of

    force, r0, v0, t, y, bad = synthetic
    sc = prop.Spacecraft(500.0, 5.0, 2.2, drag_scale=1.0)
    j2 = prop.ForceModel(gravity_model="j2")
    start = (r0 + [100.0, -60.0, 40.0], v0 + [0.1, -0.05, 0.08])
    reused = fit_orbit(t, y, T0, *start, force, sc, partials_force=j2)
    monkeypatch.setattr(of, "REUSE_PARTIALS_M", 0.0)
    fresh = fit_orbit(t, y, T0, *start, force, sc, partials_force=j2)
    d = np.linalg.norm(reused.r_gcrf_m - fresh.r_gcrf_m)
    sig = np.linalg.norm(np.sqrt(np.diag(fresh.covariance))[:3])
    print(f"reused partials: {reused.iterations} vs {fresh.iterations} iterations, state {d * 1e3:.4f} mm apart "
          f"(sigma {sig:.3f} m)")
    # measured 0.8 µm apart with the same 4 iterations (the demo's daily fit: 0.3 µm); limit 2 µm, five
    # orders below the 0.1 m formal sigma. The data are seeded, so both runs stop at the same iteration
    assert reused.iterations == fresh.iterations
    assert d < 2e-6 and abs(reused.drag_scale - fresh.drag_scale) < 1e-4 * np.sqrt(fresh.covariance[6, 6])


def test_failures_raise_orbit_fit_error(synthetic):
    force, r0, v0, t, y, bad = synthetic
    sc = prop.Spacecraft(500.0, 5.0, 2.2)
    with pytest.raises(OrbitFitError, match="too few"):
        fit_orbit(t[:10], y[:10], T0, r0, v0, force, sc)
    with pytest.raises(OrbitFitError, match="did not converge"):
        fit_orbit(t, y, T0, r0 + 2000.0, v0 + 2.0, force, sc, max_iterations=2)


def _sentinel3a_fit_and_predict(data_dir, degree):
    """Fit 2018-12-25 (2-minute DORIS points) with a degree x degree EGM2008 field + Harris-Priester +
    Sun/Moon, predict 2018-12-26; returns (fit, RTN difference truth − prediction [m], (N,3))."""
    from pipeline.ingest.service import read_ephemeris_file

    e = read_ephemeris_file(data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3")
    d0, _ = timescales.utc_day_bounds_tt_s("2018-12-26")
    fit_sel = (e.t_tt_s >= d0 - 86400.0) & (e.t_tt_s < d0)
    t, r = e.t_tt_s[fit_sel][::2], e.r_gcrf_m[fit_sel][::2]           # 2-minute points: 720
    ep, r0, v0 = initial_state_from_ephemeris(e.t_tt_s[fit_sel], e.r_gcrf_m[fit_sel],
                                              e.v_gcrf_mps[fit_sel], float(t[-1]))
    force = prop.ForceModel(gravity_model="field", gravity_file=str(data_dir / "gravity/EGM2008_120.gfc"),
                            degree=degree, order=degree, drag_model="harris_priester", third_body=("sun", "moon"))
    sc = prop.Spacecraft(1150.0, 10.0, 2.2)          # Sentinel-3A: ~1150 kg; area a round guess
    f = fit_orbit(t, r, ep, r0 + 30.0, v0 + 0.03, force, sc, partials_force=prop.ForceModel(gravity_model="j2"))
    pred_sel = (e.t_tt_s >= d0) & (e.t_tt_s < d0 + 86400.0)
    tp = prop.propagate(ep, f.r_gcrf_m, f.v_gcrf_mps, e.t_tt_s[pred_sel], force,
                        prop.Spacecraft(1150.0, 10.0, 2.2, drag_scale=f.drag_scale))
    d = to_rtn(e.r_gcrf_m[pred_sel] - tp.r_m, tp.r_m, tp.v_mps)
    print(f"Sentinel-3A {degree}x{degree} fit 2018-12-25: {f.iterations} iterations, RMS {f.rms_m:.2f} m "
          f"(R/T/N {f.rms_rtn_m.round(2)}), drag scale {f.drag_scale:.3f}, rejected {f.n_rejected}; "
          f"prediction after 24 h: along-track {d[-1, 1]:.1f} m, radial {d[-1, 0]:.1f} m, "
          f"cross {d[-1, 2]:.1f} m; max over the day |along| {np.abs(d[:, 1]).max():.1f} m, "
          f"|radial| {np.abs(d[:, 0]).max():.1f} m")
    return f, d


@pytest.mark.slow
def test_sentinel3a_fit_one_day_predict_next(data_dir):
    """Truth: the DORIS precise orbit (SP3) of the next day. Our model lacks solar radiation pressure,
    Earth/ocean tides and gravity beyond 40x40, which the DORIS orbit includes; measured fit RMS 3.06 m,
    24 h along-track -13.6 m (max 22.3 m over the day), radial max 9.9 m. Limits 2x those (issue 19):
    any frame or time-scale slip (1 ms of time = 7.5 m, growing) fails."""
    f, d = _sentinel3a_fit_and_predict(data_dir, 40)
    assert f.rms_m < 6.0
    assert np.abs(d[:, 1]).max() < 45.0
    assert abs(d[-1, 1]) < 27.0
    assert np.abs(d[:, 0]).max() < 20.0


@pytest.mark.slow
def test_sentinel3a_20x20_field_predicts_192m_along_track(data_dir):
    """The README's "20×20: 192 m": the same fit and prediction with a 20x20 field, against the same
    DORIS truth. The fit absorbs the missing degrees 21-40 into the drag scale (measured -0.73: not a
    physical value) and the state, fits to 4.55 m RMS, and the prediction is 191.9 m along-track after
    24 h (max 212.9 m over the day), 14x the 40x40 figure. Limits: 150-240 m at 24 h (±25 %: the figure
    the README quotes, not a bound chosen to pass), fit RMS < 9 m (2x)."""
    f, d = _sentinel3a_fit_and_predict(data_dir, 20)
    assert f.rms_m < 9.0
    assert 150.0 < abs(d[-1, 1]) < 240.0
    assert np.abs(d[:, 1]).max() < 2 * 212.9


@pytest.mark.slow
def test_stages_nodes_fit_prediction_on_sentinel3a(data_dir, warehouse):
    """The three stages on the ingested Sentinel-3A SP3: orbit_fit for 2018-12-26 from the GPS-like
    positions of 2018-12-25, prediction over 2018-12-26..27, nodes from the ingested data and — for a
    day with no ingested ephemeris — from the prediction (source column), within ~100 m of the real ones."""
    from pipeline.config import load_mission
    from pipeline.ingest.service import ingest_files
    from pipeline.stages import nodes, orbit_fit, prediction
    from pipeline.stages.base import StageContext

    ingest_files(warehouse, [data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"])
    cfg = load_mission(None, ["mission.satellite=L74", "spacecraft.mass_kg=1150", "spacecraft.area_m2=10",
                              "force_model.degree=8", "force_model.order=8", "force_model.drag_model=harris_priester",
                              "prediction.step_s=30", "prediction.days=2", "orbit.repeat_revs=385",
                              "orbit.repeat_days=27", "orbit.inclination_deg=98.65", "orbit.eccentricity=0.0011"])
    ctx = StageContext("2018-12-26", cfg, warehouse, "L74")
    r_fit = orbit_fit.run(ctx)
    assert r_fit.status == "ok", r_fit.message
    fit = warehouse.read("orbit_fit").to_pylist()[0]
    assert fit["status"] == "converged" and fit["n_points"] == 1440 and fit["rms_m"] < 50.0
    r_pred = prediction.run(ctx)
    assert r_pred.status == "ok", r_pred.message
    pe = warehouse.read("predicted_ephemeris")
    assert pe.num_rows == 2 * 86400 // 30
    r_nodes = nodes.run(ctx)
    assert r_nodes.status == "ok", r_nodes.message
    nc = warehouse.read("node_crossings").to_pylist()
    assert {r["source"] for r in nc} == {"ephemeris"} and len(nc) in (28, 29)
    gte = warehouse.read("ground_track_error").to_pylist()
    assert len(gte) == 14 and all(abs(r["error_m"]) < 1000.0 for r in gte)
    # the first node of the day has its relative error from the last node of the day before
    assert all(r["rel_error_m"] is not None and abs(r["rel_error_m"]) < 500.0 for r in gte)
    # a day with only the prediction: copy the prediction into a warehouse without ephemeris
    from pipeline.warehouse import Warehouse

    wh2 = Warehouse(warehouse.root.parent / "wh2")
    wh2.write("predicted_ephemeris", pe, date="2018-12-26")
    cfg2 = load_mission(None, ["nodes.grid_reference=config", f"nodes.reference_lon_deg={gte[0]['lon_ref_deg']}",
                               'nodes.reference_epoch_utc="' + gte[0]["reference_epoch_utc"].strftime("%Y-%m-%dT%H:%M:%S.%fZ") + '"',
                               "orbit.repeat_revs=385", "orbit.repeat_days=27", "orbit.inclination_deg=98.65",
                               "orbit.eccentricity=0.0011"])
    r2 = nodes.run(StageContext("2018-12-27", cfg2, wh2, "L74"))
    assert r2.status == "ok", r2.message
    pn = wh2.read("node_crossings").to_pylist()
    assert {r["source"] for r in pn} == {"predicted"}
    r3 = nodes.run(StageContext("2018-12-27", cfg, warehouse, "L74"))
    real = warehouse.read("node_crossings", ["2018-12-27"]).to_pylist()
    assert r3.status == "ok" and len(real) == len(pn)
    dt = max(abs(a["epoch_tt_s"] - b["epoch_tt_s"]) for a, b in zip(real, pn))
    dlon_m = max(abs(a["lon_deg"] - b["lon_deg"]) for a, b in zip(real, pn)) * np.pi / 180 * 6378137.0
    assert [a["rev"] for a in real] == [b["rev"] for b in pn]
    print(f"predicted vs real nodes on the second predicted day: max |dt| {dt * 1e3:.1f} ms, "
          f"max |dlon| {dlon_m:.1f} m")
    # 8x8 gravity, 24-48 h after the fit: measured ~20 ms (150 m along-track) and ~100 m in node
    # longitude; 0.1 s and 500 m leave room for the truncated field while catching a wrong day or rev
    assert dt < 0.1 and dlon_m < 500.0


@pytest.mark.slow
def test_grace_a_gps_orbit_fit_12h_predict_12h(data_dir):
    """GRACE-A (460 km) precise orbit from on-board GPS (CODE, Bernese; 2010-07-27, 10 s): fit the first
    12 h (one point a minute) with EGM2008 40x40 + NRLMSISE-00 (the built-in observed CSSI flux) +
    Sun/Moon, predict the next 12 h, print the errors."""
    from dataclasses import replace

    from pipeline.ingest.service import read_ephemeris_file
    from pipeline.spaceweather_io import builtin_series

    e = read_ephemeris_file(data_dir / "ephemeris/leo_gps_pod/grca_truth.csv", "GRCA")
    fit_sel = e.t_tt_s < e.t_tt_s[0] + 43200.0
    k = np.nonzero(fit_sel)[0][-1]
    force = prop.ForceModel(gravity_model="field", gravity_file=str(data_dir / "gravity/EGM2008_120.gfc"),
                            degree=40, order=40, drag_model="nrlmsise00", third_body=("sun", "moon"))
    sc = prop.Spacecraft(487.0, 1.0, 2.3)          # GRACE: ~487 kg, ~1 m^2 frontal area
    sw = builtin_series()
    f = fit_orbit(e.t_tt_s[fit_sel][::6], e.r_gcrf_m[fit_sel][::6], e.t_tt_s[k], e.r_gcrf_m[k],
                  e.v_gcrf_mps[k], force, sc, space_weather=sw, partials_force=prop.ForceModel(gravity_model="j2"))
    tp = prop.propagate(f.epoch_tt_s, f.r_gcrf_m, f.v_gcrf_mps, e.t_tt_s[~fit_sel], force,
                        replace(sc, drag_scale=f.drag_scale), space_weather=sw)
    d = to_rtn(e.r_gcrf_m[~fit_sel] - tp.r_m, tp.r_m, tp.v_mps)
    print(f"GRACE-A 12 h fit: RMS {f.rms_m:.2f} m (R/T/N {f.rms_rtn_m.round(2)}), drag scale {f.drag_scale:.2f}; "
          f"after 12 h: along {d[-1, 1]:.1f} m, radial {d[-1, 0]:.1f} m, cross {d[-1, 2]:.1f} m; {sw.status_note()}")
    # no SRP, tides or gravity beyond 40x40, a guessed area: metres of fit RMS (measured 2.0 m) and tens
    # of metres after 12 h (measured 37 m) — 10 m and 150 m bounds catch any frame/time/drag blunder
    assert f.rms_m < 10.0
    assert np.abs(d[:, 1]).max() < 150.0 and np.abs(d[:, 0]).max() < 20.0


def test_maneuver_arc_selection():
    """pipeline.stages.orbit_fit.maneuver_arc: the arc after the last flagged epoch when it spans
    fit.min_arc_s, else the arc before the first flag (partial: the prediction misses the maneuver)."""
    from pipeline.stages.orbit_fit import maneuver_arc

    t = 30.0 * np.arange(2880)                  # one day at 30 s
    idx = np.arange(t.size)
    flags = np.zeros(t.size, bool)
    same, note, part = maneuver_arc(t, flags, idx, 6000.0)
    assert same is idx and note == "" and not part
    flags[[1000, 1096]] = True                  # a Hohmann pair half a revolution apart
    after, note, part = maneuver_arc(t, flags, idx, 6000.0)
    assert after[0] == 1097 and after[-1] == 2879 and not part and "arc after the maneuver" in note
    flags[:] = False
    flags[[2700, 2796]] = True                  # 40 min of data after the second burn: too short
    before, note, part = maneuver_arc(t, flags, idx, 6000.0)
    assert before[0] == 0 and before[-1] == 2699 and part and "does not contain the maneuver" in note
