"""The Airflow DAG only wires stage functions: it imports cleanly, and ``dag.test()`` of the demo day
succeeds and produces the same tables and products as ``rgtops run`` for that day."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import snapshot
from pipeline import runner

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.xdist_group("airflow")


def test_dagbag_imports_without_errors(airflow_env):
    env = airflow_env()
    code = ("import json; from airflow.dag_processing.dagbag import DagBag; b = DagBag(dag_folder=%r); "
            "d = b.dags['rgtops_daily']; print(json.dumps({'errors': {k: str(v) for k, v in b.import_errors.items()}, "
            "'tasks': [t.task_id for t in d.tasks], 'catchup': d.catchup, 'schedule': str(d.schedule)}))"
            % str(ROOT / "dags"))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    info = json.loads(out.stdout.strip().splitlines()[-1])
    assert info["errors"] == {}
    assert info["tasks"] == ["satellites"] + runner.STAGES
    assert info["catchup"] is True


@pytest.mark.slow
def test_dag_test_of_demo_day_equals_cli_run(demo_ingested, demo_day, tmp_path, airflow_env):
    src, cfg, dates = demo_ingested
    cli_wh = demo_day[0]      # the CLI code path's run of the day (session-shared, read-only)
    dag_wh = tmp_path / "dag"
    shutil.copytree(src, dag_wh)
    mission = tmp_path / "mission.toml"  # the same config as the CLI run (demo defaults + the fixture's days)
    mission.write_text(f"[mission]\ndays = {cfg['mission']['days']}\n")
    env = airflow_env(RGTOPS_WAREHOUSE=dag_wh, RGTOPS_MISSION=mission)
    code = f"""
import datetime as dt, json, sys
sys.path.insert(0, {str(ROOT)!r})
from airflow.dag_processing.dagbag import DagBag
dag = DagBag(dag_folder={str(ROOT / 'dags')!r}).dags['rgtops_daily']
run = dag.test(logical_date=dt.datetime.fromisoformat({dates[0]!r}).replace(tzinfo=dt.timezone.utc))
states = {{ti.task_id + ('' if ti.map_index < 0 else f'[{{ti.map_index}}]'): str(ti.state) for ti in run.get_task_instances()}}
print(json.dumps({{'state': str(run.state), 'tasks': states}}))
"""
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    print("dag.test():", result["state"], result["tasks"])
    assert result["state"].endswith("success"), result
    a, b = snapshot(cli_wh), snapshot(dag_wh)
    assert sorted(a) == sorted(b)
    assert [k for k in a if a[k] != b[k]] == []
