"""``oem_covariance``: CCSDS OEM covariance blocks (CCSDS 502.0-B-3 §5.2.5), one row per matrix.

The 21 lower-triangular elements of the 6x6 position/velocity covariance, converted from km², km²/s,
km²/s² to m², m²/s, m²/s², in ``cov_ref_frame`` (the block's COV_REF_FRAME, else the segment's REF_FRAME;
RTN/RSW matrices stay in that local frame). Column ``cov_<row>_<col>_<unit>``, e.g. ``cov_vx_x_m2ps``.
Partitioned by the UTC date of the matrix epoch.
"""
from schemas.base import F64, I32, STR, TS_UTC, col, lineage_cols, table

_NAMES = ["x", "y", "z", "vx", "vy", "vz"]
_UNIT = {0: ("m^2", "m2"), 1: ("m^2/s", "m2ps"), 2: ("m^2/s^2", "m2ps2")}


def cov_name(i: int, j: int) -> str:
    """Column of element (i, j), 0-based, i >= j: e.g. ``cov_vx_x_m2ps``."""
    kind = (i >= 3) + (j >= 3)
    return f"cov_{_NAMES[i]}_{_NAMES[j]}_{_UNIT[kind][1]}"


def _cov_fields():
    out = []
    for i in range(6):
        for j in range(i + 1):
            kind = (i >= 3) + (j >= 3)
            out.append(col(cov_name(i, j), F64, _UNIT[kind][0], doc=f"cov({_NAMES[i]}, {_NAMES[j]})"))
    return out


COV_ELEMENTS = [cov_name(i, j) for i in range(6) for j in range(i + 1)]

OEM_COVARIANCE = table("oem_covariance", 1, [
    col("object_id", STR, nullable=False),
    col("epoch_utc", TS_UTC, "s", scale="UTC", nullable=False),
    col("epoch_tt_s", F64, scale="TT", nullable=False),
    col("cov_ref_frame", STR, doc="COV_REF_FRAME or the segment REF_FRAME"),
    col("segment_index", I32),
    *_cov_fields(),
    *lineage_cols(),
], partition="date", doc=__doc__)
