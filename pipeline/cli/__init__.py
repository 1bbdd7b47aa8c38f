"""``rgtops`` console script: one module per verb in this package, each with ``register(subparsers, common)``.

The verbs and their output columns are the CLI contract of DESIGN.md; add, never rename.
Every verb takes ``--warehouse DIR`` (default ``./warehouse``; ``args.warehouse_given`` says whether the
user named one). Errors the user can fix print exactly one line ``rgtops: error: ...`` on stderr and exit
2 (usage: the argparse errors, reworded to name the command) or 1 (input/processing); no tracebacks.
Python warnings raised while a command runs (ERFA's "dubious year", ...) print as one
``rgtops: warning: ...`` line each.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from pathlib import Path

# verb modules, in the order `rgtops --help` lists them
COMMAND_MODULES = [
    "demo", "ingest", "export", "sql", "propagate", "nodes", "roll", "attitude", "plan", "design",
    "coverage", "simulate", "run", "verify", "campaign", "replay",
]
DEFAULT_WAREHOUSE = "./warehouse"


class UserError(Exception):
    """An error caused by the user's input: printed as one line, exit status 1."""


class _UsageError(Exception):
    def __init__(self, message: str):
        super().__init__(message)


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``rgtops: error: <command>: <message> (see <command> --help)``.
    Sub-parsers (``add_subparsers``) inherit the class."""

    def error(self, message):  # noqa: D401 - argparse API
        cmd = self.prog[len("rgtops"):].strip()
        raise _UsageError(f"{cmd + ': ' if cmd else ''}{message} (see {self.prog} --help)")


class _WarehouseAction(argparse.Action):
    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        setattr(namespace, "warehouse_given", True)


def is_warehouse(root) -> bool:
    """:func:`pipeline.warehouse.is_warehouse` (imported when called: ``--help`` stays light)."""
    from pipeline.warehouse import is_warehouse as check

    return check(root)


def require_warehouse(args, what: str = "this command") -> str:
    """``args.warehouse`` when it is a warehouse, else a one-line user error naming ``--warehouse``
    (a typo must not become an empty warehouse, nor read as 'no data')."""
    from pipeline.warehouse import not_a_warehouse

    root = str(args.warehouse)
    if "{satellite}" in root:
        return root
    state = not_a_warehouse(root)
    if state:
        raise UserError(f"--warehouse {root}: {state}; {what} reads an existing warehouse "
                        "(rgtops ingest or rgtops demo make one)")
    return root


def warehouse_not_used(p: argparse.ArgumentParser) -> None:
    """This command reads and writes no warehouse: ``--warehouse`` is still accepted (DESIGN.md: every
    command takes it) but left out of its ``--help``, which lists only flags that change what it does."""
    import copy

    old = p._option_string_actions["--warehouse"]
    new = copy.copy(old)
    new.help = argparse.SUPPRESS
    p._actions[p._actions.index(old)] = new
    for s in old.option_strings:
        p._option_string_actions[s] = new
    for g in p._action_groups:
        if old in g._group_actions:
            g._group_actions[g._group_actions.index(old)] = new


def output_file(path: str | None, flag: str) -> str | None:
    """An output path whose folder exists (else a one-line user error naming the flag); None passes."""
    if path is None:
        return None
    p = Path(path)
    if p.is_dir():
        raise UserError(f"{flag} {path}: is a folder, expected a file name")
    if not p.parent.is_dir():
        raise UserError(f"{flag} {path}: folder {p.parent} does not exist")
    return path


def build_parser() -> argparse.ArgumentParser:
    common = Parser(add_help=False)
    # SUPPRESS: a nested sub-command (``export ephemeris``) must not reset a --warehouse given before it
    common.add_argument("--warehouse", default=argparse.SUPPRESS, metavar="DIR", action=_WarehouseAction,
                        help=f"warehouse folder (default {DEFAULT_WAREHOUSE})")
    parser = Parser(prog="rgtops", description="Ground operations for a repeat-ground-track "
                    "laser altimeter: ingest, orbit, pointing, attitude, maneuvers, coverage.")
    parser.set_defaults(warehouse=DEFAULT_WAREHOUSE, warehouse_given=False)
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


def _show_warning(message, category, filename, lineno, file=None, line=None):
    text = " ".join(str(message).split())
    print(f"rgtops: warning: {text}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        print(f"rgtops: error: {exc}", file=sys.stderr)
        return 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    old_show = warnings.showwarning
    warnings.showwarning = _show_warning
    try:
        rc = args.func(args)
    except UserError as exc:
        print(f"rgtops: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    except (FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError) as exc:
        # a path the user gave that cannot be read or written: name it, no traceback
        print(f"rgtops: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    finally:
        warnings.showwarning = old_show
    return int(rc or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
