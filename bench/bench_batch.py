"""Benchmark of the daily batch (issues 8 and 15): seconds per stage, MiB stored per table per day,
peak RSS and the profile's top lines — this tree against a baseline commit, on the same machine in the
same run.

Each implementation runs in its own process (``bench/batch_worker.py``): the demo inputs for ``--days``
days are generated and ingested, then ``pipeline.runner.run_batch`` runs date by date. The baseline is a
``git worktree`` of ``--baseline`` (default 3a7f784, the commit before issue 15) made under the system
temp folder if absent. The day figures are medians over the days after the first (the first pays
numba/import warm-up); CPU seconds (the process's own, ``time.process_time``) are printed next to wall
seconds because the machine is shared: the ratio of CPU times is the comparison that other jobs
disturb least. Goal (issue 15): ≤ 3 s per day, ≤ 10 MiB stored per day, ≤ 1 GiB peak RSS.

    .venv/bin/python bench/bench_batch.py [--days 3] [--baseline REV | --baseline none]
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GOAL_S, GOAL_MIB, GOAL_RSS_MIB = 3.0, 10.0, 1024.0
BASELINE = "3a7f784"


def baseline_tree(rev: str) -> Path:
    """A detached ``git worktree`` of ``rev`` (made once, reused)."""
    full = subprocess.run(["git", "-C", str(ROOT), "rev-parse", rev], check=True, capture_output=True,
                          text=True).stdout.strip()
    path = Path(tempfile.gettempdir()) / f"rgtops-base-{full[:12]}"
    if not (path / "pipeline").is_dir():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(path), full], check=True,
                       capture_output=True)
    return path


def run_worker(src: Path, days: int, profile_day: int = -1, keep: str | None = None) -> dict:
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as fh:
        out = Path(fh.name)
    cmd = [sys.executable, str(ROOT / "bench" / "batch_worker.py"), str(src), str(days), str(out)]
    if profile_day >= 0:
        cmd += ["--profile-day", str(profile_day)]
    if keep:
        cmd += ["--keep", str(keep)]
    subprocess.run(cmd, check=True)
    res = json.loads(out.read_text())
    out.unlink()
    return res


def day_figures(res: dict) -> dict:
    """Medians over the days after the first (all days when only one ran)."""
    days = res["per_day"][1:] or res["per_day"]
    stages = sorted({s for d in days for s in d["stages"]}, key=lambda s: list(days[0]["stages"]).index(s)
                    if s in days[0]["stages"] else 99)
    per_stage = {s: {k: statistics.median(d["stages"][s][k] for d in days if s in d["stages"])
                     for k in ("wall_s", "cpu_s")} for s in stages}
    n = res["days"]
    return {"wall_s": statistics.median(d["wall_s"] for d in days),
            "cpu_s": statistics.median(d["cpu_s"] for d in days), "stages": per_stage,
            "mib_per_day": {k: v / 2**20 / n for k, v in res["bytes_per_folder"].items()},
            "peak_rss_mib": res["peak_rss_mib"], "n_days": len(days)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--days", type=int, default=3)
    ap.add_argument("--baseline", default=BASELINE, help="commit to compare with ('none': no comparison)")
    a = ap.parse_args()
    from bench_campaign import machine
    print(f"machine: {machine()}")
    new_raw = run_worker(ROOT, a.days, profile_day=a.days - 1)
    new = day_figures(new_raw)
    old = None
    if a.baseline != "none":
        old = day_figures(run_worker(baseline_tree(a.baseline), a.days))

    def ratio(x, y):
        return f"{x / y:6.2f}x" if y else "     -"

    print(f"\nday batch, median of {new['n_days']} day(s) after the first of {a.days}:")
    print(f"  {'stage':<17} {'wall s':>8} {'CPU s':>8}" + (f" | {'base wall':>9} {'base CPU':>9} {'CPU ratio':>9}" if old else ""))
    for s, f in new["stages"].items():
        line = f"  {s:<17} {f['wall_s']:8.2f} {f['cpu_s']:8.2f}"
        if old and s in old["stages"]:
            o = old["stages"][s]
            line += f" | {o['wall_s']:9.2f} {o['cpu_s']:9.2f} {ratio(f['cpu_s'], o['cpu_s']):>9}"
        print(line)
    line = f"  {'day total':<17} {new['wall_s']:8.2f} {new['cpu_s']:8.2f}"
    if old:
        line += f" | {old['wall_s']:9.2f} {old['cpu_s']:9.2f} {ratio(new['cpu_s'], old['cpu_s']):>9}"
    print(line + f"   (goal {GOAL_S:g} s: CPU {new['cpu_s'] / GOAL_S:.2f}x the goal)")
    print(f"\nMiB stored per day by top-level folder (warehouse tables, products, release; hard links once):")
    keys = sorted(set(new["mib_per_day"]) | set(old["mib_per_day"] if old else ()),
                  key=lambda k: -(old or new)["mib_per_day"].get(k, 0))
    for k in keys:
        n = new["mib_per_day"].get(k, 0.0)
        line = f"  {k:<22} {n:8.3f}"
        if old:
            o = old["mib_per_day"].get(k, 0.0)
            line += f" | base {o:8.3f} {ratio(n, o):>8}"
        print(line)
    tn = sum(new["mib_per_day"].values())
    line = f"  {'total':<22} {tn:8.3f}"
    if old:
        to = sum(old["mib_per_day"].values())
        line += f" | base {to:8.3f} {ratio(tn, to):>8}"
    print(line + f"   (goal {GOAL_MIB:g} MiB/day: {tn / GOAL_MIB:.2f}x)")
    line = f"\npeak RSS {new['peak_rss_mib']:.0f} MiB (goal {GOAL_RSS_MIB:.0f})"
    if old:
        line += f"; base {old['peak_rss_mib']:.0f} MiB ({ratio(new['peak_rss_mib'], old['peak_rss_mib']).strip()})"
    print(line)
    print(f"\ncProfile of the last day ({new_raw['per_day'][-1]['date']}, this tree; profiling slows it), top by "
          f"internal time:\n{new_raw.get('profile', '')}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "bench"))
    sys.exit(main())
