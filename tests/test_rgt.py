"""The reference ground track set (ops/rgt.py, pipeline/rgt.py, ``rgtops design rgt``).

The closure is a property of the solved orbit, measured by an independent full propagation of the
stored solution (the same force model, no solver in the loop); the RGT set's fidelity to a real set is
tested against the published ICESat-2 KMLs in tests/test_rgt_icesat2.py.
"""
from __future__ import annotations

import numpy as np
import pytest

from ops import rgt as ops_rgt
from pipeline import rgt as prgt
from pipeline.config import load_mission


def test_grid_numbers_revolutions_across_cycles_and_finds_each_rgt():
    """Global revolution numbers are (cycle − 1)·N + track − 1 and run on across the cycle boundary;
    a node more than half a nodal period from every present RGT has no reference (rev −1)."""
    N, P = 10, 6000.0
    T = N * P + 3.0
    tracks = np.arange(1, N + 1)
    node_t = 1.0e8 + (tracks - 1) * P + 5.0 * np.sin(tracks)       # periodic node-time signature, seconds
    node_lon = -(tracks - 1) * 25.0
    g = ops_rgt.ReferenceGrid(tracks, node_t, node_lon, N, T, cycle=3)
    t = np.concatenate([node_t + 2.0, node_t + 4 * T - 1.0])        # cycle 3 and cycle 7, a few s off
    rev, tr, nt = g.locate(t)
    assert np.array_equal(tr, np.concatenate([tracks, tracks]))
    assert np.array_equal(rev[:N], 2 * N + tracks - 1)
    assert np.array_equal(rev[N:], 6 * N + tracks - 1)
    assert np.allclose(nt[:N], node_t, atol=1e-6)
    # RGT N of cycle 3 is followed by RGT 1 of cycle 4: consecutive revolution numbers
    assert g.rev_of(node_t[0] + T)[0] == g.rev_of(node_t[-1])[0] + 1
    # partial set: only RGTs 2 and 3 stored
    gp = ops_rgt.ReferenceGrid(tracks[1:3], node_t[1:3], node_lon[1:3], N, T, cycle=1)
    assert gp.rev_of(node_t[5])[0] == -1
    assert np.isnan(gp.lon_of_rev(np.array([0]))[0]) and gp.lon_of_rev(np.array([1]))[0] == node_lon[1]


@pytest.mark.parametrize("inclination_deg", [94.0, 94.01])
def test_solver_closes_a_short_exact_repeat_to_a_centimetre(capsys, inclination_deg):
    """A 2-day, 29-revolution repeat at 94° (DLONG = 24.83°) solved from the mean-element guess by
    ``rgtops design rgt --solve``: the Earth-fixed state after one cycle returns to the start within 1 cm
    and 0.01 mm/s (the solver's convergence target, ``ops.rgt`` tol_pos_m / tol_vel_mps; measured 1.0 mm,
    0.002 mm/s at 94°, 0.6 mm at 94.01°; the issue asked for 1 m / 1 mm/s), and the printed [rgt] keys
    reproduce it. Through one node the repeat orbits form a family in inclination: the design holds the
    one asked for (``rgt.inclination_deg``), 94° and 94.01° both close."""
    import json

    from pipeline.cli import main

    sets = ["orbit.repeat_revs=29", "orbit.repeat_days=2", f"rgt.inclination_deg={inclination_deg}"]
    assert main(["design", "rgt", "--solve", "--format", "json"] + sum((["--set", s] for s in sets), [])) == 0
    sol = json.loads(capsys.readouterr().out)
    cfg = load_mission(None, sets + [f"rgt.{k}={sol[k]!r}" for k in ("node_lon_deg", "node_radius_m", "node_v_east_mps",
                                     "node_v_north_mps", "node_v_up_mps", "cycle_length_s")])
    orbit = prgt.reference_orbit(cfg)           # the stored solution, closure re-measured
    print(f"29/2 repeat at {inclination_deg}°: closure {orbit.closure_pos_m:.4f} m, "
          f"{orbit.closure_vel_mps * 1e3:.4f} mm/s, T = {orbit.cycle_s:.4f} s")
    assert orbit.closure_pos_m < 0.01 and orbit.closure_vel_mps < 1e-5
    # the inclination held: the plane of the node's inertial state (r × v, written here) at the asked
    # inclination; the osculating node value differs from the mean by J2's short-period term at u = 0,
    # (3/8)·J2·(R/a)²·sin 2i ≈ 0.003° here: limit 0.01°
    v = orbit.v_itrf_mps
    w = np.array([0.0, 0.0, ops_rgt.UNIFORM_OMEGA_RADPS])
    vi = v + np.cross(w, orbit.r_itrf_m)                       # inertial velocity at the node
    h = np.cross(orbit.r_itrf_m, vi)
    inc = np.degrees(np.arccos(h[2] / np.linalg.norm(h)))
    print(f"osculating node inclination {inc:.5f}°")
    assert abs(inc - inclination_deg) < 0.01
    assert abs(sol["closure_pos_m"] - orbit.closure_pos_m) < 1e-3


@pytest.mark.parametrize("mission,limit_m,limit_mps", [(None, 0.01, 1e-5),
                                                       ("pipeline/missions/icesat2.toml", 0.003, 4e-6),
                                                       ("pipeline/missions/sentinel3a.toml", 0.015, 1.5e-5),
                                                       ("pipeline/missions/spot5.toml", 0.015, 1.5e-5),
                                                       ("pipeline/missions/jason2.toml", 0.015, 1.5e-5)])
def test_stored_reference_orbits_close(mission, limit_m, limit_mps):
    """The stored solutions, re-measured by one full propagation of the stored state: the demo's 25-day
    cycle within 1 cm / 0.01 mm/s (measured 4.2 mm, 0.005 mm/s: limit ~2x, the solver's own convergence
    target; the issue asked for 1 m / 1 mm/s); ICESat-2's 91-day cycle
    to 1.3 mm / 0.002 mm/s (solved on the node section; the earlier fixed-epoch solver stalled at 7.7 m;
    limit ~2x: 3 mm, 0.004 mm/s).
    The replays' cycles (anchored on their SP3 files' first ascending nodes) closed to 6.3 mm / 0.0066
    mm/s (Sentinel-3A, 385 revs / 27 days), 6.8 mm / 0.0071 mm/s (SPOT-5, 369 / 26), 4.8 mm / 0.0009
    mm/s (Jason-2, 127 / 10): limit about 2× the worst, 15 mm and 0.015 mm/s."""
    cfg = load_mission(mission)
    orbit = prgt.stored_orbit(cfg)
    assert orbit is not None, "the mission file carries no solved [rgt] state"
    pos, vel = ops_rgt.closure_of(orbit, prgt._propagate_fn(cfg)[0])
    print(f"{cfg['mission']['name']}: closure {pos:.4f} m, {vel * 1e3:.4f} mm/s after {orbit.revs} revs")
    assert pos < limit_m and vel < limit_mps


def test_design_rgt_cli_prints_and_writes(tmp_path, capsys):
    """``rgtops design rgt``: ``--track K --cycle C --format csv`` prints RGT K with cycle-C epochs (one
    cycle T later than cycle C − 1, to the microsecond), ``--format json`` the same points, ``--out`` the
    whole set (1387 RGT files + KML, the set, the index), whose RGT K has the points ``--track K``
    printed (lat/lon to the last digit: ``--track`` propagates only up to its track)."""
    from pipeline.cli import main

    mission = "pipeline/missions/icesat2.toml"
    cfg = load_mission(mission)
    T = float(cfg["rgt"]["cycle_length_s"])
    assert main(["design", "rgt", "--mission", mission, "--track", "2", "--cycle", "34", "--step-s", "60",
                 "--format", "csv"]) == 0
    rows34 = capsys.readouterr().out.splitlines()
    assert main(["design", "rgt", "--mission", mission, "--track", "2", "--cycle", "35", "--step-s", "60"]) == 0
    rows35 = capsys.readouterr().out.splitlines()
    assert rows34[0] == "# rgtops reference track v1" and rows34[1] == "track_id,epoch_utc,lat_deg,lon_deg,h_m"
    rows34, rows35 = rows34[2:], rows35[2:]
    e34 = np.array([r.split(",")[1].rstrip("Z") for r in rows34], "datetime64[us]")
    e35 = np.array([r.split(",")[1].rstrip("Z") for r in rows35], "datetime64[us]")
    shift_s = (e35 - e34).astype(np.int64) / 1e6
    assert np.all(np.abs(shift_s - T) < 2e-6), shift_s[:3]       # 1 µs label rounding; no leap second in 2026-27
    assert [r.split(",")[2:] for r in rows34] == [r.split(",")[2:] for r in rows35]
    assert main(["design", "rgt", "--mission", mission, "--track", "2", "--cycle", "34", "--step-s", "60",
                 "--format", "json"]) == 0
    import json

    js = json.loads(capsys.readouterr().out)
    assert len(js) == len(rows34) and js[0]["track_id"] == 2
    out = tmp_path / "set"
    assert main(["design", "rgt", "--mission", mission, "--out", str(out), "--step-s", "60"]) == 0
    capsys.readouterr()
    assert len(list(out.glob("RGT_*.csv"))) == 1387 and len(list(out.glob("RGT_*.kml"))) == 1387
    idx = (out / "rgt_index.csv").read_text().splitlines()
    assert idx[0] == prgt.INDEX_COLUMNS and len(idx) == 1388
    # --track samples the orbit up to that track only: the same points as the whole set's, to the bit
    body = [r for r in (out / "RGT_0002.csv").read_text().splitlines() if not r.startswith("#")][1:]
    assert [r.split(",")[2:] for r in body] == [r.split(",")[2:] for r in rows34]
    # the written KML is what the ICESat-2 reader ingests: RGT 5 round-trips through pipeline.ingest
    from pipeline.ingest import kml_rgt
    from pipeline.ingest.base import SourceFile

    p = out / "RGT_0005.kml"
    t = kml_rgt.parse(p.read_bytes(), SourceFile(p.name, str(p), "x")).tables["reference_track"]
    assert set(t.column("track_id").to_pylist()) == {5} and set(t.column("cycle").to_pylist()) == {1}
