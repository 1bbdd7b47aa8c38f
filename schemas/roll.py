"""``roll_profile`` (the 1 Hz roll truth) and ``roll_polynomials`` (the fitted sets), pointing (issue 4).

``roll_profile``: one row per epoch of the predicted ephemeris at the [pointing] step: ``roll_arcsec`` is
the GLAS roll β about X_o (seed 002 steps 1-7; positive tilts the boresight toward −Y_o, the orbit-normal
side: boresight = cos β · n − sin β · Y_o, DESIGN.md), the target g* on the reference track (geodetic
WGS84 latitude/longitude/ellipsoidal height, and its ITRF position), ``status`` (``ok``, ``no_track``,
``track_gap``, ``roll_limit``; only ``ok`` rows carry a roll), ``track_index`` the fractional index of g*
along the day's reference-track point list. Partitioned by UTC date.

``roll_polynomials``: one row per segment of the set: start/end (UTC labels and TT seconds),
``duration_s``, ``order``, ``basis`` (``CHEBYSHEV`` or ``POWER_TAU`` on τ = 2 (t − start)/duration − 1),
``coefficients_arcsec`` (degree 0..order), and the fit's deviation from the 1 Hz truth on the segment
(``rms_error_arcsec``, ``max_error_arcsec``, ``n_samples``), ``scheme`` (``fixed`` | ``adaptive``),
``fit_method`` (``minimax`` | ``lsq``). Partitioned by UTC date.
"""
from __future__ import annotations

import pyarrow as pa

from schemas.base import F64, I32, STR, TS_UTC, col, table

ROLL_STATUSES = ("ok", "no_track", "track_gap", "roll_limit")

ROLL_PROFILE = table("roll_profile", 1, [
    col("epoch_utc", TS_UTC, "s", scale="UTC", doc="epoch as a UTC calendar label", nullable=False),
    col("epoch_tt_s", F64, scale="TT", doc="epoch, TT seconds since J2000.0", nullable=False),
    col("roll_arcsec", F64, doc="GLAS roll about X_o (null unless status = ok)"),
    col("target_lat_deg", F64, frame="WGS84", doc="geodetic latitude of the target g*"),
    col("target_lon_deg", F64, frame="WGS84", doc="longitude of g*, east positive, [-180, 180)"),
    col("target_h_m", F64, frame="WGS84", doc="ellipsoidal height of g* (topography)"),
    col("target_x_itrf_m", F64, frame="ITRF", doc="g* Earth-fixed X"),
    col("target_y_itrf_m", F64, frame="ITRF", doc="g* Earth-fixed Y"),
    col("target_z_itrf_m", F64, frame="ITRF", doc="g* Earth-fixed Z"),
    col("status", STR, doc="ok | no_track | track_gap | roll_limit", nullable=False),
    col("track_index", F64, "1", doc="fractional index of g* along the reference-track points used"),
], partition="date", doc=__doc__)

ROLL_POLYNOMIALS = table("roll_polynomials", 1, [
    col("segment", I32, doc="0-based, consecutive", nullable=False),
    col("start_utc", TS_UTC, "s", scale="UTC", doc="segment start (time tag), UTC label", nullable=False),
    col("end_utc", TS_UTC, "s", scale="UTC", doc="segment end, UTC label", nullable=False),
    col("start_tt_s", F64, scale="TT", doc="segment start, TT seconds since J2000.0", nullable=False),
    col("end_tt_s", F64, scale="TT", doc="segment end, TT seconds since J2000.0", nullable=False),
    col("duration_s", F64, doc="segment length", nullable=False),
    col("order", I32, doc="polynomial order (degree)", nullable=False),
    col("basis", STR, doc="CHEBYSHEV | POWER_TAU, on tau = 2 (t - start)/duration - 1", nullable=False),
    col("coefficients_arcsec", pa.list_(pa.float64()), "arcsec", doc="coefficients, degree 0..order",
        nullable=False),
    col("rms_error_arcsec", F64, doc="RMS deviation from the 1 Hz truth on the segment"),
    col("max_error_arcsec", F64, doc="maximum deviation from the 1 Hz truth on the segment"),
    col("n_samples", I32, doc="truth samples on the segment"),
    col("scheme", STR, doc="fixed | adaptive"),
    col("fit_method", STR, doc="minimax | lsq"),
], partition="date", doc=__doc__)
