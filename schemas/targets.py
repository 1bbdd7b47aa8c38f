"""The target-of-opportunity request file (input format, read by ``pipeline/ingest/targets.py``).

A CSV text file (UTF-8, comma separated, LF or CRLF line ends). Lines starting with ``#`` and blank
lines are comments. The first other line is the header and must list exactly these columns, in this
order (units in the names; times ISO 8601 UTC with ``Z``)::

    name,lat_deg,lon_deg,h_m,earliest_utc,latest_utc
    # name: 1-64 characters [A-Za-z0-9_.-]; lat_deg geodetic WGS84 latitude in [-90, 90];
    # lon_deg east longitude in [-180, 360); h_m height above the WGS84 ellipsoid in [-500, 9000];
    # earliest_utc <= latest_utc: the window in which a pass may be used.
    Greenland_Summit,72.5796,-38.4592,3216.0,2025-10-01T00:00:00Z,2025-10-02T00:00:00Z

Names must be unique within a file. Parsed into the ``target_requests`` table below (kept for lineage
and reports; the attitude stage reads the file named by [attitude] targets_file).
"""
from schemas.base import F64, I64, STR, TS_UTC, col, table

COLUMNS = ("name", "lat_deg", "lon_deg", "h_m", "earliest_utc", "latest_utc")
NAME_PATTERN = r"[A-Za-z0-9_.\-]{1,64}"
H_RANGE_M = (-500.0, 9000.0)

TARGET_REQUESTS = table("target_requests", 1, [
    col("name", STR, doc="target name", nullable=False),
    col("lat_deg", F64, doc="geodetic latitude, WGS84"),
    col("lon_deg", F64, doc="east longitude, [-180, 180)"),
    col("h_m", F64, doc="height above the WGS84 ellipsoid"),
    col("earliest_utc", TS_UTC, "s", scale="UTC", doc="start of the window"),
    col("latest_utc", TS_UTC, "s", scale="UTC", doc="end of the window"),
    col("source_line", I64, doc="1-based line in the request file"),
    col("source_file", STR, doc="request file name"),
], partition="none", doc=__doc__)
