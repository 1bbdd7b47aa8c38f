"""Benchmark of a backfill of daily batches on the demo mission (issue 10): wall time per day, peak
memory, warehouse size, and the projection to a year.

Generates the demo inputs for ``--days`` days (``pipeline.demo.generate_inputs`` with
``mission.days = N``: daily GPS SP3 files, the reference track over the days run, the flux CSV), ingests
them, then runs ``pipeline.runner.run_batch`` over the N dates in order (the ``rgtops run --date D1
--through D2`` code path). Baseline in the same process: the first day's batch; the ratio of the
later days' mean to it shows whether the per-day cost grows with the warehouse.

Peak memory: ``resource.getrusage(RUSAGE_SELF).ru_maxrss`` (the whole process: generation, ingest and
batches; the batches' own peak is printed separately as the RSS growth seen after generation).

Usage: .venv/bin/python bench/bench_backfill.py --days 365 [--keep DIR]     # the full year
       .venv/bin/python bench/bench_backfill.py --days 100 --max-wall-s 1200  # what this session ran
"""
from __future__ import annotations

import argparse
import datetime as dt
import os
import resource
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))


def rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def tree_size(root: Path, skip=("demo_inputs",)) -> tuple[int, dict]:
    per: dict = {}
    for p in root.rglob("*"):
        if p.is_file():
            top = p.relative_to(root).parts[0]
            if top in skip:
                continue
            per[top] = per.get(top, 0) + p.stat().st_size
    return sum(per.values()), per


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--days", type=int, default=30)
    ap.add_argument("--max-wall-s", type=float, default=0.0,
                    help="stop after the day that passes this batch wall time (0 = run every day)")
    ap.add_argument("--keep", metavar="DIR", help="warehouse folder to keep (default: a temp folder, removed)")
    a = ap.parse_args()

    from bench_campaign import machine
    from pipeline import config as cfgmod
    from pipeline import runner
    from pipeline.demo import generate_inputs
    from pipeline.ingest.base import IngestOptions
    from pipeline.ingest.service import ingest_files
    from pipeline.warehouse import Warehouse

    print(f"machine: {machine()}")
    base = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="bench-backfill-"))
    root = base / "wh"
    shutil.rmtree(root, ignore_errors=True)
    try:
        cfg = cfgmod.load_mission(None, [f"mission.days={a.days}"])
        t = time.perf_counter()
        inputs = generate_inputs(root / "demo_inputs", cfg)
        t_gen = time.perf_counter() - t
        t = time.perf_counter()
        outs = ingest_files(Warehouse(root), [str(p) for p in inputs.files],
                            IngestOptions(satellite=cfg["mission"]["satellite"]))
        t_ing = time.perf_counter() - t
        bad = [o for o in outs if o.status != "accepted"]
        in_size = sum(p.stat().st_size for p in inputs.files)
        print(f"inputs for {a.days} days: {len(inputs.files)} files, {in_size / 2**20:.1f} MiB, generated in "
              f"{t_gen:.1f} s, ingested in {t_ing:.1f} s ({len(bad)} rejected); RSS so far {rss_mib():.0f} MiB")
        rss_before = rss_mib()
        d0 = dt.date.fromisoformat(cfg["mission"]["start_date"])
        dates = runner.dates_between(d0.isoformat(), (d0 + dt.timedelta(days=a.days - 1)).isoformat())
        per_day: dict[str, float] = {}
        statuses: dict[str, int] = {}
        t_day = [time.perf_counter()]

        def progress(o):
            statuses[o.status] = statuses.get(o.status, 0) + 1
            if o.stage == runner.STAGES[-1]:
                now = time.perf_counter()
                per_day[o.date] = now - t_day[0]
                t_day[0] = now
                print(f"  {o.date}: {per_day[o.date]:.1f} s", flush=True)

        t = time.perf_counter()
        outcomes = []
        for d in dates:     # one date at a time (what run_batch does for a range) so --max-wall-s can stop
            outcomes += runner.run_batch(root, [d], cfg, progress=progress)
            if a.max_wall_s and time.perf_counter() - t > a.max_wall_s:
                print(f"stopped after {d} (--max-wall-s {a.max_wall_s:.0f})")
                break
        wall = time.perf_counter() - t
        days = [per_day[d] for d in dates if d in per_day]
        first = days[0]
        rest = days[1:] or days
        tail = days[-min(10, len(days)):]
        size, per = tree_size(root)
        top = ", ".join(f"{k} {v / 2**20:.1f}" for k, v in sorted(per.items(), key=lambda kv: -kv[1])[:6])
        by_stage: dict[str, float] = {}
        for o in outcomes:
            by_stage[o.stage] = by_stage.get(o.stage, 0.0) + o.duration_s
        stages = ", ".join(f"{k} {v / len(days):.2f}" for k, v in sorted(by_stage.items(), key=lambda kv: -kv[1]))
        print(f"backfill of {len(days)} daily batches: {wall:.1f} s wall ({wall / len(days):.2f} s/day; first day "
              f"{first:.2f} s, later days mean {statistics.mean(rest):.2f} s = {statistics.mean(rest) / first:.2f}x "
              f"the first, last {len(tail)} days {statistics.mean(tail):.2f} s, median "
              f"{statistics.median(days):.2f}, max {max(days):.2f}); stage statuses {statuses}; exit status "
              f"{runner.exit_status(outcomes)}")
        print(f"per-day stage time (s): {stages}")
        print(f"peak RSS {rss_mib():.0f} MiB (process; {rss_before:.0f} MiB before the batches); warehouse "
              f"{size / 2**20:.1f} MiB without demo_inputs ({size / 2**20 / len(days):.2f} MiB/day; MiB per "
              f"folder: {top})")
        if len(days) < 365:
            print(f"{len(days)} of the {a.days} days generated were run")
            proj = wall / len(days) * 365
            print(f"projected 365-day backfill at the measured rate: {proj / 3600:.2f} h, warehouse "
                  f"~{size / len(days) * 365 / 2**30:.2f} GiB (linear in days)")
    finally:
        if not a.keep:
            shutil.rmtree(base, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
