"""The result does not depend on the order the dates run in (issue 21).

Three consecutive demo dates (``pipeline.demo`` inputs, a lighter demo config so the three batches fit
the test budget: 10 s prediction/roll steps, 30 s quaternions, 8x8 gravity, Harris-Priester drag) are run

- sequentially, ``rgtops run --date D1 --through D3`` (``runner.run_batch``): the reference;
- as Airflow would run their stage tasks with several dates active at once: every call goes through
  ``pipeline.orchestration.stage_task``, the dates interleaved in a fixed shuffled order that starts
  with the last date, each date's stages in DAG order, and a task that raises ``StageDeferred`` (its
  earlier day not final yet) retried later, as Airflow's retry does;
- by hand, ``rgtops run --date D3`` before D2 and D1 (then the stage tasks above finish the job);
- through the ``rgtops_daily`` DAG: ``dag.test()`` of each date, oldest first (the catch-up order
  ``max_active_runs=1`` gives).

Every table partition, every product and released file (manifests included) and every daily HTML page
must end byte-identical to the reference: the bytes are the truth here, and equality is the only
tolerance that means "same result". ``runs`` (times, run ids, the deferred attempts), ``ingest_log``
and ``reports/index.html`` (rewritten by every report with the days known at that moment) are logs,
not results, and are left out.
"""
from __future__ import annotations

import json
import random
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline import config as cfgmod
from pipeline import orchestration, runner
from pipeline.warehouse import Warehouse

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.xdist_group("order")

LIGHT = """\
[mission]
days = 3
[prediction]
days = 1.5
step_s = 10.0
[pointing]
step_s = 10.0
[attitude]
step_s = 30.0
load_step_s = 60.0
[force_model]
degree = 8
order = 8
third_body = []
drag_model = "harris_priester"
[fit]
max_points = 360
[maneuver]
horizon_days = 4.0
verify = false
"""
DATES = ["2025-10-01", "2025-10-02", "2025-10-03"]
LOGS = ("runs", "ingest_log", "catalog.duckdb", "demo_inputs")


def snapshot(root: Path) -> dict[str, bytes]:
    """{relative path: bytes} of every table partition, product, release file and daily page."""
    out = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root)
        # index.html and its per-day memos (reports/.index/, keyed on the digests of the runs records)
        # show the run log, like runs itself
        if (p.is_file() and rel.parts[0] not in LOGS and not p.name.startswith(".")
                and str(rel) != "reports/index.html" and rel.parts[:2] != ("reports", ".index")):
            out[str(rel)] = p.read_bytes()
    return out


def assert_same(ref: Path, got: Path) -> None:
    a, b = snapshot(ref), snapshot(got)
    assert sorted(a) == sorted(b), (sorted(set(a) ^ set(b)))[:10]
    differ = [k for k in a if a[k] != b[k]]
    assert differ == [], differ
    # what the comparison covered: each table's partitions, and the released files of each day
    assert any(k.startswith("attitude_quaternions/date=2025-10-03/") for k in a)
    assert any(k.startswith("coverage_summary/date=2025-10-03/") for k in a)
    assert sum(k.startswith("release/") for k in a) >= 3 * 3


def final_statuses(root: Path) -> dict[tuple[str, str], str]:
    last = {}
    for r in sorted(Warehouse(root).read("runs").to_pylist(), key=lambda r: r["started_utc"]):
        last[(r["date"], r["stage"])] = r["status"]
    return last


@pytest.fixture(scope="session")
def light(tmp_path_factory):
    """(inputs warehouse, mission file, config, sequential reference warehouse). Session scope: built
    once per worker even when other modules' tests run between this module's."""
    from pipeline.demo import generate_inputs
    from pipeline.ingest.base import IngestOptions
    from pipeline.ingest.service import ingest_files

    base = tmp_path_factory.mktemp("order")
    mission = base / "light.toml"
    mission.write_text(LIGHT)
    cfg = cfgmod.load_mission(str(mission))
    src = base / "inputs"
    inputs = generate_inputs(base / "demo_inputs", cfg)
    outs = ingest_files(Warehouse(src), [str(p) for p in inputs.files], IngestOptions(satellite=cfg["mission"]["satellite"]))
    assert all(o.status == "accepted" for o in outs), [(o.name, o.reason) for o in outs]
    ref = base / "sequential"
    shutil.copytree(src, ref)
    seq = runner.run_batch(ref, DATES, cfg)
    assert {o.status for o in seq} == {"ok"}, [(o.date, o.stage, o.status, o.message) for o in seq if o.status != "ok"]
    return src, mission, cfg, ref


def test_shuffled_stage_tasks_with_retries_equal_sequential_run(light, tmp_path, capsys):
    from pipeline.cli import main

    src, mission, cfg, ref = light
    wh = tmp_path / "shuffled"
    shutil.copytree(src, wh)
    sat = cfg["mission"]["satellite"]
    d1, d2, d3 = DATES

    # by hand first: `rgtops run --date D3` before D1 and D2. The stages that read D2 (and the same-day
    # stages reading theirs) are deferred, exit 3, nothing of theirs written, no release for D3
    args = ["--warehouse", str(wh), "--mission", str(mission), "--quiet", "--format", "json"]
    assert main(["run", "--date", d3, *args]) == 3
    rows = {r["stage"]: r for r in json.loads(capsys.readouterr().out)}
    print({k: v["status"] for k, v in rows.items()}, rows["attitude"]["message"], sep="\n")
    assert rows["nodes"]["status"] == "deferred" and f"prediction of {d2} has not run" in rows["nodes"]["message"]
    assert rows["attitude"]["status"] == "deferred" and f"attitude of {d2} has not run" in rows["attitude"]["message"]
    assert rows["coverage"]["status"] == "deferred" and f"coverage of {d2} has not run" in rows["coverage"]["message"]
    assert rows["products"]["status"] == "deferred"                 # reads D3's deferred quaternions
    assert rows["products"]["message"] == "waits for this date's attitude_quaternions (its stage was deferred)"
    assert rows["report"]["status"] == "deferred" and f"prediction of {d2} has not run" in rows["report"]["message"]
    assert rows["orbit_fit"]["status"] == rows["prediction"]["status"] == "ok"   # read only ingested data
    w = Warehouse(wh)
    assert d3 not in w.dates("attitude_quaternions") and d3 not in w.dates("node_crossings")
    assert not (wh / "release" / d3).exists()

    # then Airflow-style: the stage tasks of the three dates interleaved, a deferred task retried later
    queues = {d: list(runner.STAGES) for d in DATES}   # each date's tasks in DAG order
    rng = random.Random(21)
    active = [d3]                                      # the last date starts first
    deferred, order = [], []
    while any(queues.values()):
        if len(active) < len(DATES) and (rng.random() < 0.5 or not any(queues[d] for d in active)):
            active.append(next(d for d in DATES if d not in active))
        date = rng.choice([d for d in active if queues[d]])
        stage = queues[date][0]
        try:
            out = orchestration.stage_task(stage, date, sat, warehouse=str(wh), mission=str(mission))
        except orchestration.StageDeferred as exc:     # Airflow: up_for_retry, the run's later tasks wait
            deferred.append((date, stage, str(exc)))
            assert len(deferred) < 60, "deferred tasks never became runnable"
            continue
        assert out["status"] in ("ok", "skipped"), out
        order.append((date, stage, out["status"]))
        queues[date].pop(0)
    print(f"{len(order)} tasks, {len(deferred)} deferred attempts; first: {deferred[0][2][:240]}")
    # really out of order: D3's cross-day stages were tried before their earlier days were final (the
    # first of them in DAG order, prediction_check, reads D2's prediction)
    assert {(d, s) for d, s, _ in deferred} >= {(d3, "prediction_check")}
    assert all("waits for earlier days" in m and "run them first" in m for _, _, m in deferred)
    assert [s for d, s, st in order if d == d3 and st == "skipped"] == ["orbit_fit", "prediction", "roll_profile",
                                                                     "roll_polynomials", "maneuver_plan"]
    assert_same(ref, wh)
    seq, shuf = final_statuses(ref), final_statuses(wh)
    assert seq == shuf and set(seq.values()) == {"ok"}


def test_fingerprints_cover_the_earlier_days_read_and_a_changed_day_reruns_the_next(light, tmp_path):
    """Every earlier-day partition a stage reads is in its fingerprint (attitude: D-1's quaternions;
    nodes: the predictions of D-2, D-1; coverage: D-1's coverage_crossings and D's node_crossings; report: 30 days of ground-track
    error and D-1's prediction; nodes, maneuver_plan, report: the earliest ephemeris day, where the grid
    starts), so day D re-made after D+1 ran re-runs D+1's stage; and a D+1 stage
    whose earlier day is out of date (that day's own inputs changed since it ran) is deferred."""
    src, mission, cfg, ref = light
    mods = {m.NAME: m for m in runner.available_stages()}
    w = Warehouse(ref)
    d1, d2, d3 = DATES

    def days(stage, table):
        return {f.split("/")[0][5:] for t, f, _ in runner.stage_inputs(w, mods[stage], d3) if t == table}

    assert days("attitude", "attitude_quaternions") == {d2}
    assert days("nodes", "predicted_ephemeris") == {d1, d2}
    assert days("coverage", "node_crossings") == {d3}                 # incremental: D-1's cycle + D's crossings
    assert days("coverage", "coverage_crossings") == {d2}
    assert days("report", "ground_track_error") == {d1, d2, d3}
    assert days("report", "predicted_ephemeris") == {d2, d3}
    first = min(w.dates("ephemeris"))              # the grid's first node (nodes.grid_reference = first_node)
    assert first < d1 and all(first in days(s, "ephemeris") for s in ("nodes", "maneuver_plan", "report"))
    assert all(runner.pending_earlier_days(w, mods[s], d3, cfg, "L99") == [] for s in mods)

    wh = tmp_path / "changed"
    shutil.copytree(ref, wh)
    w = Warehouse(wh)
    t = w.read("attitude_quaternions", [d2])      # D2's quaternions re-made after D3 ran (one epoch fewer)
    w.write("attitude_quaternions", t.slice(0, t.num_rows - 1), date=d2)
    [out] = runner.run_batch(wh, [d3], cfg, stages=["attitude"])
    assert out.status == "ok" and f"inputs changed: attitude_quaternions/date={d2}/" in out.reason, out
    t = w.read("roll_profile", [d2])              # D2's roll input changed, D2's attitude not re-run yet
    w.write("roll_profile", t.slice(0, t.num_rows - 1), date=d2)
    pending = runner.pending_earlier_days(w, mods["attitude"], d3, cfg, "L99")
    assert pending == [f"attitude of {d2} is out of date: its inputs changed since it ran"], pending
    [out] = runner.run_batch(wh, [d3], cfg, stages=["attitude"])
    assert out.status == "deferred" and pending[0] in out.message
    assert runner.exit_status([out]) == 3


@pytest.mark.slow
def test_dag_catchup_of_three_days_equals_sequential_run(light, tmp_path, airflow_env):
    src, mission, cfg, ref = light
    wh = tmp_path / "dag"
    shutil.copytree(src, wh)
    env = airflow_env(RGTOPS_WAREHOUSE=wh, RGTOPS_MISSION=mission)
    code = f"""
import datetime as dt, json
from airflow.dag_processing.dagbag import DagBag
dag = DagBag(dag_folder={str(ROOT / 'dags')!r}).dags['rgtops_daily']
out = {{'max_active_runs': dag.max_active_runs, 'runs': []}}
for day in {DATES!r}:                       # the catch-up order of max_active_runs=1: oldest first
    run = dag.test(logical_date=dt.datetime.fromisoformat(day).replace(tzinfo=dt.timezone.utc))
    out['runs'].append([day, str(run.state), sorted({{str(ti.state) for ti in run.get_task_instances()}})])
print(json.dumps(out))
"""
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stderr[-3000:]
    info = json.loads(res.stdout.strip().splitlines()[-1])
    print("dag.test() catch-up:", info)
    assert info["max_active_runs"] == 1
    assert [r[0] for r in info["runs"]] == DATES and all(r[1].endswith("success") for r in info["runs"]), info
    assert_same(ref, wh)
    assert final_statuses(wh) == final_statuses(ref)
