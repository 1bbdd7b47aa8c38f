"""``maneuver_plan``: the planned burns of a day's plan (Lee et al. 1997 planner, ops/maneuvers.py).

One row per burn; a plan with no burn in the horizon has one row with ``burn_index = 0``, null burn
fields and ``message`` saying when the next maneuver is due. Offsets are east positive, metres at the
equator. Verification columns come from propagating the plan (ops/plan_verify.py) and are repeated on
every row of the plan.
"""
from schemas.base import BOOL, F64, I32, STR, TS_UTC, col, table

MANEUVER_PLAN = table("maneuver_plan", 1, [
    col("date", STR, doc="run date (UTC day) of the plan"),
    col("satellite", STR, doc="spacecraft id"),
    col("plan_id", STR, doc="plan identifier (satellite and run date)"),
    col("maneuver_id", STR, doc="maneuver identifier; the burns of a Hohmann pair share it"),
    col("kind", STR, doc="maintenance | acquisition | none"),
    col("burn_index", I32, doc="1-based burn number in the plan; 0 for a no-burn row"),
    col("impulse_utc", TS_UTC, scale="UTC", doc="impulsive-model burn epoch"),
    col("impulse_tt_s", F64, "s", scale="TT", doc="impulse epoch, TT seconds since J2000.0"),
    col("ignition_utc", TS_UTC, scale="UTC", doc="finite burn start: impulse epoch - burn_s/2"),
    col("ignition_tt_s", F64, "s", scale="TT", doc="ignition, TT seconds since J2000.0"),
    col("arg_lat_deg", F64, doc="argument of latitude of the impulse (Lee eq. 30; 0/180 for a Hohmann pair)"),
    col("dv_r_mps", F64, frame="RTN", doc="radial ΔV"),
    col("dv_t_mps", F64, frame="RTN", doc="transverse ΔV (Lee eq. 25)"),
    col("dv_n_mps", F64, frame="RTN", doc="normal ΔV"),
    col("burn_s", F64, doc="burn duration with the mean mass (Lee eq. 34)"),
    col("burn_exact_s", F64, doc="constant-thrust duration Δm g0 Isp / T"),
    col("fuel_kg", F64, doc="propellant (Lee eq. 33)"),
    col("mass_before_kg", F64),
    col("mass_after_kg", F64),
    col("delta_sma_m", F64, doc="predicted change of mean SMA"),
    col("sma_before_m", F64, doc="predicted mean SMA before the burn"),
    col("ex_after", F64, "1", doc="predicted mean e·cos ω after the burn (Lee eqs. 26-27)"),
    col("ey_after", F64, "1", doc="predicted mean e·sin ω after the burn"),
    col("offset_after_m", F64, doc="predicted ground-track offset at the burn (east positive)"),
    col("decay_m_per_day", F64, doc="mean SMA decay used by the plan"),
    col("cycle_days", F64, "d", doc="planned maintenance cycle"),
    col("band_m", F64, doc="band half-width"),
    col("pred_offset_min_m", F64, doc="predicted western extreme of the cycle (parabola)"),
    col("pred_offset_max_m", F64, doc="predicted eastern extreme of the cycle"),
    col("sim_offset_min_m", F64, doc="western extreme of the propagated node offsets"),
    col("sim_offset_max_m", F64, doc="eastern extreme of the propagated node offsets"),
    col("pred_dex", F64, "1", doc="predicted change of e_x over the burns"),
    col("pred_dey", F64, "1", doc="predicted change of e_y over the burns"),
    col("sim_dex", F64, "1", doc="propagated change of the orbit-averaged e_x over the burns"),
    col("sim_dey", F64, "1", doc="propagated change of the orbit-averaged e_y over the burns"),
    col("verified", BOOL, doc="true when the propagated track stayed in the band and e moved as predicted"),
    col("verification_status", STR, doc="passed | failed | not_run (with the reason in message)"),
    col("message", STR),
], partition="date", doc="Maneuver plan: burns, sizing, predicted effect and verification by propagation.")
