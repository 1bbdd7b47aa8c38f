"""``prediction_check``: yesterday's prediction against today's ephemeris, in RTN, per day.

One row per (date D, satellite, horizon): the ``predicted_ephemeris`` issued for D − 1 (propagated from
the fit to the positions before D − 1 00:00) interpolated (Hermite, with velocities) at the epochs of the
ingested ``ephemeris`` in [D − 1 00:00, D − 1 00:00 + horizon_s] — the positions that became available
for day D's batch. Differences are observed − predicted, in the radial / along-track / cross-track frame
of the predicted state (positive along = the real satellite ahead of the prediction). Horizons from
``prediction_check.horizons_s``; the 24-h row is the real 24-h prediction error. Partition: D.
"""
from schemas.base import F64, I64, STR, TS_UTC, col, table

PREDICTION_CHECK = table("prediction_check", 1, [
    col("date", STR, doc="batch date D (YYYY-MM-DD)", nullable=False),
    col("satellite", STR, doc="satellite id (ephemeris.object_id)", nullable=False),
    col("prediction_date", STR, doc="date of the predicted_ephemeris partition checked (D − 1)"),
    col("horizon_s", F64, doc="span compared, from the prediction start (D − 1 00:00 UTC)"),
    col("start_utc", TS_UTC, "s", scale="UTC", doc="first compared epoch"),
    col("end_utc", TS_UTC, "s", scale="UTC", doc="last compared epoch"),
    col("n_points", I64, doc="ephemeris epochs compared"),
    col("rms_radial_m", F64, frame="RTN", doc="RMS radial difference"),
    col("rms_along_m", F64, frame="RTN", doc="RMS along-track difference"),
    col("rms_cross_m", F64, frame="RTN", doc="RMS cross-track difference"),
    col("max_abs_radial_m", F64, frame="RTN"), col("max_abs_along_m", F64, frame="RTN"),
    col("max_abs_cross_m", F64, frame="RTN"),
    col("along_at_end_m", F64, frame="RTN", doc="signed along-track difference at the last compared epoch"),
    col("max_3d_m", F64, doc="largest 3-D position difference"),
    col("fit_epoch_utc", TS_UTC, "s", scale="UTC", doc="epoch of the fitted state the prediction started from"),
], partition="date", doc=__doc__)
