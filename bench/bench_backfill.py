"""Benchmark of a backfill of daily batches on the demo mission (issues 10 and 15): seconds per day and
per stage, whether the per-day cost stays flat as the warehouse ages, MiB stored per table per day,
peak RSS, the projection to a year — and, with ``--baseline REV``, the same figures for an earlier
commit (a ``git worktree``) in the same run, with the ratios.

Each implementation runs in its own process (``bench/batch_worker.py``: demo inputs for ``--days``
days generated and ingested, then ``pipeline.runner.run_batch`` date by date — the ``rgtops run --date
D1 --through D2`` code path). Flatness: the mean of the last 10 days over the mean of the first 10
after day 1 (goal ≤ 1.1). Goals (issue 15): median ≤ 3 s per day, a year ≤ 20 min, ≤ 10 MiB per
day, peak RSS ≤ 1 GiB. Wall seconds and the process's CPU seconds are both printed (shared machine).

Usage: .venv/bin/python bench/bench_backfill.py --days 30 [--baseline 3a7f784 [--baseline-days 10]]
       .venv/bin/python bench/bench_backfill.py --days 365 [--keep DIR]     # the full year
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))


def summary(res: dict) -> dict:
    days = res["per_day"]
    later = days[1:] or days
    walls = [d["wall_s"] for d in days]
    cpus = [d["cpu_s"] for d in days]
    k = min(10, len(later))
    first10, last10 = later[:k], later[-k:]
    by_stage: dict = {}
    for d in later:
        for s, f in d["stages"].items():
            by_stage.setdefault(s, []).append(f["cpu_s"])
    return {"n": len(days), "total_wall_s": sum(walls), "median_wall_s": statistics.median(walls),
            "median_cpu_s": statistics.median(cpus), "first_wall_s": walls[0], "max_wall_s": max(walls),
            "flat_cpu": statistics.mean(d["cpu_s"] for d in last10) / statistics.mean(d["cpu_s"] for d in first10),
            "flat_wall": statistics.mean(d["wall_s"] for d in last10) / statistics.mean(d["wall_s"] for d in first10),
            "flat_like": {kind: _flat(later, kind) for kind in (False, True)},
            "stage_cpu_s": {s: statistics.mean(v) for s, v in by_stage.items()},
            "mib_per_day": {k_: v / 2**20 / len(days) for k_, v in res["bytes_per_folder"].items()},
            "peak_rss_mib": res["peak_rss_mib"], "statuses": _statuses(days),
            "rss_inputs_mib": res.get("rss_before_batches_mib", float("nan")),
            "rss_after_day_max_mib": max((d.get("rss_mib", float("nan")) for d in days), default=float("nan")),
            "rss_worker_mib": res.get("peak_rss_worker_mib", float("nan"))}


def _flat(days, burn: bool):
    """(last-10 / first-10 CPU of the days that planned a burn, or of those that did not; n days): the
    warehouse's age with the flight's mix taken out (a burn day also propagates its verification arc)."""
    like = [d for d in days if d.get("burn_planned") is burn]
    k = min(10, len(like) // 2)
    if k == 0:
        return float("nan"), len(like)
    return (statistics.mean(d["cpu_s"] for d in like[-k:]) / statistics.mean(d["cpu_s"] for d in like[:k]),
            len(like))


def _statuses(days) -> dict:
    out: dict = {}
    for d in days:
        for f in d["stages"].values():
            out[f["status"]] = out.get(f["status"], 0) + 1
    return out


def show(name: str, s: dict) -> None:
    tot = sum(s["mib_per_day"].values())
    print(f"[{name}] {s['n']} daily batches: {s['total_wall_s']:.1f} s wall; per day median {s['median_wall_s']:.2f} s "
          f"wall / {s['median_cpu_s']:.2f} s CPU (first {s['first_wall_s']:.2f}, max {s['max_wall_s']:.2f}); "
          f"last-10 / first-10 days: CPU {s['flat_cpu']:.2f}x, wall {s['flat_wall']:.2f}x; statuses {s['statuses']}")
    (fn, nn), (fb, nb) = s["flat_like"][False], s["flat_like"][True]
    print(f"[{name}] like days, last-10 / first-10 CPU: {fn:.2f}x over the {nn} days planning no burn, {fb:.2f}x "
          f"over the {nb} planning one (the flight's mix taken out)")
    print(f"[{name}] per-day stage CPU (s): " + ", ".join(
        f"{k} {v:.2f}" for k, v in sorted(s["stage_cpu_s"].items(), key=lambda kv: -kv[1])))
    print(f"[{name}] stored {tot:.2f} MiB/day (" + ", ".join(
        f"{k} {v:.2f}" for k, v in sorted(s["mib_per_day"].items(), key=lambda kv: -kv[1])[:8]) +
          f"); peak RSS {s['peak_rss_mib']:.0f} MiB (inputs generated and ingested: {s['rss_inputs_mib']:.0f}; "
          f"largest resident set after a day {s['rss_after_day_max_mib']:.0f}; largest stage worker "
          f"{s['rss_worker_mib']:.0f}, its pages shared with the batch process until written); a year at this rate: "
          f"{s['total_wall_s'] / s['n'] * 365 / 60:.1f} min, {tot * 365 / 1024:.2f} GiB")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--days", type=int, default=30)
    ap.add_argument("--baseline", default="none", help="commit to compare with (e.g. 3a7f784); 'none' = no comparison")
    ap.add_argument("--baseline-days", type=int, default=0, help="days for the baseline (default: --days)")
    ap.add_argument("--keep", metavar="DIR", help="keep this tree's warehouse in DIR (default: removed)")
    a = ap.parse_args()
    from bench_batch import baseline_tree, run_worker
    from bench_campaign import machine

    print(f"machine: {machine()}")
    new = summary(run_worker(ROOT, a.days, keep=a.keep))
    show("this tree", new)
    if a.baseline != "none":
        old = summary(run_worker(baseline_tree(a.baseline), a.baseline_days or a.days))
        show(a.baseline, old)
        tn, to = sum(new["mib_per_day"].values()), sum(old["mib_per_day"].values())
        print(f"ratios this tree / {a.baseline}: median day CPU {new['median_cpu_s'] / old['median_cpu_s']:.2f}x, "
              f"wall {new['median_wall_s'] / old['median_wall_s']:.2f}x; MiB/day {tn / to:.2f}x; peak RSS "
              f"{new['peak_rss_mib'] / old['peak_rss_mib']:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
