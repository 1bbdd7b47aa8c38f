"""``maneuver_commands``: the maneuvers commanded to the spacecraft, one row per burn, ingested from
CCSDS OPM 2.0 messages with maneuver blocks (``pipeline/ingest/opm.py``) — what the commanding system
says will be (or was) executed. The ``prediction`` stage propagates through every commanded burn after
its fit epoch, and ``maneuver_plan`` makes no new plan while a commanded burn is pending in its
horizon (a plan from a prediction without the commanded burn would command it twice).

A burn is known to a batch of day D when its message was created before D 00:00 UTC
(``created_utc``); a burn commanded again by a later message (same object, impulse epoch within 1 s)
is the later message's. Impulsive model: the impulse epoch is ``MAN_EPOCH_IGNITION`` + half of
``MAN_DURATION`` (the convention of the rgtops maneuver load and OPM writer). Partition: none (each
source file is its own part file).
"""
from schemas.base import F64, I32, STR, TS_UTC, col, lineage_cols, table

MANEUVER_COMMANDS = table("maneuver_commands", 1, [
    col("object_id", STR, doc="spacecraft id (OPM OBJECT_ID)", nullable=False),
    col("maneuver_id", STR, doc="source message (file stem) and its creation date", nullable=False),
    col("burn_index", I32, doc="1-based order of the maneuver block in its message", nullable=False),
    col("created_utc", TS_UTC, scale="UTC", doc="OPM CREATION_DATE: when the burn was commanded", nullable=False),
    col("ignition_utc", TS_UTC, scale="UTC", doc="MAN_EPOCH_IGNITION", nullable=False),
    col("duration_s", F64, "s", doc="MAN_DURATION", nullable=False),
    col("impulse_utc", TS_UTC, scale="UTC", doc="impulse epoch: ignition + duration/2", nullable=False),
    col("impulse_tt_s", F64, "s", scale="TT", doc="impulse epoch, TT seconds since J2000.0", nullable=False),
    col("dv_r_mps", F64, "m/s", frame="RTN", doc="radial ΔV (MAN_DV_1)", nullable=False),
    col("dv_t_mps", F64, "m/s", frame="RTN", doc="transverse ΔV (MAN_DV_2)", nullable=False),
    col("dv_n_mps", F64, "m/s", frame="RTN", doc="normal ΔV (MAN_DV_3)", nullable=False),
    col("delta_mass_kg", F64, "kg", doc="MAN_DELTA_MASS (≤ 0)", nullable=False),
    *lineage_cols(),
], partition="none", doc=__doc__.split("\n\n")[0])
