"""The ingest service: files in, warehouse rows out, one ``ingest_log`` row per attempt, all-or-nothing per file.

For each path, :func:`ingest_files`

1. reads the bytes and their sha256; if that sha256 was already ``accepted`` in ``ingest_log`` *with the same
   selection* (what was taken from it: ``--satellite`` and ``--profile``, :func:`selection_key`, recorded in
   ``ingest_log.selection``) the file is a no-op for every data table (status ``duplicate``, only a log row
   is added); the same multi-object SP3 ingested with ``--satellite G01`` and then ``--satellite G02``
   stores both;
2. detects the format from the content (:func:`pipeline.ingest.registry.detect_format`);
3. parses it (``parse`` never writes) and conforms every destination table to its schema — any failure so
   far, an :class:`~pipeline.ingest.base.IngestError` or any other exception (turned into a reason naming
   the file, and the line when known), rejects the file;
4. on success writes the rows of each destination table, split by UTC date (the table's first timestamp/
   date column, or ``ParseResult.meta["date_column"][table]``), one part file per source file and
   selection named ``src-<sha256[:16]>`` (no selection) or ``src-<sha256[:16]>-<sha256(selection)[:8]>``
   so that several files, and several selections of one file, can share a date; then the ``ingest_log`` row;
5. on rejection copies the file to ``quarantine/`` (:meth:`Warehouse.quarantine`) and writes only the
   ``ingest_log`` row (``rejected``, reason, line): every other table stays byte-identical.

Then it continues with the next file; the catalog is refreshed once at the end. The caller (``rgtops
ingest``) exits non-zero if any file was rejected.
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import json
import re
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from pipeline.ephemeris_io import EphemerisArrays, arrays_from_table
from pipeline.ingest import registry
from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile
from schemas import base as schemas


@dataclass
class IngestOutcome:
    path: str
    name: str
    sha256: str
    status: str                      # accepted | rejected | duplicate
    format: str | None = None
    rows: int = 0
    reason: str | None = None
    line: int = 0
    warnings: list[str] = field(default_factory=list)
    object_ids: list[str] = field(default_factory=list)
    tables: list[str] = field(default_factory=list)
    quarantine_path: str | None = None
    time_start_utc: object | None = None
    time_end_utc: object | None = None


def _now_utc() -> np.datetime64:
    return np.datetime64(_dt.datetime.now(_dt.timezone.utc).replace(tzinfo=None), "ns")


def ingest_log_table(warehouse) -> pa.Table:
    """The whole ``ingest_log`` through the warehouse's per-partition read cache (``read(cache=True)``):
    a long backfill reads its hundreds of partitions once per process, and a changed or re-recorded
    partition is read (and verified) again."""
    return warehouse.read("ingest_log", cache=True)


def ingest_log_tail(warehouse, n: int) -> pa.Table:
    """The last ``n`` rows of :func:`ingest_log_table` (the log's part files in listing order, their
    rows in file order), reading part files from the last one back until ``n`` rows are in hand: the
    daily page shows the last 20 entries of a log that holds a row for every file ever ingested."""
    parts, rows = [], 0
    for p in reversed(warehouse.files("ingest_log")):
        if rows >= n:
            break
        t = warehouse.read_file("ingest_log", p)
        parts.append(t)
        rows += t.num_rows
    if not parts:
        return schemas.get("ingest_log").empty()
    t = pa.concat_tables(parts[::-1])
    return t.slice(max(0, t.num_rows - n))


def selection_key(options: IngestOptions | None) -> str:
    """What an ingest takes from a file besides its bytes: ``satellite=ID;profile=NAME`` (the parts
    given, in that order; ``""`` when neither). Part of the dedupe key and of the part-file name."""
    if options is None:
        return ""
    parts = [f"{k}={v}" for k, v in (("satellite", options.satellite), ("profile", options.profile)) if v]
    return ";".join(parts)


_LOG_PART_RE = re.compile(r"^log-\d{8}T\d+-([0-9a-f]{12})-[a-z_]+\.parquet$")


def _log_parts_of(warehouse, shas) -> pa.Table:
    """The ``ingest_log`` rows of the given sha256s: only the part files whose name carries one of their
    12-hex prefixes (``log-<stamp>-<sha12>-<status>``, the writer's form below) are read, plus any part
    whose name has another form; then filtered on the full sha256 (the same rows as the whole log's)."""
    want = {str(s)[:12] for s in shas}
    parts = []
    for p in warehouse.files("ingest_log"):
        m = _LOG_PART_RE.match(p.name)
        if m is None or m.group(1) in want:
            parts.append(warehouse.read_file("ingest_log", p))
    if not parts:
        return schemas.get("ingest_log").empty()
    t = pa.concat_tables(parts)
    full = set(map(str, shas))
    return t.filter(pa.array([s in full for s in t.column("sha256").to_pylist()], pa.bool_()))


def _accepted_shas(warehouse, by_selection: bool = False, shas=None) -> dict:
    """sha256 → latest ingested_at_utc of its accepted rows; with ``by_selection`` keyed on
    (sha256, selection) (rows logged before the selection was recorded count as selection "").
    ``shas``: only these (:func:`_log_parts_of` reads just their part files); None = the whole log."""
    t = ingest_log_table(warehouse) if shas is None else _log_parts_of(warehouse, shas)
    out: dict = {}
    sel = t.column("selection").to_pylist() if "selection" in t.column_names else [None] * t.num_rows
    for sha, st, at, s in zip(t.column("sha256").to_pylist(), t.column("status").to_pylist(),
                              t.column("ingested_at_utc").to_numpy(zero_copy_only=False), sel):
        if st == "accepted":
            at = np.datetime64(at, "ns")
            key = (sha, s or "") if by_selection else sha
            if key not in out or at > out[key]:
                out[key] = at
    return out


def _date_column(spec, t: pa.Table, meta: dict) -> str | None:
    if spec.partition != "date":
        return None
    override = (meta.get("date_column") or {}).get(spec.name)
    if override:
        return override
    for f in spec.schema:
        if pa.types.is_timestamp(f.type) or pa.types.is_date(f.type):
            return f.name
    raise ValueError(f"table {spec.name} is partitioned by date but has no timestamp/date column")


def _split_by_date(spec, t: pa.Table, meta: dict) -> list[tuple[str | None, pa.Table]]:
    """Conformed rows per partition date, each sorted by (object_id, epoch_tt_s) or the date column."""
    t = spec.conform(t)
    keys = [(k, "ascending") for k in ("object_id", "epoch_tt_s") if k in t.column_names]
    dcol = _date_column(spec, t, meta)
    if dcol is None:
        if keys and t.num_rows:
            t = t.take(pc.sort_indices(t, sort_keys=keys))
        return [(None, t)]
    c = t.column(dcol)
    if pa.types.is_timestamp(c.type):
        days = c.to_numpy(zero_copy_only=False).astype("datetime64[ns]").astype("datetime64[D]")
    else:
        days = c.to_numpy(zero_copy_only=False).astype("datetime64[D]")
    if np.isnat(days).any():
        raise ValueError(f"table {spec.name}: null {dcol} in {int(np.isnat(days).sum())} rows")
    if not keys:
        keys = [(dcol, "ascending")]
    tagged = t.append_column("__day", pa.array(days.astype(np.int64)))
    order = pc.sort_indices(tagged, sort_keys=[("__day", "ascending")] + keys).to_numpy()
    t = t.take(pa.array(order))
    d = days[order]
    cuts = np.concatenate([[0], np.flatnonzero(d[1:] != d[:-1]) + 1, [d.size]])
    return [(str(d[a]), t.slice(int(a), int(b - a))) for a, b in zip(cuts[:-1], cuts[1:])]


def _log_row(o: IngestOutcome, size: int | None, at: np.datetime64, selection: str = "") -> pa.Table:
    ts = pa.timestamp("ns", tz="UTC")

    def tsv(x):
        if x is None:
            return pa.nulls(1, ts)
        return pa.array(np.array([x], dtype="datetime64[ns]"), type=ts)

    span = None
    if o.time_start_utc is not None and o.time_end_utc is not None:
        span = float((np.datetime64(o.time_end_utc, "ns") - np.datetime64(o.time_start_utc, "ns"))
                     / np.timedelta64(1, "ns")) / 1e9
    return pa.table({
        "sha256": [o.sha256], "file_name": [o.name], "file_path": [o.path],
        "size_bytes": pa.array([size], pa.int64()), "format": [o.format], "status": [o.status],
        "rows": pa.array([o.rows], pa.int64()), "tables": [",".join(o.tables) or None],
        "object_ids": [",".join(o.object_ids) or None],
        "time_start_utc": tsv(o.time_start_utc), "time_end_utc": tsv(o.time_end_utc),
        "time_span_s": pa.array([span], pa.float64()),
        "warnings": [json.dumps(o.warnings)], "reason": [o.reason], "line": pa.array([o.line], pa.int64()),
        "quarantine_path": [o.quarantine_path], "ingested_at_utc": tsv(at), "selection": [selection or None],
    })


def _to_py_time(x):
    if x is None:
        return None
    if isinstance(x, _dt.datetime):
        if x.tzinfo is not None:
            x = x.astimezone(_dt.timezone.utc).replace(tzinfo=None)
        return np.datetime64(x, "ns")
    return np.datetime64(x, "ns")


def parse_bytes(data: bytes, name: str, path: str, options: IngestOptions) -> tuple[object, ParseResult]:
    """Detect and parse; returns (format module, result). Raises IngestError for every failure."""
    sha = hashlib.sha256(data).hexdigest()
    src = SourceFile(name=name, path=path, sha256=sha)
    mod = registry.detect_format(data[:registry.HEAD_BYTES], name)
    if mod is None:
        raise IngestError(name, 0, "format not recognised from the content",
                          "one of: " + ", ".join(registry.known_formats()))
    try:
        res = mod.parse(data, src, options)
    except IngestError as exc:
        exc.format = mod.FORMAT
        raise
    except Exception as exc:  # a parser bug or an unforeseen input: still a clear one-line reason
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" (in {Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
        err = IngestError(name, 0, f"{mod.FORMAT} parser failed, line unknown: "
                          f"{type(exc).__name__}: {exc}{where}")
        err.format = mod.FORMAT
        raise err from exc
    return mod, res


def ingest_files(warehouse, paths, options: IngestOptions | None = None) -> list[IngestOutcome]:
    """Ingest each path (see module docstring); returns one outcome per path, in order."""
    options = options or IngestOptions()
    selection = selection_key(options)
    accepted = _accepted_shas(warehouse, by_selection=True)
    outcomes = []
    for p in paths:
        p = Path(p)
        at = _now_utc()
        try:
            data = p.read_bytes()
        except OSError as exc:
            o = IngestOutcome(str(p), p.name, "", "rejected", reason=f"{p.name}: cannot read: {exc.strerror}")
            warehouse.write("ingest_log", _log_row(o, None, at),
                            part=f"log-{str(at).replace(':', '').replace('-', '')}-unreadable", refresh=False)
            outcomes.append(o)
            continue
        sha = hashlib.sha256(data).hexdigest()
        o = IngestOutcome(str(p), p.name, sha, "accepted")
        if (sha, selection) in accepted:
            o.status = "duplicate"
            o.reason = (f"same sha256{' and ' + selection if selection else ''} already accepted at "
                        f"{accepted[(sha, selection)]}Z; nothing written")
        else:
            written: list[tuple[str, str | None, str]] = []
            try:
                mod, res = parse_bytes(data, p.name, str(p), options)
                o.format = res.meta.get("format", mod.FORMAT)
                o.warnings = list(res.warnings)
                plan = []
                for tname, t in sorted(res.tables.items()):
                    if t.num_rows == 0:
                        continue
                    spec = schemas.get(tname)
                    plan += [(tname, d, part) for d, part in _split_by_date(spec, t, res.meta)]
                if not plan:
                    raise IngestError(p.name, 0, "the file holds no rows to store")
                o.tables = sorted({x[0] for x in plan})
                o.rows = sum(x[2].num_rows for x in plan)
                if "ephemeris" in res.tables and res.tables["ephemeris"].num_rows:
                    o.object_ids = sorted(set(res.tables["ephemeris"].column("object_id").to_pylist()))
                elif res.object_id:
                    o.object_ids = [res.object_id]
                o.time_start_utc = _to_py_time(res.time_start_utc)
                o.time_end_utc = _to_py_time(res.time_end_utc)
                part = f"src-{sha[:16]}" + (f"-{hashlib.sha256(selection.encode()).hexdigest()[:8]}"
                                             if selection else "")
                try:
                    for tname, d, tab in plan:
                        warehouse.write(tname, tab, date=d, part=part, refresh=False)
                        written.append((tname, d, part))
                except BaseException:
                    for tname, d, prt in written:  # undo the partial write of this file
                        warehouse.delete_partition(tname, d, prt, refresh=False)
                    raise
            except Exception as exc:
                if not isinstance(exc, IngestError):
                    exc = IngestError(p.name, 0, f"{type(exc).__name__}: {exc}")
                o.status, o.rows, o.tables, o.object_ids = "rejected", 0, [], []
                o.format = o.format or getattr(exc, "format", None)
                o.reason, o.line = str(exc), exc.line
                o.quarantine_path = str(warehouse.quarantine(p, o.reason, sha))
            else:
                accepted[(sha, selection)] = at
        stamp = str(at).replace(":", "").replace("-", "").replace(".", "")
        warehouse.write("ingest_log", _log_row(o, len(data), at, selection),
                        part=f"log-{stamp}-{sha[:12]}-{o.status}",
                        refresh=False)
        outcomes.append(o)
    warehouse.refresh_catalog()
    return outcomes


# ---- reading ephemerides back ----------------------------------------------------------------------

def _select_object(t: pa.Table, satellite: str | None, what: str) -> pa.Table:
    ids = sorted(set(t.column("object_id").to_pylist()))
    if satellite is None:
        if len(ids) != 1:
            raise ValueError(f"{what} holds {len(ids)} objects ({', '.join(ids) or 'none'}); name one")
        satellite = ids[0]
    if satellite not in ids:
        raise ValueError(f"{what}: no ephemeris for {satellite!r}; objects: {', '.join(ids) or 'none'}")
    return t.filter(pc.equal(t.column("object_id"), satellite))


def _dedupe_epochs(t: pa.Table, rank: np.ndarray) -> pa.Table:
    """Keep one row per epoch (to the microsecond): the one with the highest ``rank``; sorted by time."""
    tt = t.column("epoch_tt_s").to_numpy(zero_copy_only=False)
    key = np.round(tt * 1e6).astype(np.int64)
    order = np.lexsort((-rank, key))
    k = key[order]
    first = np.ones(k.size, dtype=bool)
    first[1:] = k[1:] != k[:-1]
    return t.take(pa.array(order[first]))


def read_ephemeris_file(path, satellite: str | None = None, profile: str | None = None) -> EphemerisArrays:
    """Parse an ephemeris file without a warehouse (``rgtops nodes/roll/attitude --ephemeris FILE``).

    Same detection and parsers as ingest; repeated epochs keep the later record in the file.
    Raises :class:`IngestError` for a bad file, ``ValueError`` if the object cannot be chosen."""
    p = Path(path)
    data = p.read_bytes()
    _, res = parse_bytes(data, p.name, str(p), IngestOptions(satellite=satellite, profile=profile))
    t = res.tables.get("ephemeris")
    if t is None or t.num_rows == 0:
        raise IngestError(p.name, 0, "file holds no ephemeris rows")
    t = _select_object(t, satellite, p.name)
    t = _dedupe_epochs(t, np.arange(t.num_rows))
    arr = arrays_from_table(t)
    arr.source.setdefault("path", str(p))
    return arr


def load_ephemeris(warehouse, satellite: str, start_tt_s: float | None = None,
                   end_tt_s: float | None = None) -> EphemerisArrays:
    """Stored states of ``satellite`` in [start_tt_s, end_tt_s] (TT s since J2000.0), sorted by time.

    Several accepted files may hold the same epoch: the row from the most recently ingested file
    (latest ``ingest_log.ingested_at_utc`` of its sha256; ties broken by sha256) wins, per epoch (epochs
    compared to the microsecond). Raises ``ValueError`` when nothing is stored for it."""
    from ops import timescales

    dates = None
    if start_tt_s is not None or end_tt_s is not None:
        have = warehouse.dates("ephemeris")
        lo = str(timescales.tt_s_to_utc(np.array([start_tt_s]))[0].astype("datetime64[D]")) \
            if start_tt_s is not None else None
        hi = str(timescales.tt_s_to_utc(np.array([end_tt_s]))[0].astype("datetime64[D]")) \
            if end_tt_s is not None else None
        dates = [d for d in have if (lo is None or d >= lo) and (hi is None or d <= hi)]
    t = warehouse.read("ephemeris", dates)
    if dates is not None and satellite not in set(t.column("object_id").to_pylist()):
        # not in this window: say where the stored ephemeris is (partition names only, nothing more is read)
        held = f"the warehouse's ephemeris covers {have[0]} to {have[-1]}" if have else "the warehouse holds no ephemeris"
        raise ValueError(f"no stored ephemeris for {satellite!r} in the requested interval "
                         f"{lo or '…'} to {hi or '…'} ({held})")
    t = _select_object(t, satellite, "warehouse")
    tt = t.column("epoch_tt_s").to_numpy(zero_copy_only=False)
    m = np.ones(tt.size, dtype=bool)
    if start_tt_s is not None:
        m &= tt >= start_tt_s
    if end_tt_s is not None:
        m &= tt <= end_tt_s
    t = t.filter(pa.array(m))
    if t.num_rows == 0:
        t_all = tt
        lo_s, hi_s = (timescales.format_iso_utc(timescales.tt_s_to_utc(np.array([x])), 0)[0]
                      for x in (float(t_all.min()), float(t_all.max())))
        raise ValueError(f"no stored ephemeris for {satellite!r} in the requested interval "
                         f"(stored in those days: {lo_s} to {hi_s})")
    shas = t.column("source_sha256").to_pylist()
    when = _accepted_shas(warehouse, shas=set(shas))
    order = sorted(set(shas), key=lambda s: (when.get(s, np.datetime64(0, "ns")), s))
    rank_of = {s: i for i, s in enumerate(order)}
    rank = np.array([rank_of[s] for s in shas])
    t = _dedupe_epochs(t, rank)
    return arrays_from_table(t, satellite)
