"""``ingest_log``: one row per ingest attempt of one file (partition "none", one part per attempt).

``status`` is ``accepted`` (rows written), ``rejected`` (nothing written but this row; the file is in
``quarantine/``) or ``duplicate`` (the same sha256 and selection were already accepted: nothing written but
this row).
``warnings`` is a JSON list of strings. Rows of this table legitimately differ between runs
(``ingested_at_utc``); every other table is a deterministic function of the accepted files.
"""
from schemas.base import F64, I64, STR, TS_UTC, col, table

INGEST_LOG = table("ingest_log", 2, [
    col("sha256", STR, doc="sha256 of the file bytes", nullable=False),
    col("file_name", STR, doc="base name as given", nullable=False),
    col("file_path", STR, doc="path as given on the command line"),
    col("size_bytes", I64, "bytes", doc="file size"),
    col("format", STR, doc="detected format, or null when undetected"),
    col("status", STR, doc="accepted | rejected | duplicate", nullable=False),
    col("rows", I64, doc="rows written over all destination tables"),
    col("tables", STR, doc="comma-separated destination tables"),
    col("object_ids", STR, doc="comma-separated object ids (ephemerides)"),
    col("time_start_utc", TS_UTC, "s", scale="UTC", doc="first epoch in the file"),
    col("time_end_utc", TS_UTC, "s", scale="UTC", doc="last epoch in the file"),
    col("time_span_s", F64, doc="last minus first epoch"),
    col("warnings", STR, doc="JSON list of warning strings"),
    col("reason", STR, doc="why the file was rejected (with file and line)"),
    col("line", I64, doc="1-based line of the rejection (0 when not line-specific)"),
    col("quarantine_path", STR, doc="where the rejected copy is"),
    col("ingested_at_utc", TS_UTC, "s", scale="UTC", doc="wall-clock time of this attempt", nullable=False),
    col("selection", STR, doc="what was taken from the file besides its bytes: 'satellite=ID;profile=NAME' "
        "(the options given; null when none) — with sha256 the dedupe key (v2)"),
], partition="none", doc=__doc__)
