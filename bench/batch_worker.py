"""One demo backfill measured in its own process, for ``bench_batch.py`` and ``bench_backfill.py``
(issue 15). Run against a source tree given on the command line — this tree, or a ``git worktree``
of an earlier commit — so that the benchmark compares two implementations on the same machine in
the same run:

    python bench/batch_worker.py SRC_ROOT DAYS OUT.json [--profile-day K] [--keep DIR]

SRC_ROOT goes first on ``sys.path`` (its ``pipeline``/``ops``/``products``/``schemas`` are imported).
The worker generates and ingests the demo inputs for DAYS days (``pipeline.demo.generate_inputs``,
``mission.days = DAYS``), runs ``pipeline.runner.run_batch`` one date at a time (the ``rgtops run
--date D1 --through D2`` code path) and writes JSON: per day and stage the wall time and this
process's CPU time (``time.process_time``, less sensitive to other jobs on a shared machine),
statuses (CPU: this process and its forked stage workers), bytes stored per top-level folder of the warehouse (``demo_inputs`` excluded; ``release``
hard links to ``products`` counted once, by inode), the peak RSS (``ru_maxrss``; also its value when
the inputs are generated and ingested, and the resident set after each day) and, with
``--profile-day K``, the top of a cProfile of day K (0-based) by internal time.
"""
from __future__ import annotations

import cProfile
import io
import json
import os
import pstats
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path


def tree_bytes(root: Path, skip=("demo_inputs",)) -> dict:
    """Bytes per top-level folder, each inode counted once (a hard-linked release file is stored once)."""
    per: dict = {}
    seen: set = set()
    for p in sorted(root.rglob("*")):
        if not p.is_file() or p.is_symlink():
            continue
        top = p.relative_to(root).parts[0]
        if top in skip:
            continue
        st = p.stat()
        if (st.st_dev, st.st_ino) in seen:
            continue
        seen.add((st.st_dev, st.st_ino))
        per[top] = per.get(top, 0) + st.st_size
    return per


def _cpu_with_children() -> float:
    """CPU seconds of this process and of its finished children (the runner's forked stage workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _burn_planned(root, date: str) -> bool:
    """Whether the day's ``maneuver_plan`` planned a burn (and so propagated its verification arc): the
    flight's own share of a day's cost, read after the day's timing."""
    from pipeline.warehouse import Warehouse

    wh = Warehouse(root)
    if date not in wh.dates("maneuver_plan"):
        return False
    return "maintenance" in wh.read("maneuver_plan", [date]).column("kind").to_pylist()


def _rss_now_mib() -> float:
    """The process's resident set now (Linux /proc/self/statm; ru_maxrss is the peak so far)."""
    try:
        return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        return float("nan")


def main(argv: list[str]) -> int:
    src, days, out = Path(argv[0]).resolve(), int(argv[1]), Path(argv[2])
    profile_day = int(argv[argv.index("--profile-day") + 1]) if "--profile-day" in argv else -1
    keep = Path(argv[argv.index("--keep") + 1]) if "--keep" in argv else None
    sys.path.insert(0, str(src))
    os.chdir(src)
    from pipeline import config as cfgmod
    from pipeline import runner
    from pipeline.demo import generate_inputs
    from pipeline.ingest.base import IngestOptions
    from pipeline.ingest.service import ingest_files
    from pipeline.warehouse import Warehouse

    import pipeline
    assert Path(pipeline.__file__).resolve().is_relative_to(src), pipeline.__file__
    base = keep or Path(tempfile.mkdtemp(prefix="bench-batch-"))
    root = base / "wh"
    shutil.rmtree(root, ignore_errors=True)
    res: dict = {"src": str(src), "days": days, "per_day": []}
    try:
        cfg = cfgmod.load_mission(None, [f"mission.days={days}"])
        t = time.perf_counter()
        inputs = generate_inputs(root / "demo_inputs", cfg)
        res["generate_s"] = time.perf_counter() - t
        t = time.perf_counter()
        ingest_files(Warehouse(root), [str(p) for p in inputs.files], IngestOptions(satellite=cfg["mission"]["satellite"]))
        res["ingest_s"] = time.perf_counter() - t
        res["rss_before_batches_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        import datetime as dt
        d0 = dt.date.fromisoformat(cfg["mission"]["start_date"])
        for k in range(days):
            date = (d0 + dt.timedelta(days=k)).isoformat()
            stages: dict = {}
            mark = [time.process_time()]

            def progress(o, stages=stages, mark=mark):
                # the stage's own CPU seconds (its forked worker's when it ran beside another stage); a
                # runner before stage_jobs reports none: then this process's CPU since the last stage
                now = time.process_time()
                cpu = o.cpu_s if hasattr(o, "cpu_s") else now - mark[0]
                stages[o.stage] = {"status": o.status, "wall_s": o.duration_s, "cpu_s": cpu or 0.0}
                mark[0] = now

            prof = cProfile.Profile() if k == profile_day else None
            t, c = time.perf_counter(), _cpu_with_children()
            if prof:
                prof.enable()
            runner.run_batch(root, [date], cfg, progress=progress)
            if prof:
                prof.disable()
                s = io.StringIO()
                pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(15)
                res["profile"] = s.getvalue()
            wall, cpu = time.perf_counter() - t, _cpu_with_children() - c
            res["per_day"].append({"date": date, "wall_s": wall, "cpu_s": cpu, "stages": stages,
                                   "profiled": prof is not None, "rss_mib": _rss_now_mib(),
                                   "burn_planned": _burn_planned(root, date)})
            print(f"  [{src.name}] {date}: {wall:.2f} s wall, {cpu:.2f} s CPU", flush=True)
        res["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        # the largest forked stage worker (its resident set counts the pages it shares with this process)
        res["peak_rss_worker_mib"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        res["bytes_per_folder"] = tree_bytes(root)
    finally:
        if keep is None:
            shutil.rmtree(base, ignore_errors=True)
    out.write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
