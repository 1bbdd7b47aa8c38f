"""Benchmark of one operational day (issue 15): ``rgtops run --date D --force`` in a fresh process, as
cron or Airflow runs it every morning, on a kept backfill warehouse — so nothing is warm: no imports,
no read caches, no parsed checksum records. The backfill benchmark (``bench_backfill.py``) runs all
its batches in one process, whose caches hide what a day costs when every read starts cold; this
measures that, for an early and a late day of the same warehouse (the late day's history is a year
long), so the ratio says whether the operational cost grows with the warehouse's age.

Each run works on a hard-linked copy (``cp -al``: the run's atomic writes replace links, never the kept
files' bytes; the lock files, written in place, are unlinked first), and the days' mission config is the demo's with ``mission.days`` of the kept backfill.
Prints, per day: wall and CPU seconds of the child process and the per-stage wall seconds it reports.

Usage: .venv/bin/python bench/bench_fresh_day.py WAREHOUSE --days 365 [--date 2025-10-11 --date 2026-09-30]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def fresh_day(warehouse: Path, date: str, days: int) -> dict:
    """One forced ``rgtops run --date`` in a new process on a hard-linked copy of ``warehouse``."""
    tmp = Path(tempfile.mkdtemp(prefix="rgtops-fresh-"))
    try:
        copy = tmp / "wh"
        subprocess.run(["cp", "-al", str(warehouse), str(copy)], check=True)
        for lock in (".run.lock", ".write.lock"):   # written in place: the copy gets its own (a link would
            (copy / lock).unlink(missing_ok=True)   # share the kept warehouse's lock and its holder text)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        p = subprocess.run([str(ROOT / ".venv" / "bin" / "rgtops"), "run", "--warehouse", str(copy), "--date", date,
                            "--force", "--quiet", "--format", "json", "--set", f"mission.days={days}"],
                           capture_output=True, text=True, env={**os.environ, "PYTHONHASHSEED": "0"})
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        rows = json.loads(p.stdout) if p.stdout.strip().startswith("[") else []
        return {"date": date, "rc": p.returncode, "wall_s": wall,
                "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
                "stages": {r["stage"]: (r["status"], r.get("duration_s")) for r in rows},
                "stderr": p.stderr[-500:]}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("warehouse", type=Path)
    ap.add_argument("--days", type=int, required=True, help="mission.days of the kept backfill")
    ap.add_argument("--date", action="append", help="days to run (default: the 11th and the last stored day)")
    a = ap.parse_args(argv)
    dates = a.date
    if not dates:
        have = sorted(p.name[5:] for p in (a.warehouse / "runs").iterdir() if p.name.startswith("date="))
        dates = [have[min(10, len(have) - 1)], have[-1]]
    out = []
    for d in dates:
        r = fresh_day(a.warehouse, d, a.days)
        out.append(r)
        st = ", ".join(f"{k} {v[0]} {v[1]:.2f}" for k, v in r["stages"].items() if v[1] is not None)
        print(f"{d}: rc {r['rc']}, {r['wall_s']:.2f} s wall, {r['cpu_s']:.2f} s CPU (fresh process) — {st}", flush=True)
        if r["rc"] not in (0, 3):
            print(r["stderr"], file=sys.stderr)
    if len(out) >= 2 and out[0]["cpu_s"] > 0:
        print(f"last / first: CPU {out[-1]['cpu_s'] / out[0]['cpu_s']:.2f}x, wall {out[-1]['wall_s'] / out[0]['wall_s']:.2f}x")
    return 0 if all(r["rc"] in (0, 3) for r in out) else 1


if __name__ == "__main__":
    sys.exit(main())
