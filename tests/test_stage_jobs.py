"""The runner's two-process schedule of a date (``stage_jobs`` > 1, pipeline.runner._run_date): which
stages may overlap, and a stage worker that fails, raises or dies is recorded as the stage's failure —
the batch goes on, nothing is left running. (That the tables and products are those of the serial run
is ``tests/test_batch.py::test_rerun_changes_no_byte``.)"""
from __future__ import annotations

import os
import signal

import pytest

from pipeline import config as cfgmod
from pipeline import runner


def test_only_stages_without_shared_tables_overlap():
    mods = runner.available_stages()
    by = {m.NAME: m for m in mods}
    # the pointing chain and the maneuver plan share no table: they may run at once
    for s in ("roll_profile", "roll_polynomials", "attitude"):
        assert not runner._conflict(by[s], by["maneuver_plan"]), s
    # a reader and the writer of its input never overlap, and the day-summary stages overlap nothing
    assert runner._conflict(by["prediction"], by["maneuver_plan"])
    assert runner._conflict(by["roll_profile"], by["roll_polynomials"])
    for s in runner.STAGES:
        if s not in ("products", "report"):
            assert runner._conflict(by[s], by["products"]) and runner._conflict(by[s], by["report"]), s
    # a worker takes only a stage that no later stage of the day reads (products/report aside)
    assert runner._leaves(mods) == {"prediction_check", "roll_polynomials", "attitude", "maneuver_plan", "coverage"}


_SCRIPT = """
import json, os, signal, sys
from pipeline import config as cfgmod, runner
from pipeline.stages import coverage
from pipeline.stages.base import StageResult

def die(ctx):
    os.kill(os.getpid(), signal.SIGKILL)

def boom(ctx):
    raise ValueError("coverage: bad crossing table")

def ok(ctx):
    return StageResult("ok", message=f"ran in {'the batch' if os.getpid() == BATCH else 'a worker'}")

BATCH = os.getpid()
coverage.run = {"die": die, "boom": boom, "ok": ok}[sys.argv[2]]
outs = runner.run_batch(sys.argv[1], ["2025-10-01"], cfgmod.load_mission(None), stages=["orbit_fit", "coverage"],
                        stage_jobs=2)
print(json.dumps([[o.stage, o.status, o.message, o.cpu_s] for o in outs] + [runner.exit_status(outs)]))
"""


def _empty_batch(tmp_path, how: str) -> tuple[list, int]:
    """orbit_fit (in the batch process) beside coverage (in a worker, its ``run`` replaced by ``how``) on
    an empty warehouse, in a fresh interpreter: this test process may hold a JVM (the Orekit tests), where
    the runner does not fork (:func:`pipeline.runner.fork_blocker`). Returns ([stage, status, message,
    cpu_s] per outcome, the batch's exit status)."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    res = subprocess.run([sys.executable, "-c", _SCRIPT, str(tmp_path / "wh"), how], capture_output=True, text=True,
                         cwd=Path(__file__).resolve().parents[1], timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    *outs, code = json.loads(res.stdout.strip().splitlines()[-1])
    return outs, code


def test_a_leaf_stage_runs_in_a_worker_and_reports_its_cpu(tmp_path):
    outs, _ = _empty_batch(tmp_path, "ok")
    assert [o[:3] for o in outs] == [["orbit_fit", "no_input", outs[0][2]], ["coverage", "ok", "ran in a worker"]]
    assert outs[1][3] is not None and outs[1][3] >= 0.0


def test_a_worker_killed_by_a_signal_is_the_stage_failing(tmp_path):
    outs, _ = _empty_batch(tmp_path, "die")
    assert [o[0] for o in outs] == ["orbit_fit", "coverage"]
    stage, status, message, _ = outs[1]
    assert status == "failed"
    assert "worker process" in message and "signal 9" in message, message
    assert outs[0][1] == "no_input"            # the batch process went on with its own stage
    sat = cfgmod.load_mission(None)["mission"]["satellite"]
    rec = runner._last_run(runner.Warehouse(tmp_path / "wh"), "coverage", "2025-10-01", sat)
    assert rec["status"] == "failed" and "signal 9" in rec["message"]


def test_an_exception_in_a_worker_is_recorded_like_one_in_the_batch(tmp_path):
    outs, code = _empty_batch(tmp_path, "boom")
    assert outs[1][1:3] == ["failed", "ValueError: coverage: bad crossing table"]
    assert code == 1                           # a failed stage: the batch's exit status says so


def test_no_fork_beside_a_jvm(monkeypatch):
    """A JVM in the process (JPype): the runner does not fork (a child would hang in the JVM)."""
    import sys
    import types

    fake = types.SimpleNamespace(isJVMStarted=lambda: True)
    monkeypatch.setitem(sys.modules, "jpype", fake)
    assert runner.fork_blocker() == "a JVM runs in this process (JPype)"
    fake.isJVMStarted = lambda: False
    assert runner.fork_blocker() is None


def test_stage_jobs_setting_is_checked(tmp_path, monkeypatch):
    monkeypatch.setenv("RGTOPS_STAGE_JOBS", "zero")
    with pytest.raises(ValueError, match="RGTOPS_STAGE_JOBS"):
        runner.default_stage_jobs()
    monkeypatch.setenv("RGTOPS_STAGE_JOBS", "1")
    assert runner.default_stage_jobs() == 1
    monkeypatch.delenv("RGTOPS_STAGE_JOBS")          # the product's default: the machine's cores, up to 2
    assert runner.default_stage_jobs() == (2 if (os.cpu_count() or 1) >= 2 else 1)
    with pytest.raises(ValueError, match="stage_jobs 0"):
        runner.run_batch(tmp_path / "wh", ["2025-10-01"], cfgmod.load_mission(None), stage_jobs=0)


def _processes_naming(path: str) -> list[int]:
    """PIDs whose command line names ``path`` (a forked stage worker carries its batch's command line)."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/cmdline", "rb") as fh:
                    if path.encode() in fh.read():
                        out.append(int(d))
            except OSError:
                pass
    return out


@pytest.mark.slow
def test_sigkill_of_the_batch_takes_its_worker_and_resumes_to_the_same_bytes(demo_ingested, demo_day, tmp_path):
    """``rgtops run --stage-jobs 2`` killed (SIGKILL) while maneuver_plan runs in its worker: the worker
    dies with it (PR_SET_PDEATHSIG — nothing keeps writing behind a dead batch), and the day run again
    ends with the bytes of the undisturbed run (``demo_day``)."""
    import shutil
    import subprocess
    import sys
    import time
    from pathlib import Path

    from conftest import snapshot

    src, cfg, dates = demo_ingested
    victim = tmp_path / "victim"
    shutil.copytree(src, victim)
    cmd = [sys.executable, "-m", "pipeline.cli", "run", "--warehouse", str(victim), "--date", dates[0],
           "--set", f"mission.days={cfg['mission']['days']}", "--quiet", "--stage-jobs", "2"]
    proc = subprocess.Popen(cmd, cwd=Path(__file__).resolve().parents[1], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    runs_dir = victim / "runs" / f"date={dates[0]}"
    deadline = time.time() + 180
    workers: list[int] = []
    while time.time() < deadline and proc.poll() is None:
        # maneuver_plan is handed to a worker when prediction_check starts (its inputs are then final)
        if (runs_dir / "stage-prediction.parquet").exists():
            workers = [p for p in _processes_naming(str(victim)) if p != proc.pid]
            if workers:
                break
        time.sleep(0.02)
    assert proc.poll() is None and workers, "no stage worker was seen running before the batch ended"
    os.kill(proc.pid, signal.SIGKILL)
    assert proc.wait() == -signal.SIGKILL
    left = workers
    end = time.time() + 10
    while left and time.time() < end:
        time.sleep(0.05)
        left = [p for p in _processes_naming(str(victim)) if p in workers]
    assert left == [], f"stage worker(s) {left} still running after their batch was killed"
    assert not (runs_dir / "stage-maneuver_plan.parquet").exists()     # killed before it was recorded
    resumed = runner.run_batch(victim, dates[:1], cfg, stage_jobs=2)
    assert all(o.status != "failed" for o in resumed), [(o.stage, o.message) for o in resumed]
    a, b = snapshot(demo_day[0]), snapshot(victim)
    assert sorted(a) == sorted(b)
    assert [k for k in a if a[k] != b[k]] == []
