"""A maintenance plan made from a prediction of a real orbit (Sentinel-3A, IDS DORIS SP3, first state)
is verified by numerical propagation with its burns: the ground track stays in its band over the whole
planned cycle and the eccentricity vector moves as eqs. 26-27 predict. Modest force model (J2 + a
constant density) so it runs in about a second; the predicted and simulated band edges are printed."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ops import geodesy
from ops import plan_verify as pv
from ops.propagator import ForceModel, Spacecraft, propagate

SP3 = "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"
BAND_M, RESTART_M = 1000.0, 800.0


@pytest.fixture(scope="module")
def scenario(data_dir):
    from pipeline.ingest import sp3
    from pipeline.ingest.base import IngestOptions, SourceFile

    p = data_dir / SP3
    t = sp3.parse(p.read_bytes(), SourceFile(p.name, str(p), ""), IngestOptions()).tables["ephemeris"]
    t0 = t["epoch_tt_s"][0].as_py()
    r0 = np.array([t[c][0].as_py() for c in ("x_m", "y_m", "z_m")])
    v0 = np.array([t[c][0].as_py() for c in ("vx_mps", "vy_mps", "vz_mps")])
    force = ForceModel.from_dict({"gravity": {"model": "j2"}, "drag": {"model": "constant", "density_kgpm3": 1e-12}})
    sc = Spacecraft(970.0, 4.0, 2.2, isp_s=220.0)
    # the "prediction": two days, 60 s, node events
    pred = propagate(t0, r0, v0, t0 + np.arange(0.0, 2 * 86400.0 + 1, 60.0), force=force, spacecraft=sc,
                     events=("ascending_node", "descending_node"))
    # reference grid: DLONG = the node shift of the first revolutions (the orbit starts on the ideal SMA),
    # grid longitude 600 m west of the first node (the track starts 600 m east of the reference)
    _, lon = pv._node_lons_deg(pred.events)
    dlong = -float(np.mean(geodesy.wrap_lon_deg(np.diff(lon[:3]))))
    lon_ref = float(lon[0] - 600.0 / geodesy.equatorial_arc_m(1.0))
    return dict(t0=t0, r0=r0, v0=v0, force=force, sc=sc, pred=pred, dlong=dlong, lon_ref=lon_ref)


@pytest.mark.parametrize("mode", ["hohmann_pair", "apsis"])
def test_maintenance_plan_verified_by_propagation(scenario, mode):
    s = scenario
    pred = s["pred"]
    plan = pv.plan_from_prediction(pred.t_tt_s, pred.r_m, pred.v_mps, pv.nodes_from_events(pred.events), s["lon_ref"], s["dlong"], 0,
                                   BAND_M, RESTART_M, None, 10 * 86400.0, 970.0, 4.45, 220.0, mode=mode)
    print(f"\n[{mode}] {plan.message}; decay {plan.decay.decay_m_per_day:.2f} m/day, offset fit rms {plan.fit_rms_m:.2f} m")
    assert plan.edge == "east" and plan.burns
    span = plan.t_edge_tt_s - s["t0"] + plan.cycle_s
    ver = pv.verify_plan(s["t0"], s["r0"], s["v0"], plan, span, s["force"], s["sc"], s["lon_ref"], s["dlong"], 0,
                         BAND_M)
    print(f"[{mode}] predicted band edges {plan.pred_offset_min_m:.1f} .. {plan.pred_offset_max_m:.1f} m; "
          f"simulated {ver.sim_offset_min_m:.1f} .. {ver.sim_offset_max_m:.1f} m over {ver.node_offset_m.size} nodes")
    print(f"[{mode}] {ver.message}")
    # all burns applied at their events, within one minute of the predicted impulse epochs
    assert len(ver.burn_epochs_tt_s) == len(plan.burns)
    for pb, t in zip(plan.burns, ver.burn_epochs_tt_s):
        assert abs(t - pb.t_tt_s) < 60.0
    assert ver.passed, ver.message
    # the simulated west turn lies near the predicted one (the parabola); κ comes from the fitted decay
    # and the eq. 12 slope, so this checks section 4.2's model too. Measured 41.2 m (Hohmann pair) and
    # 18.5 m (apsis) of a 2000 m band: limit 85 m (2x the larger)
    assert abs(ver.sim_offset_min_m - plan.pred_offset_min_m) < 85.0
    # the track returns east at the end of the planned cycle (last node within 25 % of W of restart)
    assert abs(ver.node_offset_m[-1] - RESTART_M) < 0.25 * 1600.0


def test_the_check_ends_where_the_next_maintenance_falls_due(scenario):
    """ops.plan_verify.verify_plan: a cycle that returns to the restart point before its planned end (the
    year run's 2026-02-03: the drift acceleration beyond the 20-day forecast was larger than planned; the
    track was back at 800 m 2.3 days early and reached 2037 m by the planned end) is checked up to that
    return, where the next daily plan burns. Here the planned cycle is stretched by 30 % to the same
    effect: the check passes and says when the next maintenance is due; a burn too weak to turn the
    track west (10 % of the planned ΔV) gets no such allowance and fails."""
    import dataclasses

    s = scenario
    pred = s["pred"]
    plan = pv.plan_from_prediction(pred.t_tt_s, pred.r_m, pred.v_mps, pv.nodes_from_events(pred.events), s["lon_ref"],
                                   s["dlong"], 0, BAND_M, RESTART_M, None, 10 * 86400.0, 970.0, 4.45, 220.0)
    long = dataclasses.replace(plan, cycle_s=1.3 * plan.cycle_s)
    span = long.t_edge_tt_s - s["t0"] + long.cycle_s
    ver = pv.verify_plan(s["t0"], s["r0"], s["v0"], long, span, s["force"], s["sc"], s["lon_ref"], s["dlong"], 0, BAND_M)
    print(ver.message)
    assert ver.passed and "next maintenance due" in ver.message, ver.message
    assert ver.node_offset_m[-1] >= plan.restart_used_m and ver.node_offset_m[-2] < plan.restart_used_m
    weak = dataclasses.replace(long, burns=[dataclasses.replace(b, burn=dataclasses.replace(
        b.burn, dv_t_mps=0.1 * b.burn.dv_t_mps)) for b in long.burns])
    ver = pv.verify_plan(s["t0"], s["r0"], s["v0"], weak, span, s["force"], s["sc"], s["lon_ref"], s["dlong"], 0, BAND_M)
    print(ver.message)
    assert not ver.passed and ver.sim_offset_max_m > BAND_M


def test_an_orbit_that_does_not_decay_gets_no_plan_and_no_failure(scenario, monkeypatch):
    """Jason-2 at 1336 km (the replay's 2008-09-01 batch): the fitted SMA rate of a prediction is noise
    around zero (+0.079 m/day measured), which used to fail the stage ("no drag-driven plan"). No
    maintenance cycle exists without decay: the plan has no burn, says why and gives the offsets over
    the horizon, and says when they leave the band. Here the decay fit is replaced by +0.079 m/day on
    the scenario's prediction (which starts 600 m east): over 1 day the offsets stay in the band; over
    10 days the prediction's own eastward drift takes them past it."""
    import dataclasses

    s = scenario
    pred = s["pred"]
    real = pv.mv.decay_rate_from_ephemeris

    def rising(*a, **k):
        return dataclasses.replace(real(*a, **k), decay_mps=0.079 / 86400.0)

    monkeypatch.setattr(pv.mv, "decay_rate_from_ephemeris", rising)
    for days, leaves in ((1.0, False), (10.0, True)):
        plan = pv.plan_from_prediction(pred.t_tt_s, pred.r_m, pred.v_mps, pv.nodes_from_events(pred.events),
                                       s["lon_ref"], s["dlong"], 0, BAND_M, RESTART_M, None, days * 86400.0, 970.0,
                                       4.45, 220.0)
        print(plan.message)
        assert plan.burns == [] and plan.edge == "none"
        assert plan.message.startswith("predicted SMA does not decay (+0.079 m/day): no drag-driven maintenance")
        assert ("beyond the band" in plan.message) is leaves
        assert (plan.pred_offset_max_m > BAND_M) is leaves and plan.pred_offset_min_m > 400.0


@pytest.mark.parametrize("mode", ["hohmann_pair", "apsis"])
def test_stage_build_plan_products(scenario, tmp_path, mode):
    """The maneuver_plan stage core on the same prediction: table rows, the load and the OPM parse back
    and match the rows (their products.verify hooks), and the verification result is recorded."""
    from pipeline.config import load_mission
    from pipeline.stages.maneuver_plan import build_plan
    from products.ccsds.opm import parse_opm
    from products.uplink.maneuver import verify_maneuver_load

    s = scenario
    pred = s["pred"]
    t_node0 = next(e.t_tt_s for e in pred.events if e.kind == "ascending_node")
    cfg = load_mission(None, [f"control.dlong_deg={s['dlong']!r}", "orbit.repeat_revs=385",
                              "orbit.repeat_days=27", "force_model.gravity_model=\"j2\"",
                              "force_model.drag_model=\"constant\"", "force_model.third_body=[]",
                              "atmosphere.density_kgpm3=1e-12", "spacecraft.mass_kg=970.0",
                              "maneuver.horizon_days=10.0", f"maneuver.burn_mode=\"{mode}\""])
    # the grid as the nodes stage would hold it: rev 0 at the first node, 600 m west of it
    from ops.nodes import LinearGrid

    grid = LinearGrid(t_node0, s["lon_ref"], s["dlong"], float(np.mean(np.diff(pv.nodes_from_events(pred.events)[0]))))
    b = build_plan(pred.t_tt_s, pred.r_m, pred.v_mps, cfg, "2018-12-25", "L74", grid)
    print(f"\nstage: {b.message}")
    nb = 2 if mode == "hohmann_pair" else 1
    assert b.table.num_rows == nb and b.table.column("kind").to_pylist() == ["maintenance"] * nb
    assert b.table.column("verification_status").to_pylist() == ["passed"] * nb
    assert b.verification.passed
    rows = b.table.to_pylist()
    for r in rows:
        r["ignition_utc"] = np.datetime64(r["ignition_utc"].replace(tzinfo=None), "ns")
    assert verify_maneuver_load(b.load_text, rows, 4.45) == []
    opm = parse_opm(b.opm_text)
    assert len(opm.maneuvers) == nb
    assert opm.maneuvers[0].dv_mps[1] == pytest.approx(rows[0]["dv_t_mps"], abs=1e-15)
    assert opm.maneuvers[0].delta_mass_kg == pytest.approx(-rows[0]["fuel_kg"], rel=1e-15)
    # the recorded impulse epochs are the propagator's node events: 1 µs after ignition + burn/2
    assert abs(rows[0]["impulse_tt_s"] - rows[0]["ignition_tt_s"] - 0.5 * rows[0]["burn_s"]) < 1e-6


def test_stage_run_end_to_end(scenario, tmp_path):
    """maneuver_plan.run on a warehouse holding the prediction: ok, two rows, the load and OPM written to
    products/<date>/ and accepted by the products stage's verifiers (products.verify)."""
    import pyarrow as pa

    from ops import timescales as ts
    from pipeline.config import load_mission
    from pipeline.stages import maneuver_plan
    from pipeline.stages.base import StageContext
    from pipeline.warehouse import Warehouse
    from products.verify import verify_product

    s = scenario
    pred = s["pred"]
    date = "2018-12-25"
    n = pred.t_tt_s.size
    lab = ts.tt_s_to_utc(pred.t_tt_s).astype("datetime64[us]").astype("datetime64[ns]")
    tab = pa.table({"object_id": ["L74"] * n, "epoch_utc": pa.array(lab, pa.timestamp("ns", tz="UTC")),
                    "epoch_tt_s": pred.t_tt_s,
                    **{c: pred.r_m[:, k] for k, c in enumerate(("x_m", "y_m", "z_m"))},
                    **{c: pred.v_mps[:, k] for k, c in enumerate(("vx_mps", "vy_mps", "vz_mps"))},
                    "force_model": ['{"gravity": {"model": "j2"}, "drag": {"model": "constant", "density_kgpm3": 1e-12}}'] * n,
                    "drag_scale": [1.0] * n})
    wh = Warehouse(tmp_path / "wh")
    wh.write("predicted_ephemeris", tab, date=date)
    t_node0 = next(e.t_tt_s for e in pred.events if e.kind == "ascending_node")
    ref = ts.format_iso_utc(ts.tt_s_to_utc(np.array([t_node0])), 6)[0]
    cfg = load_mission(None, [f"control.dlong_deg={s['dlong']!r}", "orbit.repeat_revs=385", "orbit.repeat_days=27",
                              "nodes.grid_reference=\"config\"", f"nodes.reference_lon_deg={s['lon_ref']!r}",
                              f"nodes.reference_epoch_utc=\"{ref}\"", "spacecraft.mass_kg=970.0",
                              "maneuver.horizon_days=10.0", "force_model.drag_model=\"constant\""])
    res = maneuver_plan.run(StageContext(date, cfg, wh, "L74"))
    print(f"\nstage run: {res.status}: {res.message}")
    assert res.status == "ok" and res.rows == 2, res.message
    files = sorted((wh.root / "products" / date).glob("maneuver_*"))
    assert [f.suffix for f in files] == [".load", ".opm"]
    for f in files:
        v = verify_product(f, wh, date)
        print(f"  {f.name}: {v.ok} {v.message}")
        assert v.ok, v.message
    # a plan whose propagation check failed is never released, however consistent its files are
    import pyarrow as pa2

    plan = wh.read("maneuver_plan", [date])
    flags = pa2.array([False] * plan.num_rows)
    failed = plan.set_column(plan.schema.get_field_index("verified"), "verified", flags)
    wh.write("maneuver_plan", failed, date=date)
    for f in files:
        v = verify_product(f, wh, date)
        assert not v.ok and "failed its propagation check" in v.message, v.message
    wh.write("maneuver_plan", plan, date=date)
    # a changed byte in the load is refused by its verifier
    f = files[0]
    txt = f.read_text()
    i = txt.index("REC 1 ") + 30
    f.write_text(txt[:i] + ("1" if txt[i] != "1" else "2") + txt[i + 1:])
    assert not verify_product(f, wh, date).ok


def test_forecast_decay_scale(scenario):
    """A decay scale of 1 reproduces the constant-κ parabola; a scale of 2 (twice the density from the
    flux forecast) reaches the restart point earlier and shortens the cycle by √2 (section 4.2:
    cycle ∝ κ^-1/2)."""
    s = scenario
    pred = s["pred"]
    args = (pred.t_tt_s, pred.r_m, pred.v_mps, pv.nodes_from_events(pred.events), s["lon_ref"], s["dlong"], 0,
            BAND_M, RESTART_M, None, 10 * 86400.0, 970.0, 4.45, 220.0)
    p0 = pv.plan_from_prediction(*args)
    p1 = pv.plan_from_prediction(*args, decay_scale=lambda t: np.ones_like(t))
    p2 = pv.plan_from_prediction(*args, decay_scale=lambda t: np.full_like(t, 2.0))
    print(f"\nedge rev {p0.rev_edge:.3f} / {p1.rev_edge:.3f} / x2 {p2.rev_edge:.3f}; cycle {p0.cycle_s / 86400:.3f} / "
          f"x2 {p2.cycle_s / 86400:.3f} d")
    assert p1.rev_edge == pytest.approx(p0.rev_edge, abs=0.01)          # integration grid: 1/20 rev
    assert p1.delta_sma_m == pytest.approx(p0.delta_sma_m, rel=1e-3)
    assert p2.rev_edge < p0.rev_edge
    assert p2.cycle_s == pytest.approx(p0.cycle_s / math.sqrt(2.0), rel=1e-9)


def test_failed_check_moves_the_aim_point_inward_by_the_excess():
    """pipeline.stages.maneuver_plan.corrected_plan: a plan whose propagation check shows the track
    1164 m east (band ±1000 m) is redone with its restart point moved 1.2 × 164 m + 10 m inward and
    checked again; the passing plan is kept and its message says what was done. A plan that failed
    only its e-vector check is left alone (moving the band edges would not help)."""
    from types import SimpleNamespace as NS

    from pipeline.stages.maneuver_plan import corrected_plan

    p = NS(band_m=1000.0, restart_m=800.0, west_turn_m=None)
    first = NS(margin_m=429.0, burns=[1, 2], message="plan A")
    failing = NS(passed=False, sim_offset_min_m=-637.0, sim_offset_max_m=1164.0)
    asked = []

    def plan(restart_m, west_m):
        asked.append((restart_m, west_m))
        return NS(margin_m=429.0, burns=[1, 2], message="plan B")

    def check(q):
        return NS(passed=True, sim_offset_min_m=-637.0, sim_offset_max_m=751.0)

    pp, ver = corrected_plan(first, failing, p, plan, check)
    assert asked == [(pytest.approx(571.0 - 1.2 * 164.0 - 10.0), -571.0)]
    assert ver.passed and pp.message.startswith("plan B") and "restart 571 -> 364 m" in pp.message
    # a failure that is not the band (e-vector): untouched
    asked.clear()
    evec = NS(passed=False, sim_offset_min_m=-600.0, sim_offset_max_m=700.0)
    pp, ver = corrected_plan(first, evec, p, plan, check)
    assert asked == [] and pp is first and ver is evec


def test_corrections_accumulate_until_the_check_passes():
    """Seen on 2026-04-08 of the 200-day demo (day 190): the check 11.6 m east of the band, a first
    correction that left it 0.09 m east, and a second attempt that started again from 800 m and
    replayed the first failure. Here the propagated extreme follows the aim point at 0.6:1 (measured
    that day: 13 m inward gave 11.5 m), 40 m east at first: the second attempt must move on from the
    first one's aim point."""
    from types import SimpleNamespace as NS

    from pipeline.stages.maneuver_plan import corrected_plan

    p = NS(band_m=1000.0, restart_m=800.0, west_turn_m=None)
    first = NS(margin_m=42.0, burns=[1, 2], message="plan A")
    failing = NS(passed=False, sim_offset_min_m=-944.0, sim_offset_max_m=1040.0)
    asked = []

    def plan(restart_m, west_m):
        asked.append(restart_m)
        return NS(margin_m=42.0, burns=[1, 2], message=f"plan {restart_m:.1f}")

    def check(q):
        top = 1040.0 - 0.6 * (800.0 - asked[-1])
        return NS(passed=top <= 1000.0, sim_offset_min_m=-944.0, sim_offset_max_m=top)

    pp, ver = corrected_plan(first, failing, p, plan, check)
    assert len(asked) == 2 and asked[1] < asked[0] < 800.0
    assert ver.passed and ver.sim_offset_max_m <= 1000.0
