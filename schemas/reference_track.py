"""``reference_track``: the reference ground track(s) the laser is pointed at — ordered geodetic points per
track (WGS84 latitude/longitude in degrees, ellipsoidal height in m) with their Earth-fixed ITRF position
(``ops.geodesy.geodetic_to_ecef``, WGS84 ellipsoid) and, where the source has one, a UTC time tag.

Columns: ``track_id`` (RGT number), ``cycle`` (repeat cycle, null when unknown), ``point_index`` (0-based
order along the track within one source file), ``point_kind`` (``vertex`` a point of the track line;
``time_tag`` a time-tagged point that is not one of the vertices), ``epoch_utc`` / ``epoch_tt_s``
(nullable: the time the sub-satellite point passes, UTC label and TT seconds since J2000.0), ``lat_deg``,
``lon_deg`` (geodetic, east positive), ``h_m`` (ellipsoidal height), ``x_itrf_m``/``y_itrf_m``/
``z_itrf_m``, lineage.

Partition: **none** (a reference track is not a daily product; many have no time tags). The ingest
service stores each source file as its own part file (``src-<sha256[:16]>``), so tracks accumulate;
``part_name`` gives a descriptive alternative (``track_<id>_<sha12>``) that the parsers report in
``ParseResult.meta["part"]``.

The rgtops reference-track CSV format, version 1 (read by ``pipeline/ingest/reftrack_csv.py``, written by
``reftrack_csv.write_csv`` — the demo mission writes this format)::

    # rgtops reference track v1
    # any number of further comment lines starting with '#'
    track_id,epoch_utc,lat_deg,lon_deg,h_m
    1,2026-09-12T21:40:01Z,0.02795892825175546,-0.1318471781239014,0
    1,,0.09196766620341248,-0.1382496846602931,0

- line 1 is exactly ``# rgtops reference track v1``; the column line is exactly ``CSV_COLUMNS``;
- ``track_id``: integer ≥ 0; rows of one track are consecutive, in along-track order;
- ``epoch_utc``: ISO 8601 UTC (``Z`` or no zone; day-of-year ``YYYY-DDDThh:mm:ss`` accepted) or empty;
  within a track the given epochs increase;
- ``lat_deg`` in [-90, 90], ``lon_deg`` in [-180, 360) (stored wrapped to [-180, 180)), ``h_m`` ellipsoidal
  height in metres (empty means 0).
"""
from __future__ import annotations

from schemas.base import F64, I32, STR, TS_UTC, col, lineage_cols, table

CSV_MAGIC = "# rgtops reference track v1"
CSV_COLUMNS = "track_id,epoch_utc,lat_deg,lon_deg,h_m"
POINT_KINDS = ("vertex", "time_tag")

REFERENCE_TRACK = table("reference_track", 1, [
    col("track_id", I32, doc="reference ground track number", nullable=False),
    col("cycle", I32, doc="repeat cycle number (null when the source has none)"),
    col("point_index", I32, doc="0-based order along the track within its source file", nullable=False),
    col("point_kind", STR, doc="vertex | time_tag", nullable=False),
    col("epoch_utc", TS_UTC, scale="UTC", doc="time tag of the point (null when the source has none)"),
    col("epoch_tt_s", F64, "s", scale="TT", doc="the same time tag, TT seconds since J2000.0"),
    col("lat_deg", F64, "deg", frame="WGS84", doc="geodetic latitude", nullable=False),
    col("lon_deg", F64, "deg", frame="WGS84", doc="longitude, east positive, [-180, 180)", nullable=False),
    col("h_m", F64, "m", frame="WGS84", doc="ellipsoidal height", nullable=False),
    col("x_itrf_m", F64, "m", frame="ITRF", doc="Earth-fixed X on the ellipsoid (+h)", nullable=False),
    col("y_itrf_m", F64, "m", frame="ITRF", doc="Earth-fixed Y", nullable=False),
    col("z_itrf_m", F64, "m", frame="ITRF", doc="Earth-fixed Z", nullable=False),
    *lineage_cols(),
], partition="none", doc=__doc__.split("\n\n")[0])


def part_name(track_ids, sha256: str) -> str:
    """Warehouse part file name for one source file's rows: ``track_<id>[-<last>]_<sha12>``."""
    ids = sorted(set(int(t) for t in track_ids))
    span = f"{ids[0]:04d}" if len(ids) == 1 else f"{ids[0]:04d}-{ids[-1]:04d}"
    return f"track_{span}_{sha256[:12]}"
