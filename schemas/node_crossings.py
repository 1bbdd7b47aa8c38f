"""``node_crossings`` and ``ground_track_error``: equator crossings and the ground-track error at them.

``node_crossings`` — one row per crossing of the ITRF equator (z_ITRF = 0) by a satellite's ephemeris
(``ops.nodes.find_nodes``: Hermite/Lagrange interpolant in GCRF, root to 1 µs). ``source`` says which
ephemeris: ``ephemeris`` (ingested GPS/DORIS-derived states) or ``predicted`` (the
``predicted_ephemeris`` table; written for a day only when no ingested ephemeris covers it, so a day
never holds both). ``rev`` counts revolutions (ascending node to ascending node) from the ground-track
grid's reference node; a descending node carries the number of the ascending node before it.
Partition: UTC date of ``epoch_utc``.

``ground_track_error`` — one row per ascending node: TMLA (seed 000, section 3) control mode 2
absolute error against the fixed grid ``lon_ref − rev·DLONG`` and the mode 1 relative error against the
previous node + DLONG, east positive, in degrees and metres along the WGS84 equator.
"""
from schemas.base import F64, I64, STR, TS_UTC, col, table

_ID = [
    col("object_id", STR, doc="satellite id (ephemeris.object_id)", nullable=False),
    col("source", STR, doc="ephemeris | predicted: which ephemeris the crossing was found in", nullable=False),
    col("epoch_utc", TS_UTC, "s", scale="UTC", doc="crossing epoch, UTC label", nullable=False),
    col("epoch_tt_s", F64, scale="TT", doc="crossing epoch, TT seconds since J2000.0", nullable=False),
]

NODE_CROSSINGS = table("node_crossings", 1, [
    *_ID,
    col("direction", STR, doc="ascending | descending", nullable=False),
    col("lon_deg", F64, frame="ITRF", doc="ITRF longitude, [-180, 180), east positive", nullable=False),
    col("alt_m", F64, frame="ITRF", doc="geodetic height above the WGS84 ellipsoid"),
    col("rev", I64, doc="revolution number from the grid reference node"),
    col("x_m", F64, frame="GCRF", doc="position at the node, GCRF"),
    col("y_m", F64, frame="GCRF"),
    col("z_m", F64, frame="GCRF"),
    col("vx_mps", F64, frame="GCRF", doc="velocity at the node, GCRF"),
    col("vy_mps", F64, frame="GCRF"),
    col("vz_mps", F64, frame="GCRF"),
    col("interpolation", STR, doc="hermite | lagrange (ops.interpolation)"),
], partition="date", doc=__doc__)

GROUND_TRACK_ERROR = table("ground_track_error", 1, [
    *_ID,
    col("rev", I64, doc="revolution number from the grid reference node", nullable=False),
    col("lon_deg", F64, frame="ITRF", doc="ascending-node ITRF longitude"),
    col("grid_lon_deg", F64, frame="ITRF", doc="fixed-grid longitude lon_ref − rev·DLONG, wrapped"),
    col("error_deg", F64, doc="TMLA mode 2 absolute error lon − grid_lon, east positive"),
    col("error_m", F64, doc="absolute error along the WGS84 equator, east positive"),
    col("rel_error_deg", F64, doc="TMLA mode 1 relative error lon_k − lon_{k−1} + DLONG (null if no previous rev)"),
    col("rel_error_m", F64, doc="relative error along the WGS84 equator"),
    col("dlong_deg", F64, doc="DLONG used: westward node shift per revolution"),
    col("lon_ref_deg", F64, frame="ITRF", doc="grid reference longitude (rev 0)"),
    col("reference_epoch_utc", TS_UTC, "s", scale="UTC", doc="epoch of the grid reference node"),
], partition="date", doc=__doc__)
