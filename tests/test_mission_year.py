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

DAYS = 64
LATE = ["2025-11-24", "2025-12-02"]          # days 55 and 63 of the mission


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


@pytest.mark.slow
@pytest.mark.parametrize("date", LATE)
def test_late_dates_of_a_long_demo_hold(late_warehouse, date):
    """Day D run alone after ``--ingest-only``: roll load max deviation < 5 arcsec (GLAS requirement,
    ``pointing.tolerance_arcsec``), quaternion load and AEM verified and released, every ascending node
    of the day within ±1000 m of its RGT node (``control.band_m``)."""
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
    assert worst < 5.0
    assert -1000.0 < emin and emax < 1000.0
    man = json.loads((late_warehouse / "release" / date / "manifest.json").read_text())
    assert man["files"], man
