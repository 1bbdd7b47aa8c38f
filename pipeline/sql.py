"""Read-only SQL over the catalog: only SELECT-class statements are accepted.

The catalog is opened ``read_only``; each statement is parsed by DuckDB and refused unless its type is
SELECT (``WITH ... SELECT`` included) or EXPLAIN; ``COPY``, ``ATTACH``, ``INSTALL``, ``LOAD``, ``SET``,
``PRAGMA``, DDL and DML are refused before anything runs. File-reading table functions are limited to
the warehouse by DuckDB's ``allowed_directories`` with external access switched off.

The catalog never serves a corrupt table: before a query runs, every partition file of each warehouse
table it names (found in DuckDB's own parse tree, ``json_serialize_sql``) is checked against
``_checksums.json`` (:meth:`Warehouse.verify_file`); a mismatch refuses the query with the file named
(:class:`CorruptTableError`). Reading a warehouse Parquet file by path with ``read_parquet('...')``
bypasses this check (the view is the supported way).
"""
from __future__ import annotations

import json

import duckdb
import pyarrow as pa

from pipeline.warehouse import CorruptPartitionError, Warehouse
from schemas import base as schemas

_ALLOWED = {duckdb.StatementType.SELECT, duckdb.StatementType.EXPLAIN}


class CorruptTableError(ValueError):
    """A query named a table one of whose partition files fails its recorded checksum."""


def referenced_tables(con, query: str) -> set[str]:
    """Warehouse table names the query reads (BASE_TABLE references in DuckDB's parse tree)."""
    tree = json.loads(con.execute("SELECT json_serialize_sql(?)", [query]).fetchone()[0])
    names: set[str] = set()

    def walk(o):
        if isinstance(o, dict):
            if o.get("type") == "BASE_TABLE" and isinstance(o.get("table_name"), str):
                names.add(o["table_name"].lower())
            for v in o.values():
                walk(v)
        elif isinstance(o, list):
            for v in o:
                walk(v)

    walk(tree)
    return names & set(schemas.all_tables())


def check_tables(wh: Warehouse, tables) -> None:
    """Raise :class:`CorruptTableError` if any partition of ``tables`` fails its checksum."""
    for t in sorted(tables):
        for p in wh.files(t):
            try:
                wh.verify_file(t, p)
            except CorruptPartitionError as exc:
                raise CorruptTableError(f"table {t} is not served: {exc} (corrupt partition; re-run the "
                                        "stage that writes it, or restore the file)") from None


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
        check_tables(wh, referenced_tables(con, query))
        con.execute(f"SET allowed_directories=['{str(wh.root).replace(chr(39), chr(39) * 2)}/']")
        con.execute("SET enable_external_access=false")
        con.execute("SET lock_configuration=true")
        try:
            return con.sql(query).to_arrow_table()
        except duckdb.Error as exc:
            raise ValueError(f"SQL error: {exc}") from None
    finally:
        con.close()
