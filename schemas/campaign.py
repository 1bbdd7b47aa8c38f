"""``campaign_results`` (one row per campaign member) and ``campaign_timings`` (its wall time).

A campaign (``pipeline/campaign.py``, ``rgtops campaign``) runs many ``simulate control`` members; each
member's row is one Parquet part ``campaign_results/<campaign_id>-<member_id>.parquet`` (partition
"none"), written atomically through ``Warehouse.write``. The row is a pure function of (spec, member
parameters, seed), so the part's bytes are the same whichever engine ran it (serial, a local Dask
cluster, a remote one). Wall time is not: it goes to ``campaign_timings`` (same part naming), a log
whose bytes change from run to run. Join them on ``(campaign_id, member_id)``.

Parameter columns hold the *effective* value of each simulation parameter for the member (after the
base mission, the spec's fixed ``set`` items and the member's own overrides), whether or not the
campaign varied it; ``params_json`` is the canonical JSON (sorted keys, ``repr`` floats) of the
member's overrides (``section.key`` → value) and ``params_sha256`` its hash with the seed, fidelity and
the base mission's parsed config (``pipeline.config.config_hash``: every key incl. defaults, not the file's
comments) — the resume key.
"""
from schemas.base import BOOL, F64, I64, STR, TS_UTC, col, table

CAMPAIGN_RESULTS = table("campaign_results", 1, [
    col("campaign_id", STR, doc="campaign identifier (spec [campaign] id)"),
    col("member_id", STR, doc="m<index>, zero-padded, in the spec's member order"),
    col("member_index", I64, doc="position in the spec's member order"),
    col("label", STR, doc="spec label of an explicit point (e.g. 'TMLA Table 5 run 11'), else ''"),
    col("params_json", STR, doc="canonical JSON of the member's overrides, section.key -> value"),
    col("params_sha256", STR, doc="sha256 of the overrides, seed, fidelity and base mission config (resume key)"),
    col("seed", I64, doc="noise seed of the member"),
    col("fidelity", STR, doc="pc (TMLA section 4 model) | numerical (ops.propagator)"),
    # effective parameters (ops.tmla_sim.SimParams after the config), units in the names
    col("dlong_deg", F64, doc="node step of the repeat grid (TMLA DLONG)"),
    col("sma_m", F64, doc="initial SMA at the first ascending node (osculating unless sma_is_osculating false)"),
    col("sma_is_osculating", BOOL),
    col("inclination_deg", F64),
    col("eccentricity", F64, "1"),
    col("gain", F64, "1", doc="displacement gain (TMLA eq. 5) when computed_gains is false"),
    col("rate_gain", F64, "1", doc="rate gain (TMLA eq. 5)"),
    col("computed_gains", BOOL, doc="eq. 14 displacement gains from flux and altitude"),
    col("start_mode", I64, "1", doc="TMLA control mode at start"),
    col("noise_sigma_m", F64, doc="node-longitude measurement noise, metres at the equator"),
    col("flux_source", STR, doc="builtin | warehouse | constant"),
    col("flux_scale", F64, "1", doc="factor on the whole flux history"),
    col("flux_delay_days", I64, "day", doc="age of the flux the controller sees"),
    col("mass_kg", F64), col("area_m2", F64), col("cd", F64, "1"), col("isp_s", F64),
    col("swath_m", F64), col("max_delta_a_m", F64, doc="cap on one raise"),
    col("n_orbits", I64, "1", doc="orbits simulated"),
    col("start_epoch_utc", STR, scale="UTC", doc="ISO 8601 start epoch"),
    # results (ops.tmla_sim.SimResult.summary)
    col("coverage_percent", F64, doc="equator coverage over n_crossings (ops.coverage)"),
    col("uncovered_km", F64), col("n_gaps", I64, "1"), col("gap_max_km", F64),
    col("dv_total_mps", F64), col("fuel_kg", F64),
    col("n_maneuvers", I64, "1"), col("maneuver_orbit_fraction", F64, "1"),
    col("max_abs_error_m", F64, doc="max |ground-track error| at the ascending nodes, m at the equator"),
    col("error_std_m", F64),
    col("n_crossings", I64, "1"),
    col("duration_days", F64, "day"),
    col("status", STR, doc="ok | failed"),
    col("message", STR, doc="failure text (one line), '' when ok"),
], partition="none", doc="One row per campaign member (rgtops campaign); deterministic bytes per member.")

CAMPAIGN_TIMINGS = table("campaign_timings", 1, [
    col("campaign_id", STR),
    col("member_id", STR),
    col("params_sha256", STR),
    col("wall_s", F64, doc="wall time of the member's simulation on its worker"),
    col("worker", STR, doc="'serial' or the Dask worker address"),
    col("finished_utc", TS_UTC, "s", scale="UTC"),
], partition="none", doc="Wall time per executed campaign member; a log (bytes change between runs).")
