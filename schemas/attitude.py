"""``attitude_quaternions``: the commanded attitude of the spacecraft at the [attitude] step (1 s default).

``q_x, q_y, q_z, q_w`` is ``q_B_GCRF``, scalar last, the attitude of the body frame relative to GCRF in
the Shuster/CCSDS sense of DESIGN.md ("Quaternions"): ``v_body = M(q) · v_GCRF`` with
``M(q) = scipy Rotation.from_quat(q).as_matrix().T``; ``q_w ≥ 0``. It is the memo's command quaternion
``q_cmd = q_sc_O ⊗ q_O_ECI`` (seed 002, "Pointing at Targets of Opportunity", steps 1-5) built by
:func:`ops.attitude.command_quaternions`. ``roll_arcsec`` is the roll β about ``X_o`` (positive tilts the
boresight toward −Y_o), ``pitch_arcsec`` the pitch about the rolled Y axis (target mode only, else 0),
``yaw_deg`` the yaw about the boresight (the regime's yaw, or an intermediate value during a yaw slew),
``beta_prime_deg`` the Sun beta angle, ``regime`` one of ``neg_high | neg_low | pos_low | pos_high``
(:data:`ops.attitude.REGIMES`), ``mode`` ``nominal`` (roll toward the reference track), ``target``
(boresight on a target of opportunity), ``slew`` (moving between the two at the configured rate) or
``no_roll`` (nominal epochs where the roll profile had no value: roll 0). Partitioned by UTC date.
"""
from schemas.base import F64, STR, TS_UTC, col, table

MODES = ("nominal", "target", "slew", "no_roll")

ATTITUDE_QUATERNIONS = table("attitude_quaternions", 1, [
    col("epoch_utc", TS_UTC, "s", scale="UTC", doc="epoch as a UTC calendar label", nullable=False),
    col("epoch_tt_s", F64, scale="TT", doc="epoch, TT seconds since J2000.0", nullable=False),
    col("q_x", F64, "1", frame="GCRF->BODY", doc="q_B_GCRF vector part x (scalar-last)"),
    col("q_y", F64, "1", frame="GCRF->BODY", doc="q_B_GCRF vector part y"),
    col("q_z", F64, "1", frame="GCRF->BODY", doc="q_B_GCRF vector part z"),
    col("q_w", F64, "1", frame="GCRF->BODY", doc="q_B_GCRF scalar part (>= 0)"),
    col("roll_arcsec", F64, doc="roll about X_o (DESIGN.md sign)"),
    col("pitch_arcsec", F64, doc="pitch about the rolled Y axis (target pointing; 0 nominal)"),
    col("yaw_deg", F64, doc="yaw about the boresight, (-180, 180]"),
    col("beta_prime_deg", F64, doc="Sun beta angle asin(h.s), GCRF"),
    col("regime", STR, doc="yaw regime: neg_high | neg_low | pos_low | pos_high"),
    col("mode", STR, doc="nominal | target | slew | no_roll"),
    col("target_name", STR, doc="target of opportunity (target and slew rows), else null"),
], partition="date", doc=__doc__)
