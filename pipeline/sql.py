"""Read-only SQL over the catalog: only SELECT-class statements are accepted.

The catalog is opened ``read_only``; each statement is parsed by DuckDB and refused unless its type is
SELECT (``WITH ... SELECT`` included) or EXPLAIN; ``COPY``, ``ATTACH``, ``INSTALL``, ``LOAD``, ``SET``,
``PRAGMA``, DDL and DML are refused before anything runs. File-reading table functions are limited to
the warehouse by DuckDB's ``allowed_directories`` with external access switched off.

The catalog never serves a corrupt table: before a query runs, every partition file of each warehouse
table it names (found in DuckDB's own parse tree, ``json_serialize_sql``) is checked against
``_checksums.json`` (:meth:`Warehouse.verify_file`); a mismatch refuses the query with the file named
(:class:`CorruptTableError`). Files named by path — ``read_parquet('...')`` and the other file-reading
table functions, or ``FROM '<path>'`` — are checked the same way: every file a literal path or glob
matches inside a warehouse table folder must pass its checksum; a table function whose path is not a
literal (it could not be checked before the query runs) is refused.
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
    names = {o["table_name"].lower() for o in _parse_nodes(con, query)
             if o.get("type") == "BASE_TABLE" and isinstance(o.get("table_name"), str)}
    return names & set(schemas.all_tables())


def _parse_nodes(con, query: str):
    """Every object (dict) of DuckDB's parse tree of ``query`` (``json_serialize_sql``), depth first."""
    stack = [json.loads(con.execute("SELECT json_serialize_sql(?)", [query]).fetchall()[0][0])]  # result consumed
    while stack:
        o = stack.pop()
        if isinstance(o, dict):
            yield o
            stack.extend(reversed(list(o.values())))
        elif isinstance(o, list):
            stack.extend(reversed(o))


def referenced_paths(con, query: str) -> list[str]:
    """Literal file paths/globs the query reads: the string arguments of its table functions and the
    quoted paths used as tables (``FROM 'x.parquet'``). A table function with a non-literal argument
    (an expression, a subquery) raises ``ValueError``."""
    out: list[str] = []

    def literals(o, fn: str):
        if isinstance(o, dict):
            if o.get("class") == "CONSTANT":
                lit = o.get("literal") or {}
                if isinstance(lit.get("text"), str):
                    out.append(lit["text"])
                elif isinstance((o.get("value") or {}).get("value"), str):
                    out.append(o["value"]["value"])
                return
            if o.get("class") == "FUNCTION" and o.get("function_name") == "list_value":
                for a in o.get("arguments") or o.get("children") or []:
                    literals(a.get("expression", a) if isinstance(a, dict) else a, fn)
                return
            if "expression" in o and len(o) <= 2:
                return literals(o["expression"], fn)
            if o.get("class") == "COMPARISON" or o.get("type") == "COMPARE_EQUAL":   # named options: name = value
                return
            raise ValueError(f"{fn}(): only literal file paths are accepted here (the files are checked "
                             "against their checksums before the query runs)")
        if isinstance(o, list):
            for x in o:
                literals(x, fn)

    for o in _parse_nodes(con, query):
        if o.get("type") == "TABLE_FUNCTION" and isinstance(o.get("function"), dict):
            f = o["function"]
            for a in f.get("arguments") or f.get("children") or []:
                if isinstance(a, dict) and a.get("name"):       # named parameter (hive_partitioning = ...)
                    continue
                literals(a.get("expression", a) if isinstance(a, dict) else a, f.get("function_name", "?"))
        if o.get("type") == "BASE_TABLE" and isinstance(o.get("table_name"), str) and (
                "/" in o["table_name"] or "." in o["table_name"]):
            out.append(o["table_name"])
    return out


def check_paths(wh: Warehouse, patterns) -> None:
    """Raise :class:`CorruptTableError` if a file matched by ``patterns`` (paths or globs; a relative one
    is looked up from the current directory and from the warehouse, as DuckDB's ``file_search_path``) is a warehouse partition failing its checksum."""
    import glob
    from pathlib import Path

    root = wh.root.resolve()
    tables = set(schemas.all_tables())
    for pat in patterns:
        found = glob.glob(pat, recursive=True)
        if not Path(pat).is_absolute():     # DuckDB also resolves it from the warehouse (file_search_path)
            found += glob.glob(str(root / pat), recursive=True)
        for m in found:
            rp = Path(m).resolve()
            if not rp.is_file() or root not in rp.parents:
                continue
            rel = rp.relative_to(root).parts
            if rel and rel[0] in tables and rp.suffix == ".parquet":
                try:
                    wh.verify_file(rel[0], wh.table_dir(rel[0]) / Path(*rel[1:]))
                except CorruptPartitionError as exc:
                    raise CorruptTableError(f"{m} is not served: {exc} (corrupt partition; re-run the stage "
                                            "that writes it, or restore the file)") from None


def check_tables(wh: Warehouse, tables) -> None:
    """Raise :class:`CorruptTableError` if any partition of ``tables`` fails its checksum."""
    for t in sorted(tables):
        for p in wh.files(t):
            try:
                wh.verify_file(t, p)
            except CorruptPartitionError as exc:
                raise CorruptTableError(f"table {t} is not served: {exc} (corrupt partition; re-run the "
                                        "stage that writes it, or restore the file)") from None


def check_query(con, wh: Warehouse, query: str) -> None:
    """Refuse ``query`` (``ValueError``, :class:`CorruptTableError`) unless it is exactly one SELECT-class
    statement whose tables and literal file paths all pass their checksums. Nothing runs."""
    try:
        stmts = con.extract_statements(query)
    except duckdb.Error as exc:
        raise ValueError(f"SQL parse error: {exc}") from None
    if len(stmts) != 1:
        raise ValueError(f"exactly one statement expected, got {len(stmts)}")
    if stmts[0].type not in _ALLOWED:
        raise ValueError(f"only SELECT queries are allowed (got {stmts[0].type.name})")
    check_tables(wh, referenced_tables(con, query))
    check_paths(wh, referenced_paths(con, query))


def lock_down(con, wh: Warehouse) -> None:
    """File access limited to the warehouse folder, external access off, configuration locked. The
    catalog's views name their files relative to the warehouse (resolved through ``file_search_path``,
    :meth:`Warehouse.connect_readonly`), so the table folders are allowed by their relative names too
    (DuckDB refuses ``..`` out of an allowed folder)."""
    def q(text: str) -> str:
        return "'" + text.replace("'", "''") + "'"

    allowed = [q(str(wh.root) + "/")] + [q(name + "/") for name in sorted(schemas.all_tables())]
    con.execute(f"SET allowed_directories=[{', '.join(allowed)}]")
    con.execute("SET enable_external_access=false")
    con.execute("SET lock_configuration=true")


def run_readonly_query(warehouse_dir: str, query: str) -> pa.Table:
    wh = Warehouse(warehouse_dir)
    con = wh.connect_readonly()
    try:
        check_query(con, wh, query)
        lock_down(con, wh)
        try:
            return con.sql(query).to_arrow_table()
        except duckdb.Error as exc:
            raise ValueError(f"SQL error: {exc}") from None
    finally:
        con.close()
