"""``rgtops demo`` — build the demo mission's inputs in the real formats, ingest them, run its days."""
from __future__ import annotations

from pipeline import config as cfgmod
from pipeline.cli import UserError


def register(sub, common) -> None:
    p = sub.add_parser("demo", parents=[common], help="run the built-in demo mission end to end")
    p.add_argument("--days", type=int, help="number of daily batches (default mission.days)")
    p.add_argument("--ingest-only", action="store_true",
                   help="write and ingest the inputs of --days days, run no batch (then: rgtops run --date D)")
    cfgmod.add_mission_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from pipeline.demo import run_demo

    sets = list(args.sets)
    from pathlib import Path

    if Path(args.warehouse).exists() and not Path(args.warehouse).is_dir():
        raise UserError(f"--warehouse {args.warehouse}: is a file, not a folder")
    if args.days is not None and args.days < 1:
        raise UserError(f"--days {args.days}: expected at least 1")
    if args.days:
        sets.append(f"mission.days={args.days}")
    try:
        cfg = cfgmod.load_mission(args.mission, sets)
    except cfgmod.ConfigError as exc:
        raise UserError(str(exc)) from None
    return run_demo(args.warehouse, cfg, ingest_only=args.ingest_only)
