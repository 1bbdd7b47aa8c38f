"""Benchmark of the TMLA closed-loop simulation (issue 7).

1. Numerical fidelity, one full coverage cycle (3579 orbits, ~229 days) of Table 5 run 8
   (examples/tmla_run8.toml): 8x8 EGM2008 gravity, NRLMSISE-00 drag from the observed 1999-2000 flux,
   Sun/Moon, orbit-to-orbit with the control law and Hohmann burn pairs. Goal: < 60 s.
   Baseline in the same process: the PC-model run of the same case (ratio printed).
2. 100-run PC-model Monte Carlo over noise seeds on 2 processes. Goal: < 60 s on 2 cores.
   Baseline in the same process: 10 runs serially (per-run time and the parallel speed-up printed).

Usage: .venv/bin/python bench/bench_control.py [--orbits N] [--drag nrlmsise00|harris_priester]
       [--gains comp|const] [--uncorrected] [--set section.key=value ...] [--skip-numerical]
       [--runs 100] [--workers 2]
--uncorrected: the numerical run without the Hohmann-lag compensation and the tesseral node signature
(ops/tmla_sim.py docstring), i.e. the law as it was. Run 9 (frozen): --set orbit.eccentricity=0.001398.

Measured (2 cores, 2026-12-12): numerical run 8, NRLMSISE-00, computed gains, full cycle 3579 orbits
in ~33 s (was 247-493 s before the propagator's tabulated MSIS ratio), coverage 98.95 % (seed 0;
uncorrected law ~69-76 %); run 9 frozen 99.54 %.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--orbits", type=int, default=0, help="numerical run length (0 = full cycle)")
    ap.add_argument("--drag", default="nrlmsise00")
    ap.add_argument("--gains", default="comp", choices=("comp", "const"))
    ap.add_argument("--skip-numerical", action="store_true")
    ap.add_argument("--uncorrected", action="store_true", help="numerical run with the law as it was")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="mission config override")
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()

    from ops import montecarlo as mc
    from ops import tmla_sim
    from pipeline.cli import cmd_simulate as cs
    from pipeline.config import load_mission

    sets = [f"force_model.drag_model={a.drag}"] + list(a.sets)
    if a.gains == "const":
        sets.append("control.computed_gains=false")
    if a.orbits:
        sets += [f"control.n_orbits={a.orbits}", f"coverage.n_crossings={2 * a.orbits - 1}"]
    cfg = load_mission(ROOT / "examples" / "tmla_run8.toml", sets)
    t = time.perf_counter()
    series = cs.space_weather_series(cfg)
    flux = cs.flux_history(cfg, series=series)
    print(f"flux history load (CSSI, packaged): {time.perf_counter() - t:.2f} s; cpu count {os.cpu_count()}")

    t = time.perf_counter()
    pc = cs.run_config(cfg)
    t_pc = time.perf_counter() - t
    s = pc.summary()
    print(f"PC model run 8: {t_pc:.3f} s, coverage {s['coverage_percent']:.3f} %, dV {s['dv_total_mps']:.2f} m/s, "
          f"{s['n_maneuvers']} maneuvers")

    if not a.skip_numerical:
        from ops import propagator  # noqa: F401  (numba cache load outside the timing)
        extra = ["control.lag_compensation=false", "control.signature_days=0"] if a.uncorrected else []
        cfg_n = load_mission(ROOT / "examples" / "tmla_run8.toml", sets + ["control.fidelity=numerical"] + extra)
        t = time.perf_counter()
        num = cs.run_config(cfg_n)
        t_num = time.perf_counter() - t
        s = num.summary()
        law = "uncorrected law" if a.uncorrected else "lag-compensated, node signature removed"
        print(f"numerical ({a.drag}, 8x8, Sun/Moon, {a.gains} gains, {law}) {s['n_orbits']} orbits "
              f"({s['duration_days']:.1f} days): {t_num:.1f} s (goal < 60 s; {t_num / t_pc:.0f}x the PC model), "
              f"{t_num / s['n_orbits'] * 1e3:.1f} ms/orbit; coverage {s['coverage_percent']:.3f} %, "
              f"dV {s['dv_total_mps']:.2f} m/s, {s['n_maneuvers']} maneuvers, error {s['error_min_m']:.0f}.."
              f"{s['error_max_m']:.0f} m")

    p = cs.sim_params(cfg)
    t = time.perf_counter()
    mc.run_members(p, flux, [mc.Member(seed=k) for k in range(10)], workers=1)
    t_serial = (time.perf_counter() - t) / 10
    t = time.perf_counter()
    rows = mc.run_members(p, flux, [mc.Member(seed=k) for k in range(a.runs)], workers=a.workers)
    t_mc = time.perf_counter() - t
    summ = mc.summarize(rows)
    c = summ["coverage_percent"]
    d = summ["dv_total_mps"]
    print(f"Monte Carlo {a.runs} PC runs on {a.workers} processes: {t_mc:.1f} s (goal < 60 s); serial "
          f"{t_serial:.3f} s/run, speed-up {t_serial * a.runs / t_mc:.2f}x; coverage mean {c['mean']:.3f} % "
          f"[{c['min']:.3f}, {c['max']:.3f}], > 99 % in {summ['fraction_above_99_percent'] * 100:.0f} % of runs; "
          f"dV mean {d['mean']:.2f} m/s [{d['min']:.2f}, {d['max']:.2f}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
