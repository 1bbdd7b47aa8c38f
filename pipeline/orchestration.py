"""Entry points the Airflow DAG calls — the same stage functions as the CLI, nothing else.

``stage_task(stage, date, satellite, warehouse, mission)`` runs one stage for one satellite and date
through :func:`pipeline.runner.run_stage` under the warehouse run lock (waiting for it, since Airflow
may schedule satellites in parallel), and raises when the stage failed so that Airflow retries it; a
retry is safe because stages are idempotent. ``satellites(mission)`` lists the spacecraft to map over.
"""
from __future__ import annotations

import os
import uuid

from pipeline import config as cfgmod
from pipeline import runner
from pipeline.warehouse import Warehouse


def _mission(mission: str | None, sets: list[str] | None = None) -> dict:
    return cfgmod.load_mission(mission or os.environ.get("RGTOPS_MISSION") or None, sets)


def satellites(mission: str | None = None) -> list[str]:
    cfg = _mission(mission)
    return list(cfg["mission"].get("satellites") or []) or [cfg["mission"]["satellite"]]


def stage_task(stage: str, date: str, satellite: str, warehouse: str | None = None,
               mission: str | None = None, run_id: str | None = None) -> dict:
    cfg = _mission(mission)
    cfg["mission"]["satellite"] = satellite
    wh = Warehouse(warehouse or os.environ.get("RGTOPS_WAREHOUSE", "./warehouse"))
    mod = {m.NAME: m for m in runner.available_stages()}[stage]
    with runner.run_lock(wh, wait_s=3600.0):
        out = runner.run_stage(wh, mod, date, cfg, satellite, run_id or uuid.uuid4().hex[:12])
        wh.refresh_catalog()
    if out.status == "failed":
        raise RuntimeError(f"stage {stage} failed for {satellite} on {date}: {out.message}")
    return {"stage": out.stage, "date": out.date, "status": out.status, "message": out.message}
