"""Entry points the Airflow DAG calls — the same stage functions as the CLI, nothing else.

``stage_task(stage, date, satellite, warehouse, mission)`` runs one stage for one satellite and date
through :func:`pipeline.runner.run_stage` under the warehouse run lock (waiting for it, since Airflow
may schedule satellites in parallel), and raises when the stage failed so that Airflow retries it; a
retry is safe because stages are idempotent. It raises :class:`StageDeferred` when the stage was
``deferred`` (an earlier day it reads is not final yet, :func:`pipeline.runner.pending_earlier_days`):
the Airflow retry runs it once that day is done, so the warehouse ends the same whatever order the
dates' tasks ran in. ``satellites(mission)`` lists the spacecraft to map over.
"""
from __future__ import annotations

import os
import uuid

from pipeline import config as cfgmod
from pipeline import runner
from pipeline.warehouse import Warehouse


class StageDeferred(RuntimeError):
    """A stage waits for an earlier day (retry it later); the message names the day and the stage."""


def _mission(mission: str | None, sets: list[str] | None = None) -> dict:
    return cfgmod.load_mission(mission or os.environ.get("RGTOPS_MISSION") or None, sets)


def satellites(mission: str | None = None) -> list[str]:
    cfg = _mission(mission)
    return runner.mission_satellites(cfg)


def _warehouse(warehouse: str | None, satellite: str) -> Warehouse:
    """``RGTOPS_WAREHOUSE`` may hold ``{satellite}`` (one warehouse per spacecraft of a constellation)."""
    return Warehouse(runner.satellite_warehouse(warehouse or os.environ.get("RGTOPS_WAREHOUSE", "./warehouse"),
                                                satellite))


def backfill_task(satellite: str, start: str, end: str, warehouse: str | None = None,
                  mission: str | None = None, force: bool = False) -> dict:
    """The backfill DAG's task: every date of [start, end] in order for one satellite
    (:func:`pipeline.runner.run_batch`, waiting for the run lock). Raises when a stage failed so that
    Airflow retries; the retry skips the stages already done (fingerprints), so it is safe."""
    cfg = _mission(mission)
    cfg["mission"]["satellite"] = satellite
    wh = _warehouse(warehouse, satellite)
    outcomes = runner.run_batch(wh.root, runner.dates_between(start, end), cfg, force=force, lock_wait_s=3600.0)
    counts: dict[str, int] = {}
    for o in outcomes:
        counts[o.status] = counts.get(o.status, 0) + 1
    failed = [f"{o.date} {o.stage}: {o.message}" for o in outcomes if o.status == "failed"]
    if failed:
        raise RuntimeError(f"backfill of {satellite} {start}..{end}: {len(failed)} stage(s) failed; first: {failed[0]}")
    deferred = [f"{o.date} {o.stage}: {o.message}" for o in outcomes if o.status == "deferred"]
    if deferred:
        raise StageDeferred(f"backfill of {satellite} {start}..{end}: {len(deferred)} stage(s) deferred; "
                            f"first: {deferred[0]}")
    return {"satellite": satellite, "start": start, "end": end, "dates": len(runner.dates_between(start, end)),
            "statuses": counts}


def stage_task(stage: str, date: str, satellite: str, warehouse: str | None = None,
               mission: str | None = None, run_id: str | None = None) -> dict:
    cfg = _mission(mission)
    cfg["mission"]["satellite"] = satellite
    wh = _warehouse(warehouse, satellite)
    wh.auto_refresh = False  # one catalog rebuild after the stage
    mod = {m.NAME: m for m in runner.available_stages()}[stage]
    with runner.run_lock(wh, wait_s=3600.0):
        out = runner.run_stage(wh, mod, date, cfg, satellite, run_id or uuid.uuid4().hex[:12])
        wh.refresh_catalog()
    if out.status == "failed":
        raise RuntimeError(f"stage {stage} failed for {satellite} on {date}: {out.message}")
    if out.status == "deferred":
        raise StageDeferred(f"stage {stage} deferred for {satellite} on {date}: {out.message}")
    return {"stage": out.stage, "date": out.date, "status": out.status, "message": out.message}
