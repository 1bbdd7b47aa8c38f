"""Monte Carlo of the TMLA closed-loop simulation: many independent runs over noise seeds and flux
histories, and the distribution of coverage and ΔV.

A member is (seed, flux_scale, flux_shift_days): the GPS-noise seed, a factor on the whole flux history
(a more or less active Sun) and a shift of the history in days (another phase of the solar cycle: the
run on day d reads the flux of day d + shift). :func:`run_member` is a pure function of
(params, flux arrays, member) — no shared state — so members fan out over processes
(:func:`run_members`, ``concurrent.futures``) or a Dask cluster (submit ``run_member``) unchanged.
"""
from __future__ import annotations

import dataclasses
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from ops.tmla_sim import FluxHistory, SimParams, simulate_pc


@dataclass(frozen=True)
class Member:
    seed: int
    flux_scale: float = 1.0
    flux_shift_days: int = 0


def run_member(params: SimParams, flux_day: np.ndarray, flux_sfu: np.ndarray, member: Member) -> dict:
    """One PC-model run (``ops.tmla_sim.simulate_pc``) for a member → its summary row (plain floats)."""
    p = dataclasses.replace(params, flux_scale=params.flux_scale * member.flux_scale)
    flux = FluxHistory(np.asarray(flux_day) - member.flux_shift_days, flux_sfu)
    res = simulate_pc(p, flux, seed=member.seed)
    s = res.summary()
    row = {"seed": member.seed, "flux_scale": member.flux_scale, "flux_shift_days": member.flux_shift_days}
    for k in ("coverage_percent", "dv_total_mps", "fuel_kg", "maneuver_orbit_fraction", "n_maneuvers",
              "n_gaps", "gap_max_km", "max_abs_error_m", "error_std_m", "n_crossings"):
        row[k] = s[k]
    return row


def _star(args):
    return run_member(*args)


def run_members(params: SimParams, flux: FluxHistory, members: list[Member], workers: int = 1) -> list[dict]:
    """All members, in order; ``workers`` > 1 runs them in that many processes."""
    jobs = [(params, flux.day, flux.f, m) for m in members]
    if workers <= 1:
        return [_star(j) for j in jobs]
    with ProcessPoolExecutor(max_workers=workers) as ex:
        return list(ex.map(_star, jobs, chunksize=max(1, len(jobs) // (4 * workers))))


def summarize(rows: list[dict], keys=("coverage_percent", "dv_total_mps", "fuel_kg",
                                      "maneuver_orbit_fraction")) -> dict:
    """Distribution per key: n, mean, std, min, p05, p50, p95, max; plus the fraction of runs above
    99 % equator coverage."""
    out: dict = {"n_runs": len(rows)}
    for k in keys:
        v = np.array([r[k] for r in rows], dtype=float)
        out[k] = {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else 0.0,
                  "min": float(v.min()), "p05": float(np.percentile(v, 5)), "p50": float(np.median(v)),
                  "p95": float(np.percentile(v, 95)), "max": float(v.max())}
    cov = np.array([r["coverage_percent"] for r in rows], dtype=float)
    out["fraction_above_99_percent"] = float(np.mean(cov > 99.0)) if cov.size else math.nan
    return out
