"""Read-only SQL over the catalog: only SELECT-class statements are accepted.

The catalog is opened ``read_only``; each statement is parsed by DuckDB and refused unless its type is
SELECT (``WITH ... SELECT`` included) or EXPLAIN; ``COPY``, ``ATTACH``, ``INSTALL``, ``LOAD``, ``SET``,
``PRAGMA``, DDL and DML are refused before anything runs. File-reading table functions are limited to
the warehouse by DuckDB's ``allowed_directories`` with external access switched off.
"""
from __future__ import annotations

import duckdb
import pyarrow as pa

from pipeline.warehouse import Warehouse

_ALLOWED = {duckdb.StatementType.SELECT, duckdb.StatementType.EXPLAIN}


def run_readonly_query(warehouse_dir: str, query: str) -> pa.Table:
    wh = Warehouse(warehouse_dir)
    con = wh.connect_readonly()
    try:
        try:
            stmts = con.extract_statements(query)
        except duckdb.Error as exc:
            raise ValueError(f"SQL parse error: {exc}") from None
        if len(stmts) != 1:
            raise ValueError(f"exactly one statement expected, got {len(stmts)}")
        if stmts[0].type not in _ALLOWED:
            raise ValueError(f"only SELECT queries are allowed (got {stmts[0].type.name})")
        con.execute(f"SET allowed_directories=['{str(wh.root).replace(chr(39), chr(39) * 2)}/']")
        con.execute("SET enable_external_access=false")
        con.execute("SET lock_configuration=true")
        try:
            return con.sql(query).to_arrow_table()
        except duckdb.Error as exc:
            raise ValueError(f"SQL error: {exc}") from None
    finally:
        con.close()
