"""``rgtops run --date YYYY-MM-DD [--through YYYY-MM-DD] [--stage NAME ...] [--force] [--quiet]
[--jobs N] [--stage-jobs N] [--create] [--mission FILE] [--set k=v] [--format table|csv|json]`` — the daily batch.

``--warehouse`` must be an existing warehouse (made by ``rgtops ingest``/``rgtops demo``) unless
``--create`` is given: a typo'd folder is an error, not a batch of ``no_input`` stages. ``--stage``
names must be stages of :data:`pipeline.runner.STAGES`; ``--date``/``--through`` errors name the flag.
"""
from __future__ import annotations

from pipeline import config as cfgmod
from pipeline import runner
from pipeline.warehouse import CorruptPartitionError
from pipeline.cli import UserError, require_warehouse
from pipeline.cli.output import add_format_option, emit_rows, resolve_format


def register(sub, common) -> None:
    p = sub.add_parser("run", parents=[common], help="run the daily batch for a date or a range")
    p.add_argument("--date", required=True, help="first UTC day (YYYY-MM-DD)")
    p.add_argument("--through", help="last UTC day (inclusive)")
    p.add_argument("--force", action="store_true", help="re-run stages even when inputs are unchanged")
    p.add_argument("--stage", action="append", dest="stages", metavar="NAME",
                   help=f"run only this stage (repeatable): {', '.join(runner.STAGES)}")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="satellites of a constellation run in parallel on N processes (dates stay in order "
                        "within each satellite; --warehouse must contain {satellite})")
    p.add_argument("--stage-jobs", type=int, default=None, metavar="N",
                   help="processes for one date's stages: independent stages (maneuver_plan beside the "
                        "pointing chain) overlap, with the serial run's results (default: "
                        "RGTOPS_STAGE_JOBS, else 2 on a machine with 2+ cores; 1 = one stage at a time)")
    p.add_argument("--create", action="store_true", help="make the --warehouse folder if it is not a "
                   "warehouse yet (otherwise that is an error)")
    cfgmod.add_mission_options(p)
    add_format_option(p)
    p.set_defaults(func=run)


def _day(text: str | None, flag: str) -> None:
    import datetime as dt

    if text is None:
        return
    try:
        dt.date.fromisoformat(text)
    except ValueError as exc:
        raise UserError(f"{flag} {text!r}: {exc} (expected YYYY-MM-DD)") from None


def run(args) -> int:
    _day(args.date, "--date")
    _day(args.through, "--through")
    try:
        cfg = cfgmod.load_mission(args.mission, args.sets)
        dates = runner.dates_between(args.date, args.through)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if args.stages:
        known = [m.NAME for m in runner.available_stages()]
        bad = [s for s in args.stages if s not in known]
        if bad:
            raise UserError(f"--stage {bad[0]}: unknown stage; stages: {', '.join(known)}")
    if args.jobs < 1:
        raise UserError(f"--jobs {args.jobs}: expected a positive number of processes")
    if args.stage_jobs is not None and args.stage_jobs < 1:
        raise UserError(f"--stage-jobs {args.stage_jobs}: expected a positive number of processes")
    sats = runner.mission_satellites(cfg)
    if args.jobs > 1 and len(sats) == 1 and "{satellite}" not in str(args.warehouse):
        raise UserError(f"--jobs {args.jobs}: runs the satellites of a constellation in parallel; this mission "
                        "has one (mission.satellites) and dates run in order")
    if len(sats) > 1 and "{satellite}" not in str(args.warehouse):
        raise UserError(f"--warehouse {args.warehouse}: a constellation ({', '.join(sats)}) needs one warehouse per "
                        "satellite: put {satellite} in the path, e.g. --warehouse 'wh-{satellite}'")
    if not args.create:
        import argparse

        for s in sats if "{satellite}" in str(args.warehouse) else [None]:
            one = argparse.Namespace(warehouse=str(runner.satellite_warehouse(args.warehouse, s)) if s else args.warehouse)
            require_warehouse(one, "run (give --create to start a new one)")
    try:
        if len(sats) > 1 or "{satellite}" in str(args.warehouse):
            by_sat = runner.run_backfill(args.warehouse, dates, cfg, jobs=args.jobs, force=args.force,
                                         stages=args.stages, progress=None if args.quiet else runner.print_progress,
                                         stage_jobs=args.stage_jobs)
            outcomes = [o for s in sats for o in by_sat[s]]
        else:
            outcomes = runner.run_batch(args.warehouse, dates, cfg, force=args.force, stages=args.stages,
                                        progress=None if args.quiet else runner.print_progress,
                                        stage_jobs=args.stage_jobs)
    except runner.RunLockedError as exc:
        raise UserError(str(exc)) from None
    except ValueError as exc:
        raise UserError(str(exc)) from None
    except CorruptPartitionError as exc:  # e.g. the runs table itself: say which file, no traceback
        raise UserError(f"batch stopped: {exc}; restore the file or delete it and re-run") from None
    except OSError as exc:  # disk full, read-only warehouse ...: writes are atomic, nothing half-written stays
        raise UserError(f"batch stopped: cannot write the warehouse: {exc.strerror or exc}"
                        f"{f' ({exc.filename})' if exc.filename else ''}; completed stages are kept, "
                        "run again once fixed") from None
    if args.format:
        emit_rows(["date", "stage", "status", "reason", "message", "duration_s"],
                  [[o.date, o.stage, o.status, o.reason, o.message, round(o.duration_s, 3)] for o in outcomes],
                  resolve_format(args.format))
    return runner.exit_status(outcomes)
