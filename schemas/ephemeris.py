"""``ephemeris``: ingested (GPS/DORIS/SLR-derived or published) spacecraft states, one row per object and epoch.

Normalised to GCRF (``x_m`` .. ``vz_mps``, IAU 2006/2000A CIO-based, IERS EOP: :mod:`ops.frames`), with the
Earth-fixed ITRF state kept too (``x_itrf_m`` .. ``vz_itrf_mps``; for SP3/CPF/Earth-fixed CSV files these
are the file's own numbers, converted to m and m/s). Epochs: ``epoch_tt_s`` (TT seconds since J2000.0, the
internal scale) and ``epoch_utc`` (UTC label, for people and partitions). ``orig_frame`` and
``orig_time_scale`` record what the file said (e.g. ``IGS14``/``GPS``, ``EME2000``/``UTC``).
Accelerations (CCSDS OEM optional ``X_DDOT``..) are kept as given, converted to m/s², in ``orig_frame``.
Partitioned by UTC date of ``epoch_utc``; one part file per source file (``src-<sha256[:16]>``).
"""
from schemas.base import BOOL, F64, I32, I64, STR, TS_UTC, col, lineage_cols, table

FIELDS = [
    col("object_id", STR, doc="satellite identifier (SP3 id such as L74, OEM OBJECT_ID, CPF/CSV --satellite)",
        nullable=False),
    col("epoch_utc", TS_UTC, "s", scale="UTC", doc="epoch as a UTC calendar label", nullable=False),
    col("epoch_tt_s", F64, scale="TT", doc="epoch, TT seconds since J2000.0", nullable=False),
    col("x_m", F64, frame="GCRF", doc="position x, GCRF"),
    col("y_m", F64, frame="GCRF", doc="position y, GCRF"),
    col("z_m", F64, frame="GCRF", doc="position z, GCRF"),
    col("vx_mps", F64, frame="GCRF", doc="velocity x, GCRF"),
    col("vy_mps", F64, frame="GCRF", doc="velocity y, GCRF"),
    col("vz_mps", F64, frame="GCRF", doc="velocity z, GCRF"),
    col("x_itrf_m", F64, frame="ITRF", doc="position x, ITRF (Earth-fixed)"),
    col("y_itrf_m", F64, frame="ITRF", doc="position y, ITRF"),
    col("z_itrf_m", F64, frame="ITRF", doc="position z, ITRF"),
    col("vx_itrf_mps", F64, frame="ITRF", doc="velocity x relative to the rotating ITRF"),
    col("vy_itrf_mps", F64, frame="ITRF", doc="velocity y relative to the rotating ITRF"),
    col("vz_itrf_mps", F64, frame="ITRF", doc="velocity z relative to the rotating ITRF"),
    col("ax_orig_mps2", F64, doc="acceleration x as given by the file, in orig_frame (null if absent)"),
    col("ay_orig_mps2", F64, doc="acceleration y as given, orig_frame"),
    col("az_orig_mps2", F64, doc="acceleration z as given, orig_frame"),
    col("velocity_derived", BOOL, doc="true when the file had no velocities and they were derived "
        "(CPF: derivative of a local 8-point Lagrange interpolant of the positions)"),
    col("maneuver_flag", BOOL, doc="SP3-c/d orbit-maneuver flag (P record column 79 'M'): an orbit maneuver "
        "occurred after the previous epoch or at this one; null where the format has no such flag"),
    col("orig_frame", STR, doc="frame named by the file (e.g. IGS14, ITRF, EME2000, ICRF)"),
    col("orig_time_scale", STR, doc="time system named by the file (GPS, TAI, UTC, ...)"),
    col("orig_center", STR, doc="central body named by the file (always EARTH once accepted)"),
    col("format", STR, doc="ingest format (sp3, oem_kvn, oem_xml, csv_ephem, cpf)"),
    col("segment_index", I32, doc="0-based OEM segment; 0 for single-segment formats"),
    col("source_line", I64, doc="1-based line of the record in the source file (XML: line of <EPOCH>)"),
    *lineage_cols(),
]

EPHEMERIS = table("ephemeris", 1, FIELDS, partition="date", doc=__doc__)
