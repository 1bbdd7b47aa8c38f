"""The warehouse: Parquet partitions per table and date, atomic deterministic writes, a DuckDB catalog.

Layout under the warehouse root::

    <table>/date=YYYY-MM-DD/<part>.parquet    tables partitioned by UTC date
    <table>/<part>.parquet                    tables with partition "none" (ingest_log, runs, ...)
    catalog.duckdb                            one view per table (a glob relative to the root), checked
                                              after every write and rebuilt when a view changes
    .catalog.recipe                           the digest of the views catalog.duckdb holds
    quarantine/                               rejected input files with their reasons

Writes go to a temporary file in the destination folder, are flushed and fsynced, then renamed over
the target (``os.replace``), so a reader never sees half a file. The same table written twice gives the
same bytes (fixed writer options, no timestamps in file metadata; the caller sorts rows). Every file
written is checksummed into ``<table>/_checksums.json`` so that ``rgtops verify`` and readers can detect
a corrupted partition, and its schema id recorded in ``<table>/_schemas.json`` (the catalog reads a
table whose partitions share one schema without opening every file's footer).
"""
from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import re
import shutil
import tempfile
import time
from pathlib import Path

import duckdb
import pyarrow as pa
import pyarrow.parquet as pq

from schemas import base as schemas

_VERIFIED: set = set()   # (path, size, mtime_ns, inode, recorded sha256) verified by this process
_READ_CACHE: dict = {}   # (table, path, size, mtime_ns, inode, recorded sha256) -> partition (read(cache=True))
_SUMS_CACHE: dict = {}   # _checksums.json / _schemas.json path -> ((path, size, mtime_ns, inode), parsed record)
CATALOG = "catalog.duckdb"
CATALOG_RECIPE = ".catalog.recipe"   # the digest of the views catalog.duckdb holds (refresh_catalog)
_PART_RE = re.compile(r"^[A-Za-z0-9_.=-]+$")
_DATE_RE = re.compile(r"^\d{4}-\d{2}-\d{2}$")


def _sql_str(text: str) -> str:
    """``text`` as a single-quoted SQL string literal."""
    return "'" + text.replace("'", "''") + "'"


class CorruptPartitionError(RuntimeError):
    """A Parquet file's bytes no longer match the checksum recorded when it was written."""


def is_warehouse(root) -> bool:
    """A folder an rgtops ``ingest``/``demo``/``run --create`` has written: its DuckDB catalog or at
    least one table's ``_checksums.json`` (the CLI and the Python API refuse any other folder: a typo
    must not become an empty warehouse, nor read as 'no data')."""
    p = Path(root)
    if not p.is_dir():
        return False
    return (p / CATALOG).is_file() or any(p.glob("*/_checksums.json"))


def not_a_warehouse(root) -> str | None:
    """Why ``root`` is not a warehouse ('does not exist', 'is not a folder', 'is not an rgtops warehouse
    (no catalog, no tables)'), or None when it is one."""
    if is_warehouse(root):
        return None
    p = Path(root)
    return ("does not exist" if not p.exists() else "is not a folder" if not p.is_dir()
            else "is not an rgtops warehouse (no catalog, no tables)")


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _json_key(p: Path, st: os.stat_result) -> tuple:
    """What identifies one version of a record file for :data:`_SUMS_CACHE`: its records are replaced
    by atomic renames, so a new version is a new inode (and usually size and mtime)."""
    return str(p), st.st_size, st.st_mtime_ns, st.st_ino


def _parsed_json(p: Path) -> dict:
    """The JSON object in ``p`` ({} when absent), parsed once per process while its (size, mtime_ns,
    inode) are unchanged (the warehouse's records are replaced by atomic renames: a new inode)."""
    try:
        st = p.stat()
    except FileNotFoundError:
        return {}
    key = _json_key(p, st)
    hit = _SUMS_CACHE.get(str(p))
    if hit is None or hit[0] != key:
        hit = (key, json.loads(p.read_bytes()))
        _SUMS_CACHE[str(p)] = hit
    return hit[1]


def _remember_json(p: Path, obj: dict) -> None:
    """Enter ``obj`` — just written to ``p`` by this process, under the warehouse lock — as ``p``'s
    parsed content for :func:`_parsed_json`, keyed on the new file's (size, mtime_ns, inode) as a parse
    would be: the next read of a record this process wrote does not parse it again (a year's ``runs``
    records, ~1 MB of JSON, are rewritten at every stage's run record)."""
    with contextlib.suppress(OSError):
        st = p.stat()
        # in key order, as json.loads gives the file written with sort_keys
        _SUMS_CACHE[str(p)] = (_json_key(p, st), {k: obj[k] for k in sorted(obj)})


def schema_id(schema: pa.Schema) -> str:
    """A short id of an Arrow schema (fields, types and metadata: its IPC serialisation's sha256)."""
    return hashlib.sha256(schema.serialize().to_pybytes()).hexdigest()[:16]


def _write_temp(path: Path, data: bytes, durable: bool) -> str:
    """``data`` in a new temp file beside ``path`` (``.tmp-*``, mode 0644, fsynced when ``durable``);
    returns its name. Nothing is left behind when this fails."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            if durable:
                os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return tmp


def atomic_write_bytes(path: Path, data: bytes, durable: bool = True) -> None:
    """Write ``data`` to ``path`` atomically (temp file in the same folder, fsync, rename); ``durable``
    false skips the fsync (a cache that is rebuilt when lost)."""
    tmp = _write_temp(path, data, durable)
    try:
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    _fsync_dir(path.parent)


def atomic_write_files(items) -> list[Path]:
    """Write many ``(path, bytes)`` files (any iterable: each is staged as it comes, so a generator's
    bytes are not all held at once) atomically with one flush to disk: each to a temp file in its folder
    (:func:`_write_temp`, not fsynced), then one ``os.sync()``, then each renamed into place and each
    folder fsynced once; returns the paths. An fsync per file (:func:`atomic_write_bytes`) waits for one
    journal commit each: 4.5 s for the 2776 files of an RGT set. A crash leaves each file whole or as it
    was; no temp file is renamed unflushed."""
    staged: list[tuple[str, Path]] = []
    try:
        for path, data in items:
            staged.append((_write_temp(path, data, durable=False), path))
        os.sync()
        for tmp, path in staged:
            os.replace(tmp, path)
    except BaseException:
        for tmp, _ in staged:                   # the ones already renamed are gone
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        raise
    for folder in sorted({p.parent for _, p in staged}):
        _fsync_dir(folder)
    return [p for _, p in staged]


def column_encodings(schema: pa.Schema) -> tuple[list[str], dict[str, str]]:
    """Parquet encoding per column: dictionary for strings, BYTE_STREAM_SPLIT for floats (the bytes of
    smooth float64 series regrouped by significance, which zstd then compresses ~2x better),
    DELTA_BINARY_PACKED for integers and timestamps (epochs at a fixed step are nearly free); booleans
    and nested types keep the writer's default. Encodings are lossless: every reader (stages, DuckDB,
    ``rgtops sql``/export) sees the same values."""
    dict_cols, enc = [], {}
    for f in schema:
        t = f.type
        if pa.types.is_dictionary(t) or pa.types.is_string(t) or pa.types.is_large_string(t):
            dict_cols.append(f.name)
        elif pa.types.is_floating(t):
            enc[f.name] = "BYTE_STREAM_SPLIT"
        elif pa.types.is_integer(t) or pa.types.is_timestamp(t):
            enc[f.name] = "DELTA_BINARY_PACKED"
    return dict_cols, enc


def parquet_bytes(table: pa.Table) -> bytes:
    """Serialize deterministically: fixed compression (zstd 3), per-column encodings
    (:func:`column_encodings`), statistics, row-group size, no pandas metadata."""
    sink = pa.BufferOutputStream()
    dict_cols, enc = column_encodings(table.schema)
    pq.write_table(table, sink, compression="zstd", compression_level=3, row_group_size=1 << 20,
                   write_statistics=True, use_dictionary=dict_cols or False,
                   column_encoding=enc or None, store_schema=True)
    return sink.getvalue().to_pybytes()


def _write_record(file: Path, record: dict, cache: bool = False) -> None:
    """A per-table record written atomically as JSON in key order: ``_checksums.json`` indented, one
    entry per line (an operator reads it), fsynced; with ``cache`` (``_schemas.json``, rebuilt when
    lost) compact by the C encoder (~1/4 of the indented one's 20 ms on a year's ``runs`` record, which
    is rewritten at every stage record) and not fsynced."""
    if cache:
        data = json.dumps(record, sort_keys=True, separators=(",", ":")).encode()
    else:
        data = json.dumps(record, indent=1, sort_keys=True).encode()
    atomic_write_bytes(file, data, durable=not cache)


_LISTINGS: dict = {}     # folder -> (mtime_ns, inode, sub-folders to walk, other names): _listing
LISTING_SETTLED_S = 2.0  # a folder's listing is kept only once its mtime is this old (_listing)


def _listing(folder: str) -> tuple[list[str], list[str]]:
    """(sub-folders to descend into, every other name) of ``folder``, classified as :func:`os.walk`
    does (a symlink to a folder is listed with the folders but not descended into: it is left out of
    the first list and not put in the second, as os.walk yields it in ``dirs`` and never walks it).
    Kept in this process while the folder's (mtime_ns, inode) are unchanged: creating, removing or
    renaming an entry changes its folder's mtime, so a year's warehouse (~6000 folders) is listed again
    by one ``stat`` per folder, and only the folders written since are read. A listing is kept only
    when the folder's mtime is at least :data:`LISTING_SETTLED_S` old when it is read — file-system
    timestamps are coarse (a clock tick), and a change within the tick of the listing would otherwise
    leave the mtime, and a stale listing, in place."""
    st = os.stat(folder)
    hit = _LISTINGS.get(folder)
    if hit is not None and hit[0] == st.st_mtime_ns and hit[1] == st.st_ino:
        return hit[2], hit[3]
    now = time.time()
    walk, other = [], []
    with os.scandir(folder) as it:
        for e in it:
            try:
                is_dir = e.is_dir()
            except OSError:
                is_dir = False
            if not is_dir:
                other.append(e.name)
            elif not e.is_symlink():
                walk.append(e.name)
    if now - st.st_mtime_ns / 1e9 >= LISTING_SETTLED_S:
        if len(_LISTINGS) > 200_000:
            _LISTINGS.clear()
        _LISTINGS[folder] = (st.st_mtime_ns, st.st_ino, walk, other)
    return walk, other


def _walk_tree(top: str):
    """(folder, its file names) for ``top`` and every folder below it, top-down — the files of
    ``os.walk(top)`` (symlinks not followed), by :func:`_listing`. A folder removed during the walk
    is skipped, as os.walk does."""
    stack = [top]
    while stack:
        d = stack.pop()
        try:
            sub, names = _listing(d)
        except OSError:
            continue
        yield d, names
        pre = d if d.endswith(os.sep) else d + os.sep
        stack += [pre + s for s in reversed(sub)]


def _walk(base: Path, keep) -> list[Path]:
    """Every file under ``base`` whose name passes ``keep(name)`` (symlinks not followed): the same
    files ``Path.rglob`` finds in a warehouse, at a fraction of its cost (:func:`_walk_tree`)."""
    out = []
    for d, names in _walk_tree(str(base)):
        out += [Path(d, n) for n in names if keep(n)]
    return out


def _walk_relative(base: Path, keep) -> list[str]:
    """The files of :func:`_walk` as paths relative to ``base`` (str), in the order of the sorted
    ``Path`` objects (component by component). Strings throughout: building and sorting ~9000 Path
    objects was most of a catalog rebuild on a year's warehouse (0.5 s a batch)."""
    root = str(base)
    cut = len(root.rstrip(os.sep)) + 1
    out = []
    for d, names in _walk_tree(root):
        rel = d[cut:]
        pre = rel + os.sep if rel else ""
        out += [pre + n for n in names if keep(n)]
    out.sort(key=lambda r: r.split(os.sep))
    return out


def _is_partition_file(name: str) -> bool:
    return name.endswith(".parquet") and not name.startswith(".")


class Warehouse:
    """``auto_refresh``: rebuild the catalog after every write (the default, for ingest and tools); the
    batch runner turns it off and rebuilds once per date, since a rebuild costs ~0.2 s."""

    def __init__(self, root: str | os.PathLike, auto_refresh: bool = True):
        self.root = Path(root).resolve()
        self.auto_refresh = auto_refresh

    # ---- paths -------------------------------------------------------------------------------
    def table_dir(self, table: str) -> Path:
        schemas.get(table)  # unknown table names are an error
        return self.root / table

    def partition_path(self, table: str, date: str | None, part: str = "data") -> Path:
        if not _PART_RE.match(part) or part.startswith(".") or len(part) > 200:  # 200: file-name limit 255
            raise ValueError(f"invalid partition file name {part!r}")
        spec = schemas.get(table)
        base = self.table_dir(table)
        if spec.partition == "date":
            if date is None or not _DATE_RE.match(str(date)):
                raise ValueError(f"table {table} is partitioned by date; got {date!r}")
            base = base / f"date={date}"
        return base / f"{part}.parquet"

    @property
    def quarantine_dir(self) -> Path:
        return self.root / "quarantine"

    # ---- checksums ---------------------------------------------------------------------------
    def _checksum_file(self, table: str) -> Path:
        return self.table_dir(table) / "_checksums.json"

    def _schema_file(self, table: str) -> Path:
        return self.table_dir(table) / "_schemas.json"

    def _recorded(self, table: str) -> dict[str, str]:
        """The table's recorded sha256 per partition (``_checksums.json``). Parsed once per process while
        the file's (size, mtime_ns, inode) are unchanged — every write replaces it (atomic rename, a new
        inode) — so verifying a day's read of N partitions does not parse it N times (the ``runs``
        record of a year is 0.45 MB: 7 s a day were spent parsing it). Shared: do not change it."""
        return _parsed_json(self._checksum_file(table))

    def _recorded_schemas(self, table: str) -> dict[str, list]:
        """{partition: [its sha256, its schema id]} (``_schemas.json``): a cache beside the checksum
        record, used only while the sha256 is the recorded one. Shared: do not change it."""
        return _parsed_json(self._schema_file(table))

    def _record_schema(self, table: str, path: Path, digest: str | None, sid: str | None) -> None:
        """Best effort (a cache: an entry whose sha256 is not the recorded one is ignored, so a failed
        or missing write costs one footer read later, never a wrong view)."""
        with contextlib.suppress(OSError):
            self._update_record(self._schema_file(table), self._recorded_schemas(table), table, path,
                                None if sid is None else [digest, sid], cache=True)

    def _update_record(self, file: Path, record: dict, table: str, path: Path, value, cache: bool = False) -> None:
        """Write ``record`` with ``path``'s entry set to ``value`` (removed for None) to ``file``
        atomically: the one way both per-table records (checksums, schema ids) change."""
        new = dict(record)
        rel = str(path.relative_to(self.table_dir(table)))
        if value is None:
            new.pop(rel, None)
        else:
            new[rel] = value
        _write_record(file, new, cache)
        _remember_json(file, new)

    def _schema_ids(self, table: str, rels: list[str]) -> list[str]:
        """The schema id of each file (``rels``: paths relative to the table folder): from
        ``_schemas.json`` while its sha256 there is the recorded one; otherwise (written before the cache
        existed, or the cache is stale) its footer is read and the cache updated (the caller holds the
        lock)."""
        ids = self._recorded_schemas(table)
        sums = self._recorded(table)
        base = self.table_dir(table)
        out, new = [], None
        for r in rels:
            e = ids.get(r)
            if isinstance(e, list) and len(e) == 2 and e[0] is not None and e[0] == sums.get(r):
                out.append(e[1])
                continue
            new = dict(ids) if new is None else new
            sid = schema_id(pq.read_schema(base / r))
            new[r] = [sums.get(r), sid]
            out.append(sid)
        if new is not None:
            with contextlib.suppress(OSError):      # a read-only warehouse: use them unrecorded
                _write_record(self._schema_file(table), new, cache=True)
                _remember_json(self._schema_file(table), new)
        return out

    def _record_checksum(self, table: str, path: Path, digest: str | None) -> None:
        self._update_record(self._checksum_file(table), self._recorded(table), table, path, digest)

    # ---- writes ------------------------------------------------------------------------------
    def write(self, table: str, data: pa.Table, date: str | None = None, part: str = "data",
              refresh: bool | None = None) -> Path:
        """Conform ``data`` to the table's schema and write one partition file atomically."""
        spec = schemas.get(table)
        conformed = spec.conform(data)
        path = self.partition_path(table, date, part)
        blob = parquet_bytes(conformed)
        digest = hashlib.sha256(blob).hexdigest()
        with self.lock():
            self._put_recorded(table, path, blob, digest)
            self._record_schema(table, path, digest, schema_id(pq.read_schema(pa.BufferReader(blob))))
        if self.auto_refresh if refresh is None else refresh:
            self.refresh_catalog()
        return path

    def _put_recorded(self, table: str, path: Path, blob: bytes, digest: str) -> None:
        """The new partition and its recorded sha256, or neither: the partition is renamed into place
        (``atomic_write_bytes``), then its checksum recorded; should that record fail (disk full), the
        previous partition is put back (kept as a hard link until then) or the new one removed, so no
        partition is ever visible without its record, and what was stored before stays intact."""
        backup = None
        if path.exists():
            fd, tmp = tempfile.mkstemp(prefix=".tmp-prev-", dir=path.parent)
            os.close(fd)
            os.unlink(tmp)
            try:
                os.link(path, tmp)
            except OSError:                        # no hard links here: a copy
                shutil.copy2(path, tmp)
            backup = Path(tmp)
        try:
            atomic_write_bytes(path, blob)
            self._record_checksum(table, path, digest)
        except BaseException:
            if backup is not None:
                os.replace(backup, path)
                backup = None
            else:
                with contextlib.suppress(FileNotFoundError):
                    path.unlink()
            raise
        finally:
            if backup is not None:
                with contextlib.suppress(FileNotFoundError):
                    backup.unlink()

    def delete_partition(self, table: str, date: str | None, part: str = "data", refresh: bool | None = None) -> None:
        path = self.partition_path(table, date, part)
        with self.lock():
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
            self._record_checksum(table, path, None)
            self._record_schema(table, path, None, None)
        if self.auto_refresh if refresh is None else refresh:
            self.refresh_catalog()

    @contextlib.contextmanager
    def lock(self):
        """Exclusive advisory lock on the warehouse metadata (checksums, catalog)."""
        self.root.mkdir(parents=True, exist_ok=True)
        with open(self.root / ".write.lock", "a+") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    def sweep_temp_files(self, min_age_s: float = 600.0) -> list[Path]:
        """Remove the temp files (``.tmp-*``) an interrupted atomic write left behind (a SIGKILL between
        the temp write and the rename) when older than ``min_age_s`` — a write in flight takes seconds,
        so a younger one may belong to a live writer. Readers never see them (dot-names, which neither the listings nor the
        catalog's globs take); this only reclaims the space. Returns the
        removed paths."""
        if not self.root.exists():
            return []
        now, gone = time.time(), []
        for p in _walk(self.root, lambda n: n.startswith(".tmp-")):
            with contextlib.suppress(FileNotFoundError):
                if p.is_file() and now - p.stat().st_mtime > min_age_s:
                    p.unlink()
                    gone.append(p)
        return gone

    # ---- reads -------------------------------------------------------------------------------
    def files(self, table: str, dates: list[str] | None = None) -> list[Path]:
        base = self.table_dir(table)
        if not base.exists():
            return []
        if dates is not None and schemas.get(table).partition == "date":
            # only the wanted partitions' folders are listed: the cost of a day's read does not grow
            # with the number of days stored (same paths, same order as filtering the whole tree)
            found = []
            for d in sorted({str(d) for d in dates}):
                if _DATE_RE.match(d):
                    sub = base / f"date={d}"
                    if sub.is_dir():
                        found += [p for p in sub.glob("*.parquet") if not p.name.startswith(".")]
            return sorted(found)
        found = [base / r for r in self._partition_names(table)]
        if dates is not None:
            wanted = {f"date={d}" for d in dates}
            found = [p for p in found if p.parent.name in wanted]
        return found

    def _partition_names(self, table: str) -> list[str]:
        """Every partition file of ``table`` as a path relative to its folder, in :meth:`files`' order."""
        base = self.table_dir(table)
        return _walk_relative(base, _is_partition_file) if base.exists() else []

    def verify_file(self, table: str, path: Path) -> None:
        """Raise :class:`CorruptPartitionError` unless the file's sha256 is the one recorded at write time.
        A file already verified by this process is not hashed again while its (size, mtime_ns, inode) and
        the recorded digest are unchanged (a year-long reference track is read every day)."""
        sums = self._recorded(table)
        rel = str(path.relative_to(self.table_dir(table)))
        st = path.stat()
        # the path as given: it lies under the resolved root (relative_to above), and the inode,
        # size and mtime identify the file (realpath's lstat per component cost more than the read)
        key = (os.path.abspath(path), st.st_size, st.st_mtime_ns, st.st_ino, sums.get(rel))
        if key in _VERIFIED:
            return
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        if sums.get(rel) == digest:
            if len(_VERIFIED) > 100_000:
                _VERIFIED.clear()
            _VERIFIED.add(key)
            return
        raise CorruptPartitionError(
            f"{path}: sha256 {digest[:12]}… does not match the recorded {str(sums.get(rel))[:12]}…")

    def read(self, table: str, dates: list[str] | None = None, verify: bool = True, filter=None,
             cache: bool = False) -> pa.Table:
        """All rows of a table (optionally some dates), conformed to its schema; checksums checked.
        ``filter``: an optional ``pyarrow.compute`` expression on the table's columns (row groups whose
        statistics exclude it are not read), e.g. a time window. ``cache``: keep each partition read in
        this process while its (size, mtime_ns, inode) and recorded sha256 are unchanged — for small history tables read
        every day (runs, products, ground-track error), never for the large ones."""
        spec = schemas.get(table)
        parts = []
        sums = self._recorded(table) if cache and filter is None else None
        for p in self.files(table, dates):
            key = None
            if sums is not None:      # keyed on the recorded digest too: a changed record is read again
                st = p.stat()
                rel = str(p.relative_to(self.table_dir(table)))
                key = (table, os.path.abspath(p), st.st_size, st.st_mtime_ns, st.st_ino, sums.get(rel))
                if key in _READ_CACHE:
                    parts.append(_READ_CACHE[key])
                    continue
            t = self.read_file(table, p, verify=verify, filter=filter)
            if key is not None:
                if len(_READ_CACHE) > 50_000:
                    _READ_CACHE.clear()
                _READ_CACHE[key] = t
            parts.append(t)
        if not parts:
            return spec.empty()
        return pa.concat_tables(parts)

    def read_file(self, table: str, path: Path, verify: bool = True, filter=None) -> pa.Table:
        """One partition file of ``table``, conformed to its schema (checksum checked unless ``verify``
        is false; :class:`CorruptPartitionError` on a mismatch or a missing record)."""
        spec = schemas.get(table)
        if verify:
            self.verify_file(table, path)
        # one file: ParquetFile.read is the same table as read_table without the dataset set-up (0.7 vs
        # 1.2 ms for a small partition, 22 vs 50 ms for a 1 Hz day; the batch reads ~1000 files a day)
        t = pq.read_table(path, filters=filter) if filter is not None else pq.ParquetFile(path).read()
        t = t.drop_columns([c for c in t.column_names if c not in spec.schema.names])
        return spec.conform(t)

    def dates(self, table: str) -> list[str]:
        base = self.table_dir(table)
        if not base.exists():
            return []
        return sorted(p.name[5:] for p in base.iterdir() if p.is_dir() and p.name.startswith("date="))

    # ---- catalog -----------------------------------------------------------------------------
    def refresh_catalog(self, force: bool = False) -> Path:
        """Rebuild ``catalog.duckdb`` (one view per table) in a temp file and rename it into place —
        unless the views it would hold are the ones it holds (:meth:`_catalog_recipe`, its digest kept in
        ``.catalog.recipe`` beside it), which is the case on most days: a view names its table's
        partitions by a glob (``<table>/date=*/[!.]*.parquet``: the files the listing finds), not by a
        list that grows every day, so a new day's partitions are in the views as soon as they are
        written. The views change only when a table gets its first partition or loses its last, when
        a table's partitions stop sharing one schema (or share one again), or when the code's tables
        change. A table whose partitions all have one schema (``_schemas.json``, recorded at write; a
        partition from before the record is read once here and recorded) is read as such; a table
        holding partitions of an older schema is read by column name (``union_by_name``). ``force``:
        rebuild whatever the digest says (a catalog found stale by :meth:`connect_readonly`)."""
        self.root.mkdir(parents=True, exist_ok=True)
        target = self.root / CATALOG
        stamp = self.root / CATALOG_RECIPE
        with self.lock():
            recipe = self._catalog_recipe()
            # the DuckDB version too: a catalog file is DuckDB's storage format
            digest = hashlib.sha256(json.dumps([duckdb.__version__, recipe]).encode()).hexdigest()
            with contextlib.suppress(OSError):
                if not force and target.is_file() and stamp.read_text().strip() == digest:
                    return target
            fd, tmp = tempfile.mkstemp(prefix=".tmp-catalog-", suffix=".duckdb", dir=self.root)
            os.close(fd)
            os.unlink(tmp)
            try:
                con = duckdb.connect(tmp)
                con.execute(f"SET file_search_path={_sql_str(str(self.root))}")   # views bind relative paths
                for name, sql, _sid in recipe:
                    if sql is None:
                        empty = schemas.get(name).empty()  # noqa: F841  (referenced by name in the SQL)
                        con.execute(f'CREATE TABLE "{name}" AS SELECT * FROM empty')
                    else:
                        con.execute(sql)
                con.close()
                os.replace(tmp, target)
                wal = Path(tmp + ".wal")
                if wal.exists():
                    wal.unlink()
            except BaseException:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(tmp)
                raise
            # the digest after the catalog: a crash between the two leaves an old digest, so the next
            # refresh rebuilds; a cache (rebuilt when lost), not fsynced
            atomic_write_bytes(stamp, (digest + "\n").encode(), durable=False)
        return target

    def _catalog_recipe(self) -> list[tuple[str, str | None, str | None]]:
        """[(table, the SQL of its view or None, None or the schema id of an empty table)] in table
        order (an empty table is a ``CREATE TABLE`` of its schema: the id makes a changed schema a
        changed recipe). A view reads its
        table's partitions by a glob matching exactly the files :meth:`_partition_names` lists (names
        not starting with a dot, ``date=*`` folders for a date-partitioned table); a table holding a
        file the glob would not match (none is written so) is viewed by the explicit list instead."""
        out: list = []
        for name, spec in schemas.all_tables().items():
            rels = self._partition_names(name)
            if not rels:
                out.append((name, None, schema_id(spec.schema)))
                continue
            hive = spec.partition == "date"
            pattern = f"{name}/date=*/[!.]*.parquet" if hive else f"{name}/[!.]*.parquet"
            glob_ok = all(r.count(os.sep) == (1 if hive else 0) and (not hive or r.startswith("date="))
                          for r in rels)
            src = _sql_str(pattern) if glob_ok else "[" + ", ".join(_sql_str(name + os.sep + r) for r in rels) + "]"
            # union_by_name reads every file's footer (1.4 s for a year of `runs`): only needed when the
            # partitions were not all written with one schema
            one = len(set(self._schema_ids(name, rels))) == 1
            out.append((name, f'CREATE VIEW "{name}" AS SELECT * FROM read_parquet({src}, '
                              f"hive_partitioning={'true' if hive else 'false'}, "
                              f"union_by_name={'false' if one else 'true'})", None))
        return out

    def connect_readonly(self) -> duckdb.DuckDBPyConnection:
        """The catalog opened read-only where it lies. Its views name the partition files by paths
        relative to the warehouse folder, so a copied or moved warehouse answers queries as long as
        DuckDB resolves them from there: this sets ``file_search_path`` to the folder (the one-line
        re-attach for plain DuckDB: ``SET file_search_path='DIR'``, or start DuckDB inside DIR)."""
        cat = self.root / CATALOG
        if not cat.exists():
            self.refresh_catalog()
        con = duckdb.connect(str(cat), read_only=True)
        # a catalog written before the views were relative names the old folder's absolute files: rebuild
        # it (else queries would read another warehouse's data, or be refused by allowed_directories)
        stale = con.execute("SELECT count(*) FROM duckdb_views() WHERE NOT internal AND "
                            "strpos(sql, '''/') > 0").fetchall()[0][0]   # a path literal starting with /
        if stale:
            con.close()
            with contextlib.suppress(OSError):  # read-only copy: keep the old views (queries then fail clearly)
                self.refresh_catalog(force=True)
            con = duckdb.connect(str(cat), read_only=True)
        con.execute(f"SET file_search_path={_sql_str(str(self.root))}")
        return con

    def quarantine(self, src: Path, reason: str, sha256: str) -> Path:
        """Copy a rejected file to ``quarantine/<sha12>-<name>`` with a ``.reason.txt`` beside it."""
        safe = re.sub(r"[^A-Za-z0-9_.-]", "_", src.name)[:120] or "file"
        dest = self.quarantine_dir / f"{sha256[:12]}-{safe}"
        self.quarantine_dir.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dest)
        atomic_write_bytes(dest.with_name(dest.name + ".reason.txt"), (reason + "\n").encode())
        return dest
