"""What a stage is: a pure function of (date, mission config, warehouse) that writes its output atomically.

Each module in ``pipeline/stages/`` defines

- ``NAME`` (the stage name in the ``runs`` table), ``INPUTS`` (tables it reads) and ``OUTPUTS``
  (tables it writes);
- ``run(ctx: StageContext) -> StageResult``.
- optionally ``WHOLE_DAY = True`` when it reads what every earlier stage of its date made beyond its
  ``INPUTS`` (product files, ``runs`` records: ``products``, ``report``): the runner then never overlaps
  it with another stage (``pipeline.runner._run_date``).

A stage reads only through ``ctx.warehouse`` and ``ctx.config``, writes only through
``ctx.warehouse.write`` (one partition per output table for ``ctx.date``), and returns a result whose
``status`` is ``ok``, ``partial`` (some products made, ``message`` says what is missing), ``no_input``
(nothing to do for this date, with the reason) or ``failed``. It never prints. The CLI, the runner and
the Airflow DAG all call ``run`` the same way.

Day convention: the products of date D cover [D 00:00, D+1 00:00) UTC and use GPS data before D 00:00.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from pipeline.warehouse import Warehouse


@dataclass
class StageContext:
    date: str                      # UTC day, YYYY-MM-DD
    config: dict                   # validated mission config (pipeline.config.load_mission)
    warehouse: Warehouse
    satellite: str                 # the spacecraft id in ephemeris.object_id


@dataclass
class StageResult:
    status: str                    # ok | partial | no_input | failed (the runner adds deferred)
    rows: int = 0
    message: str = ""
    warnings: list[str] = field(default_factory=list)
    outputs: list[str] = field(default_factory=list)   # paths written
