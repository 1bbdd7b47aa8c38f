"""Commanded maneuvers (CCSDS OPM 2.0 maneuver blocks → ``maneuver_commands``): the ingest, the batch's
knowledge rule (created before D 00:00), the prediction that flies them and the planner that waits for
them. Seen on the demo backfill: the prediction of 2025-10-24 left out the burn flown at 2025-10-23
23:25 (the fit arc ends at it) and was 19 km off by the end of the day, its roll 430 arcsec off, and
the day's plan commanded the same correction again.

The independent check of the flown burn is Gauss's equation for a tangential impulse on a near-circular
orbit, Δa = 2 Δv_t / n (Vallado 2013, eq. 9-24 with e ≈ 0), against the orbit-averaged osculating SMA
of the stored prediction before and after the burn."""
from __future__ import annotations

import math

import numpy as np
import pyarrow as pa
import pytest

from ops import timescales as ts
from pipeline.config import load_mission
from pipeline.ingest.base import IngestOptions
from pipeline.ingest.service import ingest_files
from pipeline.maneuver_inputs import commanded_burns
from pipeline.stages import maneuver_plan, prediction
from pipeline.stages.base import StageContext
from products.ccsds.opm import OPM, OPMManeuver, write_opm
from schemas import base as schemas

MU = 3.986004418e14
DATE = "2025-10-24"
DV_T = 0.04                      # m/s, the size of one demo maintenance burn


def _opm(path, created, ignition, dv=(0.0, DV_T, 0.0), frame="RTN", sat="L99"):
    m = OPM("DEMO", sat, np.datetime64(created, "ns"), (7.0e6, 0.0, 0.0), (0.0, 7.5e3, 0.0),
            creation_utc=np.datetime64(created, "ns"), mass_kg=970.0,
            maneuvers=[OPMManeuver(np.datetime64(ignition, "ns"), 10.0, -0.02, "RTN", dv)])
    text = write_opm(m)
    if frame != "RTN":
        text = text.replace("MAN_REF_FRAME = RTN", f"MAN_REF_FRAME = {frame}")
    path.write_text(text)
    return path


def test_opm_ingest_rows_and_refusals(tmp_path, warehouse):
    p = _opm(tmp_path / "MAN_a.opm", "2025-10-22T00:00:00", "2025-10-23T23:25:00")
    [o] = ingest_files(warehouse, [p], IngestOptions())
    assert o.status == "accepted", o.reason
    [row] = warehouse.read("maneuver_commands").to_pylist()
    ign_tt = float(ts.utc_to_tt_s(np.array([np.datetime64("2025-10-23T23:25:00", "ns")]))[0])
    assert row["impulse_tt_s"] == pytest.approx(ign_tt + 5.0, abs=1e-6)      # ignition + duration/2
    assert (row["dv_r_mps"], row["dv_t_mps"], row["dv_n_mps"]) == pytest.approx((0.0, DV_T, 0.0), abs=1e-15)
    assert row["source_file"] == "MAN_a.opm" and row["object_id"] == "L99"
    # refused with the reason: another frame, another satellite
    [o] = ingest_files(warehouse, [_opm(tmp_path / "MAN_b.opm", "2025-10-22", "2025-10-25", frame="TNW")], IngestOptions())
    assert o.status == "rejected" and "MAN_REF_FRAME TNW: only RTN" in o.reason
    [o] = ingest_files(warehouse, [_opm(tmp_path / "MAN_c.opm", "2025-10-22", "2025-10-25", sat="X1")],
                       IngestOptions(satellite="L99"))
    assert o.status == "rejected" and "OBJECT_ID 'X1' is not --satellite 'L99'" in o.reason


def test_a_batch_knows_the_commands_created_before_its_day_and_the_latest_wins(tmp_path, warehouse):
    a = _opm(tmp_path / "MAN_a.opm", "2025-10-22T00:00:00", "2025-10-23T23:25:00")
    b = _opm(tmp_path / "MAN_b.opm", "2025-10-23T06:00:00", "2025-10-23T23:25:00", dv=(0.0, 0.05, 0.0))  # re-issued
    c = _opm(tmp_path / "MAN_c.opm", "2025-10-24T00:00:00", "2025-10-24T12:00:00")                      # too late
    ingest_files(warehouse, [a, b, c], IngestOptions())
    t0 = float(ts.utc_to_tt_s(np.array([np.datetime64("2025-10-23T00:00:00", "ns")]))[0])
    on_23 = commanded_burns(warehouse, "L99", np.datetime64("2025-10-23"), t0, t0 + 3 * 86400.0)
    on_24 = commanded_burns(warehouse, "L99", np.datetime64("2025-10-24"), t0, t0 + 3 * 86400.0)
    assert [c.dv_rtn_mps[1] for c in on_23] == [DV_T]          # b was created on the 23rd, after its 00:00
    assert [c.dv_rtn_mps[1] for c in on_24] == [0.05]          # b replaces a; c is created at 24 00:00
    assert commanded_burns(warehouse, "L27", np.datetime64("2025-10-24"), t0, t0 + 3 * 86400.0) == []


def _mean_sma(t, r, v, t_lo, t_hi):
    """Osculating SMA (vis-viva) averaged over [t_lo, t_hi] (whole revolutions: J2 short periods cancel)."""
    k = (t >= t_lo) & (t < t_hi)
    rn, vn = np.linalg.norm(r[k], axis=1), np.linalg.norm(v[k], axis=1)
    return float(np.mean(1.0 / (2.0 / rn - vn ** 2 / MU)))


def test_prediction_flies_the_commanded_burn_and_the_plan_waits(tmp_path, warehouse):
    from ops.propagator import ForceModel, Spacecraft, propagate
    from pipeline.ephemeris_io import read_predicted

    cfg = load_mission(None, ['force_model.gravity_model="j2"', 'force_model.drag_model="none"',
                              "force_model.third_body=[]", "prediction.days=1.0"])
    d0, _ = ts.utc_day_bounds_tt_s(DATE)
    t_fit = d0 - 60.0                                           # the fit arc ended at the burn of the night
    a0 = 6.93e6
    r0, v0 = np.array([a0, 0.0, 0.0]), np.array([0.0, 0.0, math.sqrt(MU / a0)])      # polar, circular
    fit = {"object_id": "L99", "date": DATE, "epoch_tt_s": t_fit,
           "epoch_utc": np.asarray(ts.tt_s_to_utc(np.array([t_fit])))[0].astype("datetime64[ns]").astype(np.int64),
           "x_m": r0[0], "y_m": r0[1], "z_m": r0[2], "vx_mps": v0[0], "vy_mps": v0[1], "vz_mps": v0[2],
           "drag_scale": 1.0, "cr": None, "status": "converged", "maneuver_note": "", "force_model": "{}"}
    sch = schemas.get("orbit_fit")
    tab = pa.Table.from_pylist([fit]).cast(pa.schema([sch.schema.field(k) if k != "epoch_utc" else pa.field(k, pa.int64())
                                                      for k in fit]))
    tab = tab.set_column(tab.schema.get_field_index("epoch_utc"), "epoch_utc",
                         tab.column("epoch_utc").cast(sch.schema.field("epoch_utc").type))
    warehouse.write("orbit_fit", sch.conform(tab), date=DATE)
    ign = "2025-10-24T06:00:00"
    _opm(tmp_path / "MAN_L99_20251024.opm", "2025-10-23T00:00:00", ign)
    ingest_files(warehouse, [tmp_path / "MAN_L99_20251024.opm"], IngestOptions())
    res = prediction.run(StageContext(DATE, cfg, warehouse, "L99"))
    assert res.status == "ok" and "commanded maneuvers applied: 1 burns" in res.message, res.message
    p = read_predicted(warehouse, DATE, "L99")
    t_b = float(ts.utc_to_tt_s(np.array([np.datetime64(ign, "ns")]))[0]) + 5.0
    # the stored prediction keeps every 1-s state within 180 s of the burn (no Hermite across the jump)
    stored = p.table.column("epoch_tt_s").to_numpy()
    assert np.all(np.diff(stored[np.abs(stored - t_b) <= 180.0]) == pytest.approx(1.0))
    P = 2 * math.pi * math.sqrt(a0 ** 3 / MU)
    before = _mean_sma(p.t_tt_s, p.r_gcrf_m, p.v_gcrf_mps, t_b - 3 * P, t_b)
    after = _mean_sma(p.t_tt_s, p.r_gcrf_m, p.v_gcrf_mps, t_b + 1.0, t_b + 1.0 + 3 * P)
    n = math.sqrt(MU / a0 ** 3)
    # Gauss: Δa = 2 Δv_t / n = 73.10 m here; measured 72.64 m (0.6 % less: the J2 short-period SMA terms
    # the 3-rev averages leave and the osculating-vs-mean response of a J2 orbit, not in the two-body
    # equation). Limit 1.0 m, 2x that; a burn left out, doubled or in the wrong axis is off by >= 36 m
    print(f"SMA jump {after - before:.3f} m, Gauss {2 * DV_T / n:.3f} m")
    assert after - before == pytest.approx(2 * DV_T / n, abs=1.0)
    # and without the command the same prediction would be kilometres away after a few hours
    free = propagate(t_fit, r0, v0, p.t_tt_s[::600], ForceModel.from_mission(cfg), Spacecraft(970.0, 4.0, 2.2))
    late = p.t_tt_s[::600] > t_b + 3600.0
    assert np.max(np.linalg.norm(p.r_gcrf_m[::600][late] - free.r_m[late], axis=1)) > 1000.0   # the burn shows
    # the plan of the day waits for the commanded burn instead of commanding it again
    plan = maneuver_plan.run(StageContext(DATE, cfg, warehouse, "L99"))
    rows = warehouse.read("maneuver_plan", [DATE]).to_pylist()
    assert plan.status == "ok" and [r["kind"] for r in rows] == ["none"]
    assert "commanded maneuver MAN_L99_20251024@2025-10-23T00:00:00 pending (1 burns" in rows[0]["message"]
