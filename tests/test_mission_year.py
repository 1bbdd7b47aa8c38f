"""The mission year holds (issue 14): one reference ground track set for pointing and control.

Inputs for many weeks are written and ingested with ``rgtops demo --days N --ingest-only`` (the demo
spacecraft flies its maintenance to the RGT grid), then the daily batch runs on two late dates alone
(``rgtops run --date D``). On the design before the RGT set (a drifting 60-day reference track and a
grid anchored on the first node) this failed: by ~6 weeks the roll amplitude grew past what 20 × 7th-order
polynomials fit within 5 arcsec and the track the laser pointed at was kilometres from the grid the
orbit was held to. Here: the roll loads are released within the 5 arcsec tolerance, the quaternion
loads and AEMs verified and released, and the ground-track error of the day within the ±1 km band.
"""
from __future__ import annotations

import json

import duckdb
import pytest

from pipeline.cli import main

# one worker builds the 64-day warehouse and runs every test of it (both workers each built it before)
pytestmark = pytest.mark.xdist_group("mission_year")

DAYS = 64
LATE = ["2025-11-24", "2025-12-02"]          # days 55 and 63 of the mission
AFTER_BURN = "2025-10-24"                    # the fit arc ends at the burn flown 2025-10-23 23:25


@pytest.fixture(scope="module")
def late_warehouse(tmp_path_factory):
    wh = tmp_path_factory.mktemp("year") / "wh"
    assert main(["demo", "--warehouse", str(wh), "--days", str(DAYS), "--ingest-only"]) == 0
    for d in LATE:
        # the record starts at D (mission.start_date = D): the earlier days were never run, and the
        # runner's order rule (README, Airflow) would otherwise defer D's cross-day stages until they are
        assert main(["run", "--warehouse", str(wh), "--date", d, "--quiet",
                     "--set", f'mission.start_date="{d}"']) in (0, 3)
    return wh


ROLL_MEASURED_ARCSEC = {"2025-11-24": 0.49, "2025-12-02": 0.82}   # README "The mission year" short form


@pytest.mark.slow
@pytest.mark.parametrize("date", LATE)
def test_late_dates_of_a_long_demo_hold(late_warehouse, date):
    """Day D run alone after ``--ingest-only``: roll load max deviation within 2x the measured figure
    (0.49 / 0.82 arcsec on days 55 / 63) and below the 5 arcsec GLAS requirement
    (``pointing.tolerance_arcsec``), quaternion load and AEM verified and released, every ascending node
    of the day within ±1000 m of its RGT node (``control.band_m``: the requirement is the limit, since
    where in the band the day falls is the flight's, not an accuracy; measured −495..−354 and
    −881..−854 m)."""
    con = duckdb.connect()
    root = str(late_warehouse)
    prod = con.execute(f"SELECT kind, verified, released FROM read_parquet('{root}/products/date={date}/*.parquet')").fetchall()
    kinds = {k: (v, r) for k, v, r in prod}
    for k in ("roll_load", "quaternion_load", "aem"):
        match = [v for kk, v in kinds.items() if k in kk]
        assert match and all(v == (True, True) for v in match), (k, prod)
    worst = con.execute(f"SELECT max(max_error_arcsec) FROM read_parquet('{root}/roll_polynomials/date={date}/*.parquet')").fetchone()[0]
    emin, emax = con.execute(f"SELECT min(error_m), max(error_m) FROM read_parquet('{root}/ground_track_error/date={date}/*.parquet')").fetchone()
    print(f"{date}: roll fit worst {worst:.3f} arcsec; ground-track error {emin:.0f}..{emax:.0f} m")
    assert worst < min(5.0, 2.0 * ROLL_MEASURED_ARCSEC[date])
    assert -1000.0 < emin and emax < 1000.0
    man = json.loads((late_warehouse / "release" / date / "manifest.json").read_text())
    assert man["files"], man


@pytest.mark.slow
def test_the_day_after_a_burn_points_at_the_track_from_the_real_orbit(late_warehouse):
    """2025-10-24: the demo team's burn pair of 2025-10-23 23:25 / 2025-10-24 00:12 (commanded the day
    before, ``maneuver_commands``) lies after the fit arc's end, so only the commanded burns put it in
    the prediction. The roll toward the RGT from that prediction is compared with the roll from the GPS
    orbit of the day (the truth, ingested with the inputs): measured 0.55 arcsec at worst (the 1 %
    execution error of the burns); without the commanded burns it was 430 arcsec (19 km along-track).
    Limit 1.1 arcsec, 2x the measured; the GLAS tolerance of a roll load is 5 arcsec."""
    import numpy as np

    from ops import timescales as ts
    from ops.roll import roll_profile
    from pipeline import config as cfgmod
    from pipeline.ephemeris_io import read_predicted
    from pipeline.ingest.service import load_ephemeris
    from pipeline.stages import roll_profile as RP
    from pipeline.warehouse import Warehouse

    d = AFTER_BURN
    assert main(["run", "--warehouse", str(late_warehouse), "--date", d, "--quiet", "--stage", "orbit_fit",
                 "--stage", "prediction", "--set", f'mission.start_date="{d}"']) in (0, 3)
    con = duckdb.connect()
    msg = con.execute(f"SELECT message FROM read_parquet('{late_warehouse}/runs/date={d}/*.parquet') "
                      "WHERE stage = 'prediction' ORDER BY started_utc DESC LIMIT 1").fetchone()[0]
    assert "commanded maneuvers applied: 2 burns" in msg, msg
    cfg = cfgmod.load_mission(None, [f"mission.days={DAYS}"])
    wh = Warehouse(late_warehouse)
    sat = cfg["mission"]["satellite"]
    d0, d1 = ts.utc_day_bounds_tt_s(d)
    p = read_predicted(wh, d, sat)
    e = load_ephemeris(wh, sat, d0 - 600.0, d1 + 600.0)
    xyz, _, _, _, tags = RP.track_points(RP.read_track(wh, (d0, d1), cfg), (d0, d1))
    grid = RP.day_grid(e.t_tt_s, 1.0, d0, d1)
    grid = grid[(grid >= e.t_tt_s[3]) & (grid <= e.t_tt_s[-4])]
    pred = roll_profile(grid, *RP.states_on(p.t_tt_s, p.r_gcrf_m, p.v_gcrf_mps, grid), xyz, track_epoch_tt_s=tags)
    real = roll_profile(grid, *RP.states_on(e.t_tt_s, e.r_gcrf_m, e.v_gcrf_mps, grid), xyz, track_epoch_tt_s=tags)
    dd = np.abs(pred.roll_arcsec - real.roll_arcsec)
    print(f"{d}: roll from the prediction vs from the GPS orbit: max {np.nanmax(dd):.3f} arcsec over {grid.size} s")
    assert grid.size > 80000 and np.isfinite(dd).sum() > 80000
    assert np.nanmax(dd) < 1.1
