"""``rgtops sql "SELECT ..."`` — read-only queries on the warehouse catalog (``--warehouse`` must be an
existing warehouse: a typo is an error, never a new empty folder)."""
from __future__ import annotations

from pipeline.cli import UserError, require_warehouse
from pipeline.cli.output import add_format_option, emit_table, resolve_format
from pipeline.sql import run_readonly_query


def register(sub, common) -> None:
    p = sub.add_parser("sql", parents=[common], help="read-only SQL on the catalog (DuckDB)")
    p.add_argument("query", help="one SELECT (or WITH ... SELECT) statement")
    add_format_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    try:
        table = run_readonly_query(require_warehouse(args, "sql"), args.query)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    emit_table(table, resolve_format(args.format))
    return 0
