"""The DuckDB catalog (``Warehouse.refresh_catalog``): a table whose partitions were all written with one
schema is viewed without ``union_by_name`` (which opens every file's footer: 1.4 s for a year of
``runs``), and a table holding a partition of an older schema (an unrecorded one, as a warehouse from
before ``_schemas.json`` has, whose footer is then read once and recorded) is still viewed by column
name, its missing column NULL. Checked against
pyarrow's reading of the same files (independent of DuckDB)."""
from __future__ import annotations

from pathlib import Path

import duckdb
import pytest
import pyarrow as pa
import pyarrow.parquet as pq

from pipeline.warehouse import Warehouse, parquet_bytes
from tables import filled_rows

TABLE = "coverage_summary"


def _rows(n: int, date: str) -> pa.Table:
    """``n`` rows of ``coverage_summary`` for ``date`` (every column filled by type)."""
    return filled_rows(TABLE, n, date)


def _view_sql(root) -> str:
    con = duckdb.connect(str(root / "catalog.duckdb"), read_only=True)
    try:
        return con.execute("SELECT sql FROM duckdb_views() WHERE view_name = ?", [TABLE]).fetchone()[0]
    finally:
        con.close()


def test_one_schema_is_viewed_without_union_by_name_and_reads_the_same_rows(tmp_path):
    wh = Warehouse(tmp_path, auto_refresh=False)
    for d in ("2025-10-01", "2025-10-02"):
        wh.write(TABLE, _rows(2, d), date=d)
    wh.refresh_catalog()
    assert "(union_by_name = false)" in _view_sql(tmp_path)
    con = wh.connect_readonly()
    got = con.execute(f'SELECT n_crossings FROM "{TABLE}" ORDER BY date, n_crossings').fetchall()
    con.close()
    want = pa.concat_tables([pq.read_table(p) for p in wh.files(TABLE)]).column("n_crossings").to_pylist()
    assert [r[0] for r in got] == want == [0, 1, 0, 1]


def test_a_partition_of_an_older_schema_is_viewed_by_column_name(tmp_path):
    wh = Warehouse(tmp_path, auto_refresh=False)
    wh.write(TABLE, _rows(2, "2025-10-02"), date="2025-10-02")
    old = _rows(1, "2025-10-01").drop_columns(["gap_max_km"])          # a column added later
    path = wh.partition_path(TABLE, "2025-10-01", "data")
    path.parent.mkdir(parents=True, exist_ok=True)
    blob = parquet_bytes(old)
    path.write_bytes(blob)
    import hashlib
    wh._record_checksum(TABLE, path, hashlib.sha256(blob).hexdigest())   # recorded as the old code did: no schema id
    wh.refresh_catalog()
    assert "(union_by_name = true)" in _view_sql(tmp_path)
    ids = wh._recorded_schemas(TABLE)          # the old partition's footer read once and recorded
    assert len(ids) == 2 and len({sid for _, sid in ids.values()}) == 2
    con = wh.connect_readonly()
    got = con.execute(f'SELECT CAST(date AS VARCHAR), gap_max_km FROM "{TABLE}" ORDER BY 1, 2').fetchall()
    con.close()
    assert got == [("2025-10-01", None), ("2025-10-02", 0.5), ("2025-10-02", 1.5)]


def test_a_checksum_record_that_cannot_be_written_leaves_the_previous_partition(tmp_path, monkeypatch):
    """Disk full between a partition's rename and its checksum record: the write raises, and the
    partition stored before is back, byte for byte and verifying; a new partition is not left visible
    without its record (no partition ever fails its checksum)."""
    import errno

    import pipeline.warehouse as W

    wh = Warehouse(tmp_path, auto_refresh=False)
    wh.write(TABLE, _rows(2, "2025-10-01"), date="2025-10-01")
    path = wh.partition_path(TABLE, "2025-10-01", "data")
    before = path.read_bytes()
    real = W.atomic_write_bytes

    def full(p, data, durable=True):
        if Path(p).name == "_checksums.json":
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(p, data, durable)

    monkeypatch.setattr(W, "atomic_write_bytes", full)
    with pytest.raises(OSError):
        wh.write(TABLE, _rows(3, "2025-10-01"), date="2025-10-01")
    with pytest.raises(OSError):
        wh.write(TABLE, _rows(1, "2025-10-02"), date="2025-10-02")
    monkeypatch.undo()
    assert path.read_bytes() == before
    wh.verify_file(TABLE, path)
    assert not wh.partition_path(TABLE, "2025-10-02", "data").exists()
    assert list(tmp_path.rglob(".tmp-*")) == []


def _catalog_stat(root: Path) -> tuple:
    st = (root / "catalog.duckdb").stat()
    return st.st_ino, st.st_mtime_ns, st.st_size


def test_a_day_of_new_partitions_keeps_the_catalog_and_is_in_its_views(tmp_path):
    """The views name each table's partitions by a glob, so a refresh after a day's writes (new
    partitions, one schema) has nothing to rebuild: the catalog file is the same file (inode, mtime),
    and its view already reads the new partition — the rows pyarrow reads from the files. A file the
    warehouse's listing does not take (a name starting with a dot) is not read by the view either."""
    wh = Warehouse(tmp_path, auto_refresh=False)
    wh.write(TABLE, _rows(2, "2025-10-01"), date="2025-10-01")
    wh.refresh_catalog()
    before = _catalog_stat(tmp_path)
    wh.write(TABLE, _rows(3, "2025-10-02"), date="2025-10-02")
    stray = wh.partition_path(TABLE, "2025-10-02", "data").with_name(".stray.parquet")
    stray.write_bytes(parquet_bytes(_rows(5, "2025-10-02")))
    wh.refresh_catalog()
    assert _catalog_stat(tmp_path) == before
    con = wh.connect_readonly()
    got = con.execute(f'SELECT n_crossings FROM "{TABLE}" ORDER BY date, n_crossings').fetchall()
    con.close()
    want = pa.concat_tables([pq.read_table(p) for p in wh.files(TABLE)]).column("n_crossings").to_pylist()
    assert [r[0] for r in got] == want == [0, 1, 0, 1, 2]
    assert _catalog_stat(tmp_path) == before          # reading changed nothing either


def test_the_catalog_is_rebuilt_when_its_views_change(tmp_path):
    """What does change the views rebuilds the catalog: a table's first partition (an empty table
    becomes a view), a partition of another schema (the view then reads by column name), a catalog
    file that is gone. Each refresh after one of these is a new file with the new view."""
    wh = Warehouse(tmp_path, auto_refresh=False)
    wh.refresh_catalog()
    con = duckdb.connect(str(tmp_path / "catalog.duckdb"), read_only=True)
    kind = con.execute("SELECT count(*) FROM duckdb_tables() WHERE table_name = ?", [TABLE]).fetchone()[0]
    con.close()
    assert kind == 1                                  # no partition yet: an empty table of the schema
    s0 = _catalog_stat(tmp_path)
    wh.write(TABLE, _rows(2, "2025-10-02"), date="2025-10-02")
    wh.refresh_catalog()
    s1 = _catalog_stat(tmp_path)
    assert s1 != s0 and "(union_by_name = false)" in _view_sql(tmp_path)
    old = _rows(1, "2025-10-01").drop_columns(["gap_max_km"])
    path = wh.partition_path(TABLE, "2025-10-01", "data")
    path.parent.mkdir(parents=True, exist_ok=True)
    blob = parquet_bytes(old)
    path.write_bytes(blob)
    import hashlib
    wh._record_checksum(TABLE, path, hashlib.sha256(blob).hexdigest())
    wh.refresh_catalog()
    s2 = _catalog_stat(tmp_path)
    assert s2 != s1 and "(union_by_name = true)" in _view_sql(tmp_path)
    (tmp_path / "catalog.duckdb").unlink()
    wh.refresh_catalog()
    assert "(union_by_name = true)" in _view_sql(tmp_path)


def _os_walk_files(root: Path) -> list[str]:
    import os

    return sorted(str(Path(d, n)) for d, _dirs, names in os.walk(root) for n in names)


def test_listings_kept_per_folder_see_every_change(tmp_path):
    """The warehouse's listings (``files``, the catalog, the temp-file sweep) keep each folder's listing
    while its mtime is unchanged (``warehouse._listing``). Every change a writer makes — a new partition
    in an existing date folder, a new date folder, a removed partition, a temp file — changes some
    folder's mtime, so each listing after it equals ``os.walk``'s, also when every folder was
    listed (and kept) before; a folder changed within ``LISTING_SETTLED_S`` is not kept at all (its
    mtime could still be the one of a later change in the same clock tick)."""
    import os

    import pipeline.warehouse as W

    wh = Warehouse(tmp_path, auto_refresh=False)
    for d in ("2025-10-01", "2025-10-02"):
        wh.write(TABLE, _rows(1, d), date=d)
    old = 1_700_000_000_000_000_000                    # every folder settled (2023)
    for d, dirs, _ in os.walk(tmp_path):
        os.utime(d, ns=(old, old))
    first = wh.files(TABLE)
    assert W._walk(tmp_path, lambda n: True) and str(wh.table_dir(TABLE)) in W._LISTINGS   # listed, kept

    wh.write(TABLE, _rows(2, "2025-10-02"), date="2025-10-02", part="extra")    # same date folder
    wh.write(TABLE, _rows(1, "2025-10-03"), date="2025-10-03")                  # a new one
    (wh.partition_path(TABLE, "2025-10-01", "data")).unlink()
    tmp = wh.table_dir(TABLE) / "date=2025-10-02" / ".tmp-left"
    tmp.write_bytes(b"x")
    names = [p.relative_to(wh.table_dir(TABLE)).as_posix() for p in wh.files(TABLE)]
    assert names == ["date=2025-10-02/data.parquet", "date=2025-10-02/extra.parquet", "date=2025-10-03/data.parquet"]
    assert names != [p.relative_to(wh.table_dir(TABLE)).as_posix() for p in first]
    assert sorted(str(p) for p in W._walk(tmp_path, lambda n: True)) == _os_walk_files(tmp_path)
    fresh = str(wh.table_dir(TABLE) / "date=2025-10-03")
    assert fresh not in W._LISTINGS                    # changed just now: listed, not kept
    os.utime(tmp, ns=(old, old))                       # the sweep removes it (old enough)
    assert wh.sweep_temp_files() == [tmp] and not tmp.exists()
    assert sorted(str(p) for p in W._walk(tmp_path, lambda n: True)) == _os_walk_files(tmp_path)
