"""Benchmark: wall time of one demo day's full batch and of each stage (issue 8; goal < 15 s a day at
1 Hz pointing products). Generates and ingests the demo inputs in a temporary warehouse, runs the first
demo day cold (numba caches warm from a previous run or not, as found), then the second day, and prints
each stage's time and its share of the day, and the day's total as a ratio to the 15 s goal.

    .venv/bin/python bench/bench_batch.py [--days 2]
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from pipeline import config as cfgmod
from pipeline import runner
from pipeline.demo import generate_inputs
from pipeline.ingest.base import IngestOptions
from pipeline.ingest.service import ingest_files
from pipeline.warehouse import Warehouse

GOAL_S = 15.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--days", type=int, default=2)
    args = ap.parse_args()
    cfg = cfgmod.load_mission(None, [f"mission.days={args.days}"])
    with tempfile.TemporaryDirectory() as tmp:
        wh = Warehouse(Path(tmp) / "wh")
        t = time.perf_counter()
        inputs = generate_inputs(wh.root / "demo_inputs", cfg)
        t_gen = time.perf_counter() - t
        t = time.perf_counter()
        ingest_files(wh, [str(p) for p in inputs.files], IngestOptions(satellite=cfg["mission"]["satellite"]))
        t_ing = time.perf_counter() - t
        print(f"demo inputs generated in {t_gen:.2f} s, ingested in {t_ing:.2f} s")
        start = np.datetime64(cfg["mission"]["start_date"])
        for k in range(args.days):
            date = str(start + np.timedelta64(k, "D"))
            t = time.perf_counter()
            outs = runner.run_batch(wh.root, [date], cfg)
            total = time.perf_counter() - t
            print(f"\n{date}: full batch {total:.2f} s = {total / GOAL_S:.2f} x the {GOAL_S:.0f} s goal")
            for o in outs:
                print(f"  {o.stage:<17} {o.status:<9} {o.duration_s:7.2f} s  {o.duration_s / total:6.1%}")
            t = time.perf_counter()
            runner.run_batch(wh.root, [date], cfg)
            again = time.perf_counter() - t
            print(f"  re-run of the same date (all skipped): {again:.2f} s = {again / total:.3f} x the full batch")


if __name__ == "__main__":
    main()
