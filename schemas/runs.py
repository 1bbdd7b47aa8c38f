"""``runs``: one row per stage run (inputs fingerprint, config hash, times, status, message)."""
from schemas.base import F64, I64, STR, TS_UTC, col, table

RUNS = table("runs", 1, [
    col("run_id", STR, doc="identifier of the batch invocation"),
    col("stage", STR, doc="stage name"),
    col("date", STR, doc="UTC day the stage ran for (YYYY-MM-DD)"),
    col("satellite", STR),
    col("status", STR, doc="ok | partial | no_input | failed | skipped"),
    col("reason", STR, doc="why it ran: first run, inputs changed (which), config changed, forced, resumed"),
    col("message", STR),
    col("warnings_json", STR, doc="JSON list of warnings"),
    col("inputs_json", STR, doc="JSON list of [table, file, sha256] the stage read"),
    col("inputs_sha256", STR, doc="fingerprint of inputs, config and stage version"),
    col("config_sha256", STR),
    col("outputs_json", STR, doc="JSON list of files written"),
    col("rows", I64),
    col("started_utc", TS_UTC, "s", scale="UTC"),
    col("ended_utc", TS_UTC, "s", scale="UTC"),
    col("duration_s", F64),
], partition="date", doc="Run record of the daily batch; a log, so its bytes change between runs.")
