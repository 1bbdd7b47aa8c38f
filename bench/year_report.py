"""The mission-year figures of a backfilled warehouse (issue 14 item 7), by SQL on the warehouse's own
views (``pipeline.sql.run_readonly_query``, what ``rgtops sql`` runs) — plus, with ``--truth``, the
released roll loads against the roll computed from the GPS orbit received the next day.

Per product kind: days released of days run; the worst roll-fit error (the load against the 1 Hz truth
of its prediction); the ground-track error min/max over every ascending node and the nodes outside the
band; burns planned/commanded and the fuel; yaw regime changes; the one query "which day failed which
product, and why". ``--truth`` (slow, ~2 s a day): for each day, the roll of the released load's truth
(the prediction) against the roll toward the same RGT from the GPS ephemeris of that day — what the
laser would really have missed by.

    .venv/bin/python bench/year_report.py WAREHOUSE [--truth] [--json OUT]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

FAILED_WHY = """
SELECT date, kind, path, verification FROM products WHERE NOT released ORDER BY date, kind
"""


def q(wh: str, sql: str) -> list[dict]:
    from pipeline.sql import run_readonly_query

    return run_readonly_query(wh, sql).to_pylist()


def figures(wh: str) -> dict:
    out: dict = {}
    out["days_run"] = q(wh, "SELECT count(DISTINCT date) AS n FROM runs")[0]["n"]
    out["released"] = q(wh, "SELECT kind, count(*) FILTER (WHERE released) AS released, count(*) AS rendered "
                            "FROM products GROUP BY kind ORDER BY kind")
    out["roll_fit"] = q(wh, "SELECT max(max_dev_arcsec) AS worst_arcsec, median(max_dev_arcsec) AS median_arcsec "
                            "FROM (SELECT date, max(max_error_arcsec) AS max_dev_arcsec FROM roll_polynomials GROUP BY date)")
    out["ground_track"] = q(wh, "SELECT count(*) AS nodes, min(error_m) AS min_m, max(error_m) AS max_m, "
                                "count(*) FILTER (WHERE abs(error_m) > 1000) AS outside_band FROM ground_track_error")
    out["plans"] = q(wh, "SELECT count(DISTINCT date) FILTER (WHERE kind = 'maintenance') AS days_with_burns, "
                         "count(DISTINCT date) FILTER (WHERE kind = 'maintenance' AND verified) AS days_verified, "
                         "count(DISTINCT date) FILTER (WHERE message LIKE 'commanded maneuver%') AS days_waiting "
                         "FROM maneuver_plan")
    out["commanded"] = q(wh, "SELECT count(DISTINCT maneuver_id) AS maneuvers, count(*) AS burns, "
                             "sum(dv_t_mps) AS dv_t_mps, -sum(delta_mass_kg) AS fuel_kg FROM maneuver_commands")
    out["yaw_changes"] = q(wh, "SELECT count(*) AS n FROM (SELECT regime, lag(regime) OVER (ORDER BY epoch_tt_s) AS prev "
                               "FROM attitude_quaternions) WHERE prev IS NOT NULL AND regime <> prev")[0]["n"]
    out["beta_prime_deg"] = q(wh, "SELECT min(beta_prime_deg) AS min, max(beta_prime_deg) AS max FROM attitude_quaternions")
    out["not_released"] = q(wh, FAILED_WHY)
    out["stage_status"] = q(wh, "SELECT stage, status, count(*) AS n FROM runs GROUP BY ALL ORDER BY stage, status")
    return out


def roll_against_truth(wh_dir: str, cfg: dict, dates: list[str]) -> list[dict]:
    """Per day: max/RMS of (roll from the prediction) − (roll from the GPS ephemeris), arcsec, over the
    epochs the GPS data covers (same RGT points, same algorithm: the difference is the prediction's)."""
    import numpy as np

    from ops import timescales as ts
    from ops.roll import roll_profile
    from pipeline.ephemeris_io import read_predicted
    from pipeline.ingest.service import load_ephemeris
    from pipeline.stages import roll_profile as RP
    from pipeline.warehouse import Warehouse

    wh = Warehouse(wh_dir)
    sat = cfg["mission"]["satellite"]
    rows = []
    for d in dates:
        d0, d1 = ts.utc_day_bounds_tt_s(d)
        p = read_predicted(wh, d, sat)
        try:
            e = load_ephemeris(wh, sat, d0 - 600.0, d1 + 600.0)
        except (LookupError, ValueError):
            continue
        if p is None or e.t_tt_s.size < 8:
            continue
        xyz, _, _, _, tags = RP.track_points(RP.read_track(wh, (d0, d1), cfg), (d0, d1))
        grid = RP.day_grid(e.t_tt_s, 1.0, d0, d1)
        grid = grid[(grid >= e.t_tt_s[3]) & (grid <= e.t_tt_s[-4])]
        a = roll_profile(grid, *RP.states_on(p.t_tt_s, p.r_gcrf_m, p.v_gcrf_mps, grid), xyz, track_epoch_tt_s=tags)
        b = roll_profile(grid, *RP.states_on(e.t_tt_s, e.r_gcrf_m, e.v_gcrf_mps, grid), xyz, track_epoch_tt_s=tags)
        dd = a.roll_arcsec - b.roll_arcsec
        rows.append({"date": d, "max_arcsec": float(np.nanmax(np.abs(dd))), "rms_arcsec": float(np.sqrt(np.nanmean(dd ** 2)))})
    return rows


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("warehouse")
    ap.add_argument("--truth", action="store_true", help="roll of each day's prediction against the GPS orbit's")
    ap.add_argument("--burn-days", action="store_true",
                    help="with --truth: only the days of a commanded burn and the day after (where a prediction can miss)")
    ap.add_argument("--days", type=int, default=365, help="mission.days of the backfill (its config)")
    ap.add_argument("--since", default="", help="with --truth: only days from this date (YYYY-MM-DD)")
    ap.add_argument("--json", help="write the figures here")
    a = ap.parse_args()
    f = figures(a.warehouse)
    for k, v in f.items():
        if k == "not_released":
            print(f"not_released: {len(v)} files")
            for r in v:
                print(f"  {r['date']} {r['kind']}: {str(r['verification'])[:160]}")
        else:
            print(f"{k}: {v}")
    if a.truth:
        from pipeline import config as cfgmod
        from pipeline.warehouse import Warehouse

        cfg = cfgmod.load_mission(None, [f"mission.days={a.days}"])
        dates = sorted(Warehouse(a.warehouse).dates("predicted_ephemeris"))
        if a.burn_days:
            burn = {str(r["d"]) for r in q(a.warehouse, "SELECT DISTINCT CAST(impulse_utc AS DATE) AS d FROM maneuver_commands")}
            import datetime as _dt
            after = {str(_dt.date.fromisoformat(d) + _dt.timedelta(days=1)) for d in burn}
            dates = [d for d in dates if d in burn | after]
        dates = [d for d in dates if d >= a.since]
        rows = roll_against_truth(a.warehouse, cfg, dates)
        f["roll_vs_gps"] = rows
        worst = sorted(rows, key=lambda r: -r["max_arcsec"])[:8]
        print(f"roll vs GPS orbit: {len(rows)} days; days over 5 arcsec: {sum(r['max_arcsec'] > 5 for r in rows)}; worst:")
        for r in worst:
            print(f"  {r['date']}: max {r['max_arcsec']:.2f} arcsec, rms {r['rms_arcsec']:.3f}")
    if a.json:
        Path(a.json).write_text(json.dumps(f, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
