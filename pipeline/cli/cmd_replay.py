"""``rgtops replay --mission FILE [--warehouse DIR]`` — a real mission's files (named in its config's
``[replay]`` section), and the daily batch over every day they allow (``pipeline/replay.py``)."""
from __future__ import annotations

from pipeline import config as cfgmod
from pipeline import replay as rp
from pipeline import runner
from pipeline.cli import UserError
from pipeline.cli.output import add_format_option, emit_rows, resolve_format

COLUMNS = ["date", "fit_rms_radial_m", "fit_rms_along_m", "fit_rms_cross_m", "drag_scale", "cr",
           "pred_max_abs_along_m", "pred_along_at_end_m", "pred_max_3d_m", "gte_min_m", "gte_max_m", "maneuver_note", "released",
           "fit_along_accel_nmps2"]


def register(sub, common) -> None:
    p = sub.add_parser("replay", parents=[common], help="ingest a real mission's files and run the daily batch over them")
    p.add_argument("--force", action="store_true", help="re-run stages even when inputs are unchanged")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    cfgmod.add_mission_options(p)
    add_format_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    if not args.mission:
        raise UserError("--mission: a mission file with a [replay] section is required (e.g. pipeline/missions/sentinel3a.toml)")
    try:
        cfg = cfgmod.load_mission(args.mission, args.sets)
        _outs, dates, outcomes = rp.replay(args.mission, args.warehouse, cfg, force=args.force,
                                           progress=None if args.quiet else runner.print_progress)
    except runner.RunLockedError as exc:
        raise UserError(str(exc)) from None
    except (ValueError, OSError) as exc:
        raise UserError(str(exc)) from None
    rows = rp.summary(args.warehouse, dates, cfg["mission"]["satellite"])
    fmt = resolve_format(args.format)

    def cell(v):
        return round(v, 3) if isinstance(v, float) else ("" if v is None else v)

    emit_rows(COLUMNS, [[cell(r.get(c)) for c in COLUMNS] for r in rows], fmt)
    return runner.exit_status(outcomes)
