"""Stage ``prediction``: ``predicted_ephemeris`` for [D, D + prediction.days) at ``prediction.step_s``
(stored every ``prediction.store_step_s`` and at the last epoch; ``read_predicted`` restores the step),
propagated (``ops.propagator.propagate``) from day D's converged ``orbit_fit`` state with the mission
force model and the fitted drag scale; NRLMSISE-00 driven by the warehouse ``space_weather`` table
(observed rows, then its predicted rows; the counts used are recorded in ``space_weather_note``).
Commanded maneuvers (``maneuver_commands``, known before D 00:00) whose impulse falls after the fit
epoch are applied as impulsive RTN burns, and every state within ``BURN_DENSE_S`` of a burn is
stored, so that the 6-point Hermite of ``read_predicted`` never spans the velocity jump with the
stored step: a prediction that left out the burn of the night before was 19 km off by the end of the
day (the demo backfill's 2025-10-24) and its roll 430 arcsec off.
States in GCRF and ITRF (``ops.frames.transform_state``). Reference data are assessed first
(:func:`pipeline.refdata.assess`: EOP age, leap-second expiry, observed space weather for the fit day):
its warnings go into the run record; a refused (too stale) EOP table fails the stage with the reason.
"""
from __future__ import annotations

import json

import numpy as np
import pyarrow as pa

from ops import frames, timescales
from ops import propagator as prop
from pipeline import refdata
from pipeline.stages.base import StageContext, StageResult
from pipeline.stages.nodes import _round_us
from pipeline.stages.orbit_fit import fitted_spacecraft, mission_force_and_spacecraft
from schemas import base as schemas

NAME = "prediction"
VERSION = 3
INPUTS = ["orbit_fit", "space_weather", "maneuver_commands"]
OUTPUTS = ["predicted_ephemeris"]
INPUT_DAYS = {"orbit_fit": (0, 0)}



BURN_DENSE_S = 180.0


def stored_rows(n: int, step_s: float, store_step_s: float) -> np.ndarray:
    """Indices of the propagated grid (``n`` states at ``step_s``) that are stored: every
    ``round(store_step_s / step_s)``-th state and the last one, so that
    ``pipeline.ephemeris_io.read_predicted`` interpolates (never extrapolates) the whole grid back."""
    k = max(1, int(round(store_step_s / step_s))) if store_step_s > step_s else 1
    idx = np.arange(0, n, k)
    if n and idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def run(ctx: StageContext) -> StageResult:
    cfg, wh, sat = ctx.config, ctx.warehouse, ctx.satellite
    if ctx.date not in wh.dates("orbit_fit"):
        return StageResult("no_input", message=f"no orbit_fit for {ctx.date}")
    ft = wh.read("orbit_fit", [ctx.date])
    k = [i for i, (o, s) in enumerate(zip(ft.column("object_id").to_pylist(), ft.column("status").to_pylist()))
         if o == sat and s == "converged"]
    if not k:
        return StageResult("no_input", message=f"no converged orbit fit of {sat} for {ctx.date}")
    ft = ft.slice(k[0], 1)
    f = {c: ft.column(c)[0].as_py() for c in ft.column_names if c not in ("epoch_utc", "fit_start_utc", "fit_end_utc")}
    fit_epoch = ft.column("epoch_utc").cast(pa.int64())[0].as_py()
    d0, _ = timescales.utc_day_bounds_tt_s(ctx.date)
    days = float(cfg["prediction"]["days"])
    step = float(cfg["prediction"]["step_s"])
    t_out = d0 + np.arange(0.0, days * 86400.0 - 1e-9, step)
    force, craft, sw = mission_force_and_spacecraft(cfg, wh)
    try:
        ref = refdata.assess(ctx.date, cfg, space_weather=sw)
    except refdata.StaleReferenceError as exc:
        return StageResult("failed", message=str(exc), warnings=[f"refused: {exc}"])
    craft = fitted_spacecraft(craft, f)
    r0 = np.array([f["x_m"], f["y_m"], f["z_m"]])
    v0 = np.array([f["vx_mps"], f["vy_mps"], f["vz_mps"]])
    from pipeline.maneuver_inputs import commanded_burns

    cmds = commanded_burns(wh, sat, np.datetime64(ctx.date, "ns"), float(f["epoch_tt_s"]), float(t_out[-1]))
    burns = [prop.ImpulsiveBurn(c.t_tt_s, c.dv_rtn_mps) for c in cmds]
    tr = prop.propagate(float(f["epoch_tt_s"]), r0, v0, t_out, force, craft, space_weather=sw, burns=burns)
    keep = stored_rows(t_out.size, step, float(cfg["prediction"]["store_step_s"]))
    if cmds:
        near = np.zeros(t_out.size, bool)
        for c in cmds:
            near |= np.abs(t_out - c.t_tt_s) <= BURN_DENSE_S
        keep = np.union1d(keep, np.flatnonzero(near))
    n_states = t_out.size
    t_out, r_g, v_g = t_out[keep], tr.r_m[keep], tr.v_mps[keep]
    ri, vi = frames.transform_state(t_out, r_g, v_g, "GCRF", "ITRF")
    lab = timescales.tt_s_to_utc(t_out).astype("datetime64[ns]")
    lab = _round_us(lab)
    n = t_out.size
    note = sw.status_note() if sw is not None else f"drag model {force.drag_model}: no space weather used"
    cmd_note = ""
    if cmds:
        first = timescales.format_iso_utc(timescales.tt_s_to_utc(np.array([cmds[0].t_tt_s])), 0)[0]
        cmd_note = (f"; commanded maneuvers applied: {len(cmds)} burns from {', '.join(sorted({c.maneuver_id for c in cmds}))}, "
                 f"first at {first}, ΔV_t {sum(c.dv_rtn_mps[1] for c in cmds):+.4f} m/s")
    fm = json.dumps(force.to_dict(), sort_keys=True)
    tab = pa.table({
        "object_id": pa.array([sat] * n, pa.string()).dictionary_encode().cast(pa.string()),
        "epoch_utc": pa.array(lab, pa.timestamp("ns")).cast(schemas.TS_UTC), "epoch_tt_s": t_out,
        "x_m": r_g[:, 0], "y_m": r_g[:, 1], "z_m": r_g[:, 2],
        "vx_mps": v_g[:, 0], "vy_mps": v_g[:, 1], "vz_mps": v_g[:, 2],
        "x_itrf_m": ri[:, 0], "y_itrf_m": ri[:, 1], "z_itrf_m": ri[:, 2],
        "vx_itrf_mps": vi[:, 0], "vy_itrf_mps": vi[:, 1], "vz_itrf_mps": vi[:, 2],
        "fit_epoch_utc": pa.array(np.full(n, fit_epoch, np.int64)).cast(pa.timestamp("ns")).cast(schemas.TS_UTC),
        "drag_scale": np.full(n, float(f["drag_scale"])),
        "force_model": pa.array([fm] * n, pa.string()), "space_weather_note": pa.array([note] * n, pa.string()),
        "interp_step_s": np.full(n, step)})
    p = wh.write("predicted_ephemeris", schemas.get("predicted_ephemeris").conform(tab), date=ctx.date)
    return StageResult("ok", rows=n, outputs=[str(p)], warnings=ref.warnings,
                       message=f"{n_states} states over {days:g} days at {step:g} s ({n} stored) from the fit at "
                               f"{timescales.format_iso_utc(np.array([fit_epoch], 'datetime64[ns]'), 3)[0]}; {note}{cmd_note}")
