"""rgtops backfill DAG: a date range for every satellite of the mission, satellites in parallel, dates
in order within each satellite.

Only wiring: each mapped task calls :func:`pipeline.orchestration.backfill_task`, which runs
:func:`pipeline.runner.run_batch` (the same code path as ``rgtops run --date D1 --through D2``) over
the range for one satellite. Dates are not parallelised: several stages carry state from the previous
day (attitude regimes, coverage to date). The same earlier-day rule as ``rgtops_daily`` holds: a stage
whose earlier day is not final (a range starting after ``mission.start_date`` whose earlier days never
ran, or an earlier day left failed) is ``deferred`` and the task raises, so it is retried and then
fails naming the day, never silently starts from "no previous day". Retries are safe: stages already
done are skipped by their fingerprints and stage writes are atomic. Trigger with params, e.g.
``airflow dags trigger rgtops_backfill -c '{"start": "2025-10-01", "end": "2026-09-30"}'``.
Configure with ``RGTOPS_WAREHOUSE`` (for a constellation a path containing ``{satellite}``: one warehouse
per spacecraft) and ``RGTOPS_MISSION``.
"""
from __future__ import annotations

import datetime as dt

from airflow.sdk import Param, dag, task


@dag(
    dag_id="rgtops_backfill",
    schedule=None,
    start_date=dt.datetime(2025, 10, 1, tzinfo=dt.timezone.utc),
    catchup=False,
    max_active_runs=1,
    default_args={"retries": 2, "retry_delay": dt.timedelta(minutes=5)},
    params={"start": Param("2025-10-01", type="string", format="date", description="first UTC day"),
            "end": Param("2025-10-03", type="string", format="date", description="last UTC day (inclusive)")},
    tags=["rgtops"],
    doc_md=__doc__,
)
def rgtops_backfill():
    @task
    def satellites() -> list[str]:
        from pipeline import orchestration

        return orchestration.satellites()

    @task(task_id="backfill")
    def backfill(satellite: str, params: dict | None = None) -> dict:
        from pipeline import orchestration

        return orchestration.backfill_task(satellite, params["start"], params["end"])

    backfill.expand(satellite=satellites())


rgtops_backfill()
