"""``orbit_fit`` and ``predicted_ephemeris``: the daily orbit determination and the prediction from it.

``orbit_fit`` — one row per (date D, satellite): batch least squares (``ops.orbit_fit``) of the GPS-derived
positions in [D − fit.span_s, D): the fitted GCRF state at ``epoch_utc`` (the last observation), the drag
scale factor, C_R (v2), the maneuver found in the span (v2), the empirical along-track acceleration (v3),
residual RMS per GCRF axis and radial/along-track/cross-track, iterations, points used
and rejected, ``status`` (``converged`` | ``failed``) and ``message``. Partition: D.

``predicted_ephemeris`` — states propagated from day D's fitted state over [D, D + prediction.days) at
``prediction.step_s`` with the mission force model (``ops.propagator``), in GCRF and ITRF, with the
space-weather rows used (observed/predicted counts) in ``space_weather_note``. Partition: D (the
prediction issued for D; it extends into the following day(s)). Stored rows: every
``prediction.store_step_s`` of the propagated grid plus its last epoch; ``interp_step_s`` (v2) is the
product step the one reader, ``pipeline.ephemeris_io.read_predicted``, restores by 6-point Hermite
interpolation (positions and velocities; < 0.01 mm and < 2 µm/s from the 1 s propagation at 30 s,
measured). Null (v1 partitions): the rows are the product grid itself.
"""
from schemas.base import BOOL, F64, I64, STR, TS_UTC, col, table

ORBIT_FIT = table("orbit_fit", 3, [
    col("object_id", STR, doc="satellite id", nullable=False),
    col("date", STR, doc="product date D (YYYY-MM-DD)", nullable=False),
    col("epoch_utc", TS_UTC, "s", scale="UTC", doc="epoch of the fitted state"),
    col("epoch_tt_s", F64, scale="TT", doc="epoch of the fitted state, TT s since J2000.0"),
    col("x_m", F64, frame="GCRF", doc="fitted position, GCRF"),
    col("y_m", F64, frame="GCRF"),
    col("z_m", F64, frame="GCRF"),
    col("vx_mps", F64, frame="GCRF", doc="fitted velocity, GCRF"),
    col("vy_mps", F64, frame="GCRF"),
    col("vz_mps", F64, frame="GCRF"),
    col("drag_scale", F64, doc="estimated density scale factor (1 = model density)"),
    col("drag_scale_estimated", BOOL, doc="false when the force model has no drag or the fit did not estimate it"),
    col("cr", F64, doc="radiation-pressure coefficient C_R (cannonball SRP; fitted when cr_estimated)"),
    col("cr_estimated", BOOL, doc="false when the force model has no SRP or the fit did not estimate C_R"),
    col("along_accel_mps2", F64, frame="GCRF", doc="empirical along-track acceleration along the velocity "
        "(ops.propagator; fitted when along_accel_estimated, else the a priori, 0 = none); null in v2 partitions"),
    col("along_accel_estimated", BOOL, doc="true when the fit estimated along_accel_mps2 (fit.estimate_along_accel)"),
    col("maneuver_note", STR, doc="maneuver found in the fit span (SP3 flag or detected jump) and how the arc was cut; '' = none"),
    col("rms_m", F64, doc="3-D RMS of the accepted position residuals"),
    col("rms_x_m", F64, frame="GCRF"), col("rms_y_m", F64, frame="GCRF"), col("rms_z_m", F64, frame="GCRF"),
    col("rms_radial_m", F64, doc="RMS radial residual (RTN of the fitted orbit)"),
    col("rms_along_m", F64, doc="RMS along-track residual"),
    col("rms_cross_m", F64, doc="RMS cross-track residual"),
    col("iterations", I64), col("n_points", I64), col("n_used", I64), col("n_rejected", I64),
    col("fit_start_utc", TS_UTC, "s", scale="UTC", doc="first observation used"),
    col("fit_end_utc", TS_UTC, "s", scale="UTC", doc="last observation used"),
    col("force_model", STR, doc="force model as MODEL.json (ops.propagator.ForceModel.to_dict)"),
    col("status", STR, doc="converged | failed", nullable=False),
    col("message", STR, doc="failure reason or RMS history"),
], partition="date", doc=__doc__)

PREDICTED_EPHEMERIS = table("predicted_ephemeris", 2, [
    col("object_id", STR, doc="satellite id", nullable=False),
    col("epoch_utc", TS_UTC, "s", scale="UTC", doc="epoch, UTC label", nullable=False),
    col("epoch_tt_s", F64, scale="TT", doc="epoch, TT seconds since J2000.0", nullable=False),
    col("x_m", F64, frame="GCRF"), col("y_m", F64, frame="GCRF"), col("z_m", F64, frame="GCRF"),
    col("vx_mps", F64, frame="GCRF"), col("vy_mps", F64, frame="GCRF"), col("vz_mps", F64, frame="GCRF"),
    col("x_itrf_m", F64, frame="ITRF"), col("y_itrf_m", F64, frame="ITRF"), col("z_itrf_m", F64, frame="ITRF"),
    col("vx_itrf_mps", F64, frame="ITRF", doc="velocity relative to the rotating ITRF"),
    col("vy_itrf_mps", F64, frame="ITRF"), col("vz_itrf_mps", F64, frame="ITRF"),
    col("fit_epoch_utc", TS_UTC, "s", scale="UTC", doc="epoch of the orbit_fit state propagated"),
    col("drag_scale", F64, doc="drag scale used (from the fit)"),
    col("force_model", STR, doc="MODEL.json of the propagation"),
    col("space_weather_note", STR, doc="which space-weather rows drove the drag (observed/predicted)"),
    col("interp_step_s", F64, doc="step of the states read_predicted returns (Hermite of the stored rows); "
                                  "null: the stored rows are the product grid"),
], partition="date", doc=__doc__)
