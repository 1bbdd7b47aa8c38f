"""The daily batch is boring: same inputs → same bytes; a SIGKILL mid-run resumes to the same outputs;
a late file re-runs what it feeds and the runs table says why; two runs cannot interleave."""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import snapshot, writable_copy
from pipeline import runner
from pipeline.warehouse import Warehouse

pytestmark = pytest.mark.slow


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _runs_rows(root: Path, date: str) -> dict:
    t = Warehouse(root).read("runs", [date])
    return {r["stage"]: r for r in t.to_pylist()}


_FORCED_TWO_PROCESSES = """
import json, sys
from pipeline import config as cfgmod, runner
cfg = cfgmod.load_mission(None, [f"mission.days={sys.argv[3]}"])
outs = runner.run_batch(sys.argv[1], [sys.argv[2]], cfg, force=True, stage_jobs=2)
print(json.dumps([[o.stage, o.status, o.message, o.cpu_s] for o in outs]))
"""


def test_rerun_changes_no_byte(demo_day, tmp_path):
    """Same inputs, same bytes — and one stage at a time (stage_jobs=1) or two at once (stage_jobs=2,
    maneuver_plan in a forked worker beside the pointing chain) make the same tables and products. The
    serial run is the session's shared demo day (conftest ``demo_day``: RGTOPS_STAGE_JOBS=1), copied; the
    last assertion checks that it did run one stage at a time."""
    src, cfg, dates, first, _ = demo_day
    root = writable_copy(src, tmp_path / "wh")
    assert runner.exit_status(first) in (0, 3), [(o.stage, o.status, o.message) for o in first]
    serial = _runs_rows(root, dates[0])
    before = snapshot(root)
    again = runner.run_batch(root, dates[:1], cfg)
    assert {o.status for o in again} == {"skipped"}, [(o.stage, o.status, o.reason) for o in again]
    # the forced re-run with two processes, in a fresh interpreter: an xdist worker may hold a JVM (the
    # Orekit tests), where the runner does not fork (runner.fork_blocker)
    res = subprocess.run([sys.executable, "-c", _FORCED_TWO_PROCESSES, str(root), dates[0], str(cfg["mission"]["days"])],
                         cwd=Path(__file__).resolve().parents[1], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    forced = json.loads(res.stdout.strip().splitlines()[-1])
    assert all(o[1] != "failed" for o in forced), forced
    assert [o[0] for o in forced] == [o.stage for o in first] == runner.STAGES   # stage order kept
    assert [(o[1], o[2]) for o in forced] == [(o.status, o.message) for o in first]
    mp = next(o for o in forced if o[0] == "maneuver_plan")
    assert mp[3] is not None and mp[3] > 0.1, mp           # its CPU seconds came back from its worker
    par = _runs_rows(root, dates[0])
    assert sorted(par) == sorted(runner.STAGES)
    assert [(par[o.stage]["status"], par[o.stage]["message"]) for o in first] == \
        [(o.status, o.message) for o in first]
    assert all(par[s]["reason"] == "forced (--force)" for s in runner.STAGES)
    after = snapshot(root)
    assert sorted(before) == sorted(after)
    changed = [k for k in before if before[k] != after[k]]
    assert not changed, f"re-running {dates[0]} changed {changed}"
    # the two-process run did overlap: maneuver_plan started before the pointing chain ended (and the
    # serial run did not)
    assert par["maneuver_plan"]["started_utc"] < par["attitude"]["ended_utc"]
    assert serial["maneuver_plan"]["started_utc"] >= serial["attitude"]["ended_utc"]


def test_sigkill_then_resume_matches_uninterrupted(demo_ingested, demo_day, tmp_path):
    src, cfg, dates = demo_ingested
    ref = demo_day[0]     # the undisturbed run (shared, read-only)
    victim = _copy(src, tmp_path / "victim")
    cmd = [sys.executable, "-m", "pipeline.cli", "run", "--warehouse", str(victim), "--date", dates[0],
           "--set", f"mission.days={cfg['mission']['days']}", "--quiet"]
    proc = subprocess.Popen(cmd, cwd=Path(__file__).resolve().parents[1], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    # kill once at least one stage has recorded its run, i.e. in the middle of the batch
    deadline = time.time() + 120
    runs_dir = victim / "runs" / f"date={dates[0]}"
    while time.time() < deadline and proc.poll() is None:
        if runs_dir.exists() and len(list(runs_dir.glob("stage-*.parquet"))) >= 2:
            break
        time.sleep(0.05)
    # the kill must land on a running child: a batch that finished first would make this test a plain
    # re-run (issue 19)
    assert proc.poll() is None, f"the batch finished (exit {proc.returncode}) before the SIGKILL"
    os.kill(proc.pid, signal.SIGKILL)
    assert proc.wait() == -signal.SIGKILL, proc.returncode
    recorded = sorted(p.stem for p in runs_dir.glob("stage-*.parquet"))
    complete = sorted(p.stem for p in (ref / "runs" / f"date={dates[0]}").glob("stage-*.parquet"))
    print(f"SIGKILL mid-run; stages recorded before the kill: {recorded} of {len(complete)}")
    assert 2 <= len(recorded) < len(complete), (recorded, complete)
    resumed = runner.run_batch(victim, dates[:1], cfg)
    assert all(o.status != "failed" for o in resumed), [(o.stage, o.message) for o in resumed]
    a, b = snapshot(ref), snapshot(victim)
    assert sorted(a) == sorted(b)
    assert [k for k in a if a[k] != b[k]] == []


def test_late_gps_file_reruns_and_says_why(demo_ingested, tmp_path):
    from pipeline.ingest.base import IngestOptions
    from pipeline.ingest.service import ingest_files

    src, cfg, dates = demo_ingested
    wh = Warehouse(tmp_path / "wh")
    opts = IngestOptions(satellite=cfg["mission"]["satellite"])
    late = src / "demo_inputs" / f"gps_{dates[0].replace('-', '')}.sp3"  # the fit day of dates[1]
    early = [str(p) for p in sorted((src / "demo_inputs").rglob("*")) if p.is_file() and p.name != late.name]
    assert all(o.status == "accepted" for o in ingest_files(wh, early, opts))
    first = runner.run_batch(wh.root, dates[1:2], cfg)
    fit = next(o for o in first if o.stage == "orbit_fit")
    assert fit.status == "no_input", (fit.status, fit.message)
    assert runner.exit_status(first) == 3
    assert ingest_files(wh, [str(late)], opts)[0].status == "accepted"
    second = runner.run_batch(wh.root, dates[1:2], cfg)
    fit2 = next(o for o in second if o.stage == "orbit_fit")
    assert fit2.status == "ok", fit2.message
    assert "inputs changed: ephemeris/" in fit2.reason, fit2.reason
    rows = [r for r in wh.read("runs", [dates[1]]).to_pylist() if r["stage"] == "orbit_fit"]
    assert [r["status"] for r in rows] == ["no_input", "ok"] and rows[-1]["reason"] == fit2.reason
    print("runs table says:", rows[-1]["reason"])


def test_two_runs_cannot_interleave(tmp_path):
    wh = Warehouse(tmp_path / "wh")
    with runner.run_lock(wh):
        with pytest.raises(runner.RunLockedError, match="another batch holds"):
            with runner.run_lock(wh):
                pass


def test_missing_gps_gives_clear_status_not_silent_success(tmp_path):
    from pipeline import config as cfgmod

    cfg = cfgmod.load_mission()
    outcomes = runner.run_batch(tmp_path / "empty", ["2025-10-01"], cfg)
    by = {o.stage: o for o in outcomes}
    assert runner.exit_status(outcomes) == 3
    assert by["orbit_fit"].status == "no_input" and by["orbit_fit"].message
    assert json.dumps([o.status for o in outcomes]).count("ok") < len(outcomes)
