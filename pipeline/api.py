"""The engineer's desk: a small Python API over a warehouse, for notebooks (pandas DataFrames with units).

Everything here goes through the project's own mechanisms, never a second copy of them:

- :func:`connect` — the catalog opened read-only (:meth:`Warehouse.connect_readonly`), with the rules
  of ``rgtops sql`` (:mod:`pipeline.sql`): every statement is checked before it runs (exactly one
  SELECT/EXPLAIN; the partitions of every table it names, and every file it names by path, pass their
  checksums), file access is limited to the warehouse folder, external access is off and the
  configuration is locked. No statement can write the catalog or a file.
- :func:`table` — one table, or a UTC date range of it, read through :meth:`Warehouse.read` (checksums
  verified) as a ``pandas.DataFrame``; the units, frames and time scales of the schema's field metadata
  (``schemas/``) are in ``df.attrs["units"]``, ``["frames"]``, ``["time_scales"]``.
- :func:`run_stage`, :func:`run_day` — the daily batch through :func:`pipeline.runner.run_batch`, the
  code path of ``rgtops run`` (fingerprints, skips, the ``runs`` record, the batch lock).
- :func:`load_product` — a rendered product parsed back by the project's parsers (roll polynomial
  load: :func:`products.uplink.roll.parse_roll_load`; quaternion load:
  :func:`products.uplink.quaternion.parse_quaternion_load`; AEM: :func:`products.ccsds.aem.parse_aem`;
  OEM: the ingest parser :mod:`pipeline.ingest.oem`) as a DataFrame with units.

Times: ``*_tt_s`` are TT seconds since J2000.0, ``*_utc`` UTC labels. Quaternions scalar last,
``q_B_A`` in the Shuster/CCSDS sense (DESIGN.md).
"""
from __future__ import annotations

import datetime as _dt
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from pipeline import runner
from pipeline import sql as _sql
from pipeline.warehouse import Warehouse, not_a_warehouse
from schemas import base as schemas

__all__ = ["connect", "table", "run_stage", "run_day", "load_product", "units_of", "DeskConnection"]


def _existing(warehouse: str | os.PathLike) -> Warehouse:
    """The warehouse at ``warehouse``, refused with ``FileNotFoundError`` saying why when the folder is
    not one (as ``rgtops sql`` refuses it: a typo is not an empty warehouse)."""
    wh = Warehouse(warehouse)
    why = not_a_warehouse(wh.root)
    if why:
        raise FileNotFoundError(f"{wh.root}: {why}")
    return wh


class DeskConnection:
    """A read-only DuckDB connection to a warehouse's catalog: every table is a view (``tables()``).

    ``sql(query)`` / ``query(query)`` return a ``duckdb.DuckDBPyRelation`` (``.df()`` → pandas,
    ``.arrow()``, ``.fetchall()``); ``execute(query, parameters)`` returns the DuckDB connection's
    result (``.df()``, ``.fetchall()``). Each statement is checked as ``rgtops sql`` checks it before it
    runs; a refused one raises ``ValueError`` (or :class:`pipeline.sql.CorruptTableError`). The underlying
    connection is not handed out, so no unchecked statement reaches it."""

    def __init__(self, warehouse: str | os.PathLike):
        self.warehouse = _existing(warehouse)
        self._con = self.warehouse.connect_readonly()
        _sql.lock_down(self._con, self.warehouse)

    def sql(self, query: str):
        _sql.check_query(self._con, self.warehouse, query)
        return self._con.sql(query)

    query = sql

    def execute(self, query: str, parameters=None):
        _sql.check_query(self._con, self.warehouse, query)
        return self._con.execute(query, parameters) if parameters is not None else self._con.execute(query)

    def tables(self) -> list[str]:
        """The catalog's table names (one view per table with stored partitions, else an empty table)."""
        return sorted(r[0] for r in self._con.execute(
            "SELECT table_name FROM information_schema.tables WHERE table_schema = 'main'").fetchall())

    def close(self) -> None:
        self._con.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def connect(warehouse: str | os.PathLike = "warehouse") -> DeskConnection:
    """Open ``warehouse`` read-only (see :class:`DeskConnection`)."""
    return DeskConnection(warehouse)


def units_of(schema: pa.Schema) -> dict[str, dict[str, str]]:
    """{"units": {column: unit}, "frames": {column: frame}, "time_scales": {column: scale}} from the
    field metadata written by ``schemas.base.col``."""
    out = {"units": {}, "frames": {}, "time_scales": {}}
    for f in schema:
        meta = {k.decode(): v.decode() for k, v in (f.metadata or {}).items()}
        out["units"][f.name] = meta.get("unit", _suffix_unit(f.name))
        if "frame" in meta:
            out["frames"][f.name] = meta["frame"]
        if "time_scale" in meta:
            out["time_scales"][f.name] = meta["time_scale"]
    return out


def _suffix_unit(name: str) -> str:
    if name.endswith("_utc"):           # a UTC calendar label, 's' as in the schemas' epoch_utc columns
        return "s"
    for suf, unit in sorted(schemas.UNIT_SUFFIXES.items(), key=lambda kv: -len(kv[0])):
        if name.endswith(suf):
            return unit
    return schemas.UNITLESS


def _frame(t: pa.Table, attrs: dict | None = None) -> pd.DataFrame:
    df = t.to_pandas()
    df.attrs.update(units_of(t.schema))
    df.attrs.update(attrs or {})
    return df


def _day(x, what: str) -> str | None:
    if x is None:
        return None
    if isinstance(x, _dt.datetime):
        return x.astimezone(_dt.timezone.utc).date().isoformat() if x.tzinfo else x.date().isoformat()
    if isinstance(x, _dt.date):
        return x.isoformat()
    try:
        return _dt.date.fromisoformat(str(x)[:10]).isoformat()
    except ValueError:
        raise ValueError(f"{what}: expected a UTC date YYYY-MM-DD, got {x!r}") from None


def table(warehouse: str | os.PathLike, name: str, start=None, end=None, columns: list[str] | None = None
          ) -> pd.DataFrame:
    """Table ``name`` (optionally the UTC days ``start``..``end``, both inclusive; dates, datetimes or
    'YYYY-MM-DD') as a DataFrame. Date-partitioned tables read only the partitions in range; the others
    (``runs`` is per date too; ``ingest_log``, ...) are filtered on their ``date`` column when they have
    one. Checksums are verified (:meth:`Warehouse.read`). ``df.attrs``: ``table``, ``schema_version``,
    ``units``, ``frames``, ``time_scales``."""
    spec = schemas.get(name)          # KeyError-like ValueError for an unknown table, from the registry
    wh = _existing(warehouse)
    lo, hi = _day(start, "start"), _day(end, "end")
    if spec.partition == "date":
        dates = [d for d in wh.dates(name) if (lo is None or d >= lo) and (hi is None or d <= hi)]
        t = wh.read(name, dates)
    else:
        t = wh.read(name)
        if lo or hi:
            if "date" not in t.column_names:
                raise ValueError(f"table {name} has no date column: read it without start/end")
            d = np.array([str(x)[:10] for x in t.column("date").to_pylist()])
            keep = np.ones(t.num_rows, bool)
            if lo:
                keep &= d >= lo
            if hi:
                keep &= d <= hi
            t = t.filter(pa.array(keep))
    if columns is not None:
        t = t.select(columns)
    return _frame(t, {"table": name, "schema_version": spec.version})


def _outcomes_frame(outcomes) -> pd.DataFrame:
    df = pd.DataFrame([dict(date=o.date, stage=o.stage, status=o.status, reason=o.reason, message=o.message,
                            duration_s=o.duration_s, rows=o.rows) for o in outcomes],
                      columns=["date", "stage", "status", "reason", "message", "duration_s", "rows"])
    df.attrs["units"] = {"duration_s": "s"}
    return df


def _config(mission, sets) -> dict:
    from pipeline import config as cfgmod

    if isinstance(mission, dict):
        return mission
    return cfgmod.load_mission(mission, list(sets or []))


def run_day(warehouse: str | os.PathLike, date, mission=None, sets=(), *, through=None, force: bool = False,
            stages: list[str] | None = None, stage_jobs: int | None = None) -> pd.DataFrame:
    """The daily batch for ``date`` (through ``through``) exactly as ``rgtops run --date D [--through E]
    [--mission FILE] [--set k=v] [--stage S] [--force] [--stage-jobs N]`` runs it
    (:func:`pipeline.runner.run_batch`).
    ``mission``: a TOML path, None for the default mission, or an already loaded config dict.
    Returns one row per (date, stage): status, reason, message, duration_s, rows."""
    for s in stages or []:
        if s not in runner.STAGES:
            raise ValueError(f"unknown stage {s!r}; one of {', '.join(runner.STAGES)}")
    cfg = _config(mission, sets)
    dates = runner.dates_between(_day(date, "date"), _day(through, "through"))
    return _outcomes_frame(runner.run_batch(warehouse, dates, cfg, force=force, stages=stages, stage_jobs=stage_jobs))


def run_stage(warehouse: str | os.PathLike, stage: str, date, mission=None, sets=(), *, force: bool = False
              ) -> pd.DataFrame:
    """One stage for one date (``rgtops run --date D --stage S``); see :func:`run_day`."""
    return run_day(warehouse, date, mission, sets, force=force, stages=[stage])


# ---------------------------------------------------------------------------------------- products
def _header_attrs(h) -> dict:
    return {k: str(v) for k, v in vars(h).items()} if hasattr(h, "__dict__") else \
        {k: str(getattr(h, k)) for k in h.__dataclass_fields__}


def _roll_frame(text: bytes, name: str) -> pd.DataFrame:
    from products.uplink.roll import parse_roll_load
    from ops import timescales as ts

    load = parse_roll_load(text, name)
    width = max((s.order for s in load.segments), default=-1) + 1
    start = np.array([s.start_tt_s for s in load.segments], float)
    dur = np.array([s.duration_s for s in load.segments], float)
    data = {"segment": np.arange(len(load.segments), dtype=np.int64),
            "start_utc": ts.tt_s_to_utc(start) if start.size else np.array([], "datetime64[ns]"),
            "start_tt_s": start, "end_tt_s": start + dur, "duration_s": dur,
            "order": np.array([s.order for s in load.segments], np.int64),
            "basis": [s.basis for s in load.segments]}
    for k in range(width):
        data[f"c{k}_arcsec"] = [s.coefs[k] if k <= s.order else 0.0 for s in load.segments]
    t = pa.table(data)
    return _frame(t, {"product": "roll_load", "header": _header_attrs(load.header),
                      "time_scales": {"start_utc": "UTC", "start_tt_s": "TT", "end_tt_s": "TT"}})


def _quaternion_frame(text: bytes, name: str) -> pd.DataFrame:
    from products.uplink.quaternion import parse_quaternion_load
    from ops import timescales as ts

    p = parse_quaternion_load(text, name)
    ep = p["epochs_utc"]
    t = pa.table({"epoch_utc": ep, "epoch_tt_s": ts.utc_to_tt_s(ep) if ep.size else np.zeros(0),
                  "q_x": p["q"][:, 0], "q_y": p["q"][:, 1], "q_z": p["q"][:, 2], "q_w": p["q"][:, 3],
                  "mode": list(p["mode"])})
    df = _frame(t, {"product": "quaternion_load", "header": _header_attrs(p["header"]), "crc32": p["crc32"],
                    "quaternion": "q_B_GCRF, scalar last (Shuster/CCSDS)",
                    "time_scales": {"epoch_utc": "UTC", "epoch_tt_s": "TT"}})
    return df


def _aem_frame(text: bytes, name: str) -> pd.DataFrame:
    from products.ccsds.aem import parse_aem
    from ops import timescales as ts

    aem = parse_aem(text, name)
    parts, frames_ = [], set()
    for k, seg in enumerate(aem.segments):
        scale = seg.metadata.get("TIME_SYSTEM", "UTC")
        q = seg.quaternions_a2b()
        lab = np.asarray(seg.epochs_utc, "datetime64[ns]")
        tt = ts.labels_to_tt_s(lab, scale) if lab.size else np.zeros(0)
        parts.append(pa.table({"segment": np.full(lab.size, k, np.int64),
                               "epoch_utc": ts.tt_s_to_utc(tt) if lab.size else lab, "epoch_tt_s": tt,
                               "q_x": q[:, 0], "q_y": q[:, 1], "q_z": q[:, 2], "q_w": q[:, 3]}))
        frames_.add((seg.metadata.get("REF_FRAME_A"), seg.metadata.get("REF_FRAME_B")))
    t = pa.concat_tables(parts) if parts else pa.table({"segment": pa.array([], pa.int64())})
    a_b = sorted(frames_)
    return _frame(t, {"product": "aem", "header": dict(aem.header),
                      "metadata": [dict(s.metadata) for s in aem.segments],
                      "quaternion": "q_B_A (REF_FRAME_A -> REF_FRAME_B), scalar last (Shuster/CCSDS)",
                      "ref_frames": a_b, "time_scales": {"epoch_utc": "UTC", "epoch_tt_s": "TT"}})


def _oem_frame(path: Path) -> pd.DataFrame:
    from pipeline.ingest.base import IngestOptions
    from pipeline.ingest.service import parse_bytes

    _, res = parse_bytes(path.read_bytes(), path.name, str(path), IngestOptions())
    t = res.tables.get("ephemeris")
    if t is None:
        raise ValueError(f"{path.name}: no ephemeris rows")
    t = schemas.get("ephemeris").conform(t)
    return _frame(t, {"product": "oem", "object_id": res.object_id})


def load_product(path: str | os.PathLike) -> pd.DataFrame:
    """A rendered product parsed back by the project's own parser, as a DataFrame with units
    (``df.attrs["units"]``, ``["header"]`` for loads and AEMs). The kind comes from the file name as in
    ``products.verify.KINDS``: ``roll_*.load`` (one row per segment: start, duration, order, basis,
    Chebyshev/power coefficients ``c{k}_arcsec``), ``quaternions_*.load`` and ``*.aem`` (one row per
    epoch, q scalar last), ``*.oem`` (the ``ephemeris`` table's columns: GCRF and ITRF states, m and
    m/s). A malformed file raises the parser's error naming the line."""
    from products.verify import classify

    p = Path(path)
    kind = classify(p.name)
    kind = kind[0] if kind else None
    if kind == "roll_load":
        return _roll_frame(p.read_bytes(), p.name)
    if kind == "quaternion_load":
        return _quaternion_frame(p.read_bytes(), p.name)
    if kind == "aem":
        return _aem_frame(p.read_bytes(), p.name)
    if kind == "oem":
        return _oem_frame(p)
    raise ValueError(f"{p.name}: load_product reads roll_*.load, quaternions_*.load, *.aem and *.oem "
                     f"(got kind {kind or 'unknown'})")
