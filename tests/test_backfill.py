"""Backfill across a constellation: ``runner.run_backfill`` / ``rgtops run --jobs`` runs satellites in
parallel and dates in order within each satellite, with the same outcomes as a sequential run; the
``rgtops_backfill`` DAG imports and its ``dag.test()`` backfills two satellites into their own warehouses."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline import config as cfgmod
from pipeline import runner
from pipeline.warehouse import Warehouse

ROOT = Path(__file__).resolve().parents[1]
DATES = ["2025-10-01", "2025-10-02", "2025-10-03"]
STAGES = ["nodes", "coverage", "report"]     # cheap on an empty warehouse: no_input, no_input, ok


def _const_cfg():
    return cfgmod.merge(cfgmod.load_mission(None), {"mission": {"satellites": ["L98", "L99"]}})


def _runs(root: Path):
    rows = Warehouse(root).read("runs").to_pylist()
    return sorted(rows, key=lambda r: r["started_utc"])


def test_parallel_satellites_equal_sequential_and_keep_date_order(tmp_path):
    cfg = _const_cfg()
    assert runner.mission_satellites(cfg) == ["L98", "L99"]
    seq = runner.run_backfill(tmp_path / "seq-{satellite}", DATES, cfg, jobs=1, stages=STAGES)
    par = runner.run_backfill(tmp_path / "par-{satellite}", DATES, cfg, jobs=2, stages=STAGES)
    key = [(o.date, o.stage, o.status, o.message) for s in ("L98", "L99") for o in seq[s]]
    assert key == [(o.date, o.stage, o.status, o.message) for s in ("L98", "L99") for o in par[s]]
    assert list(par) == ["L98", "L99"]
    for sat in ("L98", "L99"):
        rows = _runs(tmp_path / f"par-{sat}")
        # each satellite in its own warehouse, its stages run date after date in stage order
        assert {r["satellite"] for r in rows} == {sat}
        assert [(r["date"], r["stage"]) for r in rows] == [(d, s) for d in DATES for s in STAGES]
        assert any(f"of {sat} covering" in o.message for o in par[sat])
    # a second backfill is a resume: every stage whose inputs are unchanged is skipped
    again = runner.run_backfill(tmp_path / "par-{satellite}", DATES, cfg, jobs=2, stages=STAGES)
    assert {o.status for s in again for o in again[s] if o.stage == "report"} == {"skipped"}


def test_constellation_needs_one_warehouse_per_satellite(tmp_path, capsys):
    with pytest.raises(ValueError, match=r"\{satellite\}"):
        runner.run_backfill(tmp_path / "shared", DATES, _const_cfg())
    from pipeline.cli import main
    m = tmp_path / "const.toml"
    m.write_text('[mission]\nsatellites = ["L98", "L99"]\n')
    rc = main(["run", "--date", DATES[0], "--mission", str(m), "--warehouse", str(tmp_path / "shared")])
    assert rc == 1 and "{satellite}" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.xdist_group("airflow")
def test_backfill_dag_imports_and_runs_two_satellites(tmp_path, airflow_env):
    mission = tmp_path / "const.toml"
    mission.write_text('[mission]\nsatellites = ["L98", "L99"]\n')
    env = airflow_env(RGTOPS_MISSION=mission, RGTOPS_WAREHOUSE=tmp_path / "wh-{satellite}")
    code = f"""
import datetime as dt, json
from airflow.dag_processing.dagbag import DagBag
b = DagBag(dag_folder={str(ROOT / 'dags')!r})
d = b.dags['rgtops_backfill']
info = {{'errors': {{k: str(v) for k, v in b.import_errors.items()}}, 'dags': sorted(b.dags),
        'tasks': [t.task_id for t in d.tasks], 'params': sorted(d.params), 'schedule': str(d.schedule)}}
run = d.test(logical_date=dt.datetime(2025, 10, 1, tzinfo=dt.timezone.utc),
             run_conf={{'start': '2025-10-01', 'end': '2025-10-02'}})
info['state'] = str(run.state)
info['tis'] = sorted(f"{{ti.task_id}}[{{ti.map_index}}]={{ti.state}}" for ti in run.get_task_instances())
print(json.dumps(info))
"""
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    info = json.loads(out.stdout.strip().splitlines()[-1])
    print("backfill dag.test():", info["state"], info["tis"])
    assert info["errors"] == {} and {"rgtops_backfill", "rgtops_daily"} <= set(info["dags"])
    assert info["tasks"] == ["satellites", "backfill"] and info["params"] == ["end", "start"]
    assert info["state"].endswith("success")
    assert sum(t.startswith("backfill[") for t in info["tis"]) == 2
    for sat in ("L98", "L99"):
        rows = _runs(tmp_path / f"wh-{sat}")
        assert {r["satellite"] for r in rows} == {sat}
        dates = [r["date"] for r in rows]
        assert dates == sorted(dates) and set(dates) == {"2025-10-01", "2025-10-02"}
        assert len(rows) == 2 * len(runner.STAGES)
