"""``rgtops`` console script: one module per verb in this package, each with ``register(subparsers, common)``.

The verbs and their output columns are the CLI contract of DESIGN.md; add, never rename.
Every verb takes ``--warehouse DIR`` (default ``./warehouse``). Errors the user can fix print one line
``rgtops: error: ...`` on stderr and exit 2 (usage) or 1 (input/processing); no tracebacks.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# verb modules, in the order `rgtops --help` lists them
COMMAND_MODULES = [
    "demo", "ingest", "export", "sql", "propagate", "nodes", "roll", "attitude", "plan", "design",
    "coverage", "simulate", "run", "verify", "campaign", "replay",
]


class UserError(Exception):
    """An error caused by the user's input: printed as one line, exit status 1."""


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--warehouse", default="./warehouse", metavar="DIR",
                        help="warehouse folder (default ./warehouse)")
    parser = argparse.ArgumentParser(prog="rgtops", description="Ground operations for a repeat-ground-track "
                                     "laser altimeter: ingest, orbit, pointing, attitude, maneuvers, coverage.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            mod = importlib.import_module(f"pipeline.cli.cmd_{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"pipeline.cli.cmd_{name}":
                continue  # verb not built yet
            raise
        mod.register(sub, common)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        rc = args.func(args)
    except UserError as exc:
        print(f"rgtops: error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    return int(rc or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
