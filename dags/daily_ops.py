"""rgtops daily operations DAG: one task per stage, mapped over the mission's satellites.

Only wiring: every task calls :func:`pipeline.orchestration.stage_task`, the same code path as
``rgtops run``. Daily schedule with catch-up (backfills), retries (safe: stages are idempotent), and
dynamic task mapping over satellites. Configure with the environment variables ``RGTOPS_WAREHOUSE``
and ``RGTOPS_MISSION`` (a mission TOML; default the built-in demo mission).

Order across days: ``max_active_runs=1``, so a catch-up runs the dates one after the other, oldest
first, as ``rgtops run --date D1 --through DN`` does (several stages read earlier days: attitude
regimes, predictions, coverage and report history). Should a date still run before an earlier one
(a cleared or manually triggered run), its stages that read a not-yet-final earlier day raise
``StageDeferred`` and are retried by Airflow instead of starting without that day
(:func:`pipeline.runner.pending_earlier_days`).
"""
from __future__ import annotations

import datetime as dt

from airflow.sdk import dag, task

from pipeline import runner

STAGES = runner.STAGES


@dag(
    dag_id="rgtops_daily",
    schedule="@daily",
    start_date=dt.datetime(2025, 10, 1, tzinfo=dt.timezone.utc),
    catchup=True,
    max_active_runs=1,   # dates in order: stages read earlier days (module docstring)
    default_args={"retries": 2, "retry_delay": dt.timedelta(minutes=5)},
    tags=["rgtops"],
    doc_md=__doc__,
)
def rgtops_daily():
    @task
    def satellites() -> list[str]:
        from pipeline import orchestration

        return orchestration.satellites()

    sats = satellites()
    previous = sats
    for name in STAGES:
        @task(task_id=name)
        def run_stage(satellite: str, stage: str = name, ds: str | None = None) -> dict:
            from pipeline import orchestration

            return orchestration.stage_task(stage, ds, satellite)

        mapped = run_stage.expand(satellite=sats)
        previous >> mapped
        previous = mapped


rgtops_daily()
