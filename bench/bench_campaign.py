"""Benchmark of campaigns on Dask (issue 10): members per second and the 1 -> 2 worker speed-up.

1. Speed-up (baseline in the same process): the first ``--speedup-members`` members of the PC-model
   campaign run serially in this process (``--workers 0``), on a LocalCluster of 1 worker and of 2
   workers (wall time including the cluster start); ratios printed, and the three runs' campaign_results
   parts compared byte for byte.
2. A ``--members`` (1 000) member PC-model campaign (TMLA Table 5 run 8, examples/tmla_run8.toml, one
   full 3579-orbit cycle per member; random noise sigma, flux scale and area x 2 seeds) on a LocalCluster
   of ``--workers`` processes: members per second.
3. A ``--numerical-members`` (50) member numerical-fidelity campaign (ops.propagator: 8x8 EGM2008,
   NRLMSISE-00, Sun/Moon) of ``--numerical-orbits`` orbits each (default 200, ~13 days: a full cycle is
   ~90 s per member on this machine, 50 of them ~40 min on 2 cores), members per second and s/orbit.

Usage: .venv/bin/python bench/bench_campaign.py [--members 1000] [--numerical-members 50]
       [--numerical-orbits 200] [--speedup-members 60] [--workers 2] [--keep DIR]
"""
from __future__ import annotations

import argparse
import os
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def machine() -> str:
    model = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    return f"{os.cpu_count()} CPUs ({model}), {mem:.1f} GiB RAM, load average {os.getloadavg()[0]:.2f}"


def pc_spec(folder: Path, n_members: int) -> Path:
    n_draws = max(1, (n_members + 1) // 2)
    p = folder / "pc.toml"
    p.write_text(f"""[campaign]
id = "bench-pc"
mission = "{ROOT / 'examples' / 'tmla_run8.toml'}"
fidelity = "pc"
seeds = [0, 1]
[random]
n = {n_draws}
seed = 2026
"control.noise_sigma_m" = {{uniform = [20.0, 40.0]}}
"control.flux_scale" = {{normal = [1.0, 0.1]}}
"spacecraft.area_m2" = {{uniform = [0.9, 1.1]}}
""")
    return p


def num_spec(folder: Path, n_members: int, n_orbits: int) -> Path:
    p = folder / "num.toml"
    p.write_text(f"""[campaign]
id = "bench-num"
mission = "{ROOT / 'examples' / 'tmla_run8.toml'}"
fidelity = "numerical"
n_seeds = {n_members}
first_seed = 0
set = ["control.n_orbits={n_orbits}"]
""")
    return p


def run(spec, wh: Path, workers: int, n: int | None = None):
    from pipeline import campaign

    if n is not None:
        spec.members = spec.members[:n]
    shutil.rmtree(wh, ignore_errors=True)
    t = time.perf_counter()
    out = campaign.run_campaign(spec, wh, workers=workers, page=True)
    wall = time.perf_counter() - t
    assert out.failed == 0, f"{out.failed} members failed"
    return out, wall


def parts(wh: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted((wh / "campaign_results").glob("*.parquet"))}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--members", type=int, default=1000)
    ap.add_argument("--numerical-members", type=int, default=50)
    ap.add_argument("--numerical-orbits", type=int, default=200)
    ap.add_argument("--speedup-members", type=int, default=60)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--keep", metavar="DIR", help="keep the warehouses here (default: a temp folder, removed)")
    a = ap.parse_args()

    from pipeline import campaign
    from pipeline.warehouse import Warehouse

    print(f"machine: {machine()}")
    tmp = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="bench-campaign-"))
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        spec_path = pc_spec(tmp, max(a.members, a.speedup_members))
        if a.speedup_members:
            n = a.speedup_members
            o0, w0 = run(campaign.load_spec(spec_path), tmp / "serial", 0, n)
            o1, w1 = run(campaign.load_spec(spec_path), tmp / "w1", 1, n)
            o2, w2 = run(campaign.load_spec(spec_path), tmp / "w2", 2, n)
            same = parts(tmp / "serial") == parts(tmp / "w1") == parts(tmp / "w2")
            print(f"speed-up, {n} PC members (full cycle): serial in-process {w0:.1f} s ({n / w0:.2f} members/s); "
                  f"LocalCluster 1 worker {w1:.1f} s ({n / w1:.2f}/s); 2 workers {w2:.1f} s ({n / w2:.2f}/s); "
                  f"speed-up 1 -> 2 workers {w1 / w2:.2f}x, serial -> 2 workers {w0 / w2:.2f}x; "
                  f"campaign_results bytes identical across the three: {same}")
        if a.members:
            spec = campaign.load_spec(spec_path)
            out, wall = run(spec, tmp / "pc", a.workers, a.members)
            rows = campaign.read_results(Warehouse(tmp / "pc"), "bench-pc").to_pylist()
            s = campaign.summarize(rows)
            t = Warehouse(tmp / "pc").read("campaign_timings").column("wall_s").to_pylist()
            c, d = s["coverage_percent"], s["dv_total_mps"]
            print(f"PC campaign: {out.members} members (full 3579-orbit cycles) on LocalCluster({a.workers}): "
                  f"{wall:.1f} s, {out.members / wall:.2f} members/s; per member on its worker "
                  f"{sum(t) / len(t):.3f} s mean; coverage mean {c['mean']:.3f} % [{c['min']:.3f}, {c['max']:.3f}], "
                  f"> 99 % in {100 * s['fraction_above_99_percent']:.1f} %; dV mean {d['mean']:.2f} m/s "
                  f"[{d['min']:.2f}, {d['max']:.2f}]; page {out.page}")
        if a.numerical_members:
            spec = campaign.load_spec(num_spec(tmp, a.numerical_members, a.numerical_orbits))
            out, wall = run(spec, tmp / "num", a.workers)
            t = Warehouse(tmp / "num").read("campaign_timings").column("wall_s").to_pylist()
            per = sum(t) / len(t)
            print(f"numerical campaign: {out.members} members x {a.numerical_orbits} orbits (8x8, NRLMSISE-00, "
                  f"Sun/Moon) on LocalCluster({a.workers}): {wall:.1f} s, {out.members / wall:.3f} members/s; "
                  f"per member {per:.2f} s ({per / a.numerical_orbits * 1e3:.1f} ms/orbit; a full cycle would be "
                  f"~{per / a.numerical_orbits * 3579:.0f} s)")
        ru = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        rc = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        print(f"peak RSS: client {ru:.0f} MiB, largest worker {rc:.0f} MiB")
    finally:
        if not a.keep:
            shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
