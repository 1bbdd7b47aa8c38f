"""The one mechanism that defines a table: an Arrow schema with units, frames and time scales in metadata.

Every table module in ``schemas/`` calls :func:`table` once per table; every writer and reader looks the
schema up with :func:`get`. A field is declared with :func:`col`; its name carries its unit suffix
(``_m``, ``_mps``, ``_deg``, ``_arcsec``, ``_s``, ``_kg``, ``_sfu`` ...) and its metadata repeats it with
the frame and time scale where they apply.
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass

import pyarrow as pa

_REGISTRY: dict[str, "TableSchema"] = {}

# Suffix → unit, used to check that every numeric field names its unit.
UNIT_SUFFIXES = {
    "_m": "m", "_km": "km", "_mps": "m/s", "_mps2": "m/s^2", "_deg": "deg", "_rad": "rad",
    "_arcsec": "arcsec", "_s": "s", "_kg": "kg", "_sfu": "sfu", "_m2": "m^2", "_kgpm3": "kg/m^3",
    "_n": "N", "_pct": "%", "_percent": "%", "_degps": "deg/s", "_radps": "rad/s", "_m3ps2": "m^3/s^2",
    "_m2": "m^2", "_mpd": "m/day", "_m_per_day": "m/day", "_km_per_rev": "km/rev", "_nt": "nT",
    "_mps_per_s": "m/s^2", "_arcsecps": "arcsec/s",
}
UNITLESS = "1"


@dataclass(frozen=True)
class TableSchema:
    name: str
    version: int
    schema: pa.Schema
    partition: str  # "date" for date=YYYY-MM-DD partitions, "none" for a single partition
    doc: str

    def empty(self) -> pa.Table:
        return self.schema.empty_table()

    def conform(self, t: pa.Table) -> pa.Table:
        """Cast/reorder a table to this schema; missing nullable columns become nulls; extra columns refused."""
        extra = set(t.column_names) - set(self.schema.names)
        if extra:
            raise ValueError(f"table {self.name}: columns not in schema v{self.version}: {sorted(extra)}")
        cols = []
        for f in self.schema:
            if f.name in t.column_names:
                cols.append(t.column(f.name).cast(f.type))
            elif f.nullable:
                cols.append(pa.nulls(t.num_rows, f.type))
            else:
                raise ValueError(f"table {self.name}: missing required column {f.name!r}")
        return pa.Table.from_arrays(cols, schema=self.schema)


def col(name: str, type_: pa.DataType, unit: str | None = None, *, frame: str | None = None,
        scale: str | None = None, doc: str = "", nullable: bool = True) -> pa.Field:
    """A field whose metadata carries unit, frame, time scale and a description."""
    if unit is None:
        unit = next((u for suf, u in sorted(UNIT_SUFFIXES.items(), key=lambda kv: -len(kv[0]))
                     if name.endswith(suf)), UNITLESS)
    meta = {"unit": unit, "doc": doc}
    if frame:
        meta["frame"] = frame
    if scale:
        meta["time_scale"] = scale
    return pa.field(name, type_, nullable=nullable, metadata={k: v.encode() for k, v in meta.items()})


def table(name: str, version: int, fields: list[pa.Field], *, partition: str = "date", doc: str = "") -> TableSchema:
    schema = pa.schema(fields, metadata={b"table": name.encode(), b"schema_version": str(version).encode(),
                                         b"doc": doc.encode()})
    ts = TableSchema(name, version, schema, partition, doc)
    _REGISTRY[name] = ts
    return ts


def _load_all() -> None:
    import schemas

    for mod in pkgutil.iter_modules(schemas.__path__):
        if mod.name not in ("base",) and not mod.name.startswith("_"):
            importlib.import_module(f"schemas.{mod.name}")


def get(name: str) -> TableSchema:
    if name not in _REGISTRY:
        _load_all()
    if name not in _REGISTRY:
        raise KeyError(f"no schema for table {name!r}; known: {', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name]


def all_tables() -> dict[str, TableSchema]:
    _load_all()
    return dict(sorted(_REGISTRY.items()))


# Common column types
TS_UTC = pa.timestamp("ns", tz="UTC")
F64 = pa.float64()
I64 = pa.int64()
I32 = pa.int32()
STR = pa.string()
BOOL = pa.bool_()
DATE = pa.date32()


def lineage_cols() -> list[pa.Field]:
    """The lineage every ingested row keeps: source file name and its sha256."""
    return [col("source_file", STR, doc="file name as ingested"),
            col("source_sha256", STR, doc="sha256 of the source file bytes")]
