"""Stage ``orbit_fit``: batch least squares of day D's orbit to the GPS-derived positions of
[D − fit.span_s, D) (``ops.orbit_fit.fit_orbit``), one ``orbit_fit`` row.

The positions are the ingested ``ephemeris`` (GCRF) of the satellite, thinned evenly to at most
``fit.max_points``; the fit epoch is the last of them and the initial guess its tabulated state. Force
model: the mission's ``[force_model]``/``[atmosphere]`` (``ForceModel.from_mission``), spacecraft
``[spacecraft]`` mass, area, Cd; NRLMSISE-00 space weather from the warehouse (``pipeline.spaceweather_io``).
State partials use a J2-only model (4x faster, same solution: ``fit_orbit(partials_force=)``).
A fit that fails (too few points, divergence, no convergence) still writes its row with
``status = "failed"`` and the reason, and the stage returns ``failed``.

Maneuvers: an orbit arc is broken at a maneuver (a fit across a burn would spread the Δv over the
residuals). Epochs flagged by the GPS file (SP3-c/d 'M' flag: a maneuver after the previous epoch or at
this one) split the span; the fit uses the positions after the last flagged epoch when they cover at least
``fit.min_arc_s`` (the drag scale is then estimated only if that arc is at least half of ``fit.span_s``).
When the arc after the maneuver is shorter, the positions before the first flagged epoch are fitted
instead and the stage is ``partial``: its prediction does not contain the maneuver.

Unflagged maneuvers (``fit.detect_maneuvers``): after the fit, the full-rate residuals of the arc
(positions − the fitted orbit) are searched for an impulsive velocity jump
(``ops.orbit_fit.detect_velocity_jump``: a polynomial-plus-kink fit over ±8 samples around every
interval, ≥ ``fit.maneuver_min_dv_mps`` and ≥ ``fit.maneuver_k_sigma`` × the robust noise). A jump is treated as an 'M' flag at the first epoch after
it: the arc is cut there by the rule above and fitted again; the ``orbit_fit.maneuver_note`` column, the
row message and the stage message (and a run warning) say when, how large and which arc was fitted.
"""
from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pyarrow as pa

from ops import orbit_fit as of
from ops import propagator as prop
from ops import timescales
from pipeline.stages.base import StageContext, StageResult
from pipeline.stages.nodes import _round_us
from schemas import base as schemas

NAME = "orbit_fit"
VERSION = 3
INPUTS = ["ephemeris", "space_weather"]
OUTPUTS = ["orbit_fit"]
INPUT_DAYS = {"ephemeris": (-2, -1)}



def mission_force_and_spacecraft(cfg: dict, warehouse=None):
    """(ForceModel, Spacecraft, space-weather series or None) from the mission config."""
    force = prop.ForceModel.from_mission(cfg)
    sc = cfg["spacecraft"]
    craft = prop.Spacecraft(float(sc["mass_kg"]), float(sc["area_m2"]), float(sc["cd"]),
                            isp_s=float(sc["isp_s"]), cr=float(sc.get("cr", 1.0)),
                            srp_area_m2=float(sc.get("srp_area_m2", 0.0)) or None)
    sw = None
    if force.drag_model == "nrlmsise00":
        from pipeline.spaceweather_io import series_from_config

        sw = series_from_config(cfg["atmosphere"], warehouse)
    return force, craft, sw


def fitted_spacecraft(craft, fit):
    """``craft`` with the fitted parameters (``ops.orbit_fit.FITTED_PARAMETERS``) of ``fit``, an
    ``OrbitFitResult`` or an ``orbit_fit`` row as a dict; a value that is null (a column newer than the
    partition) or NaN keeps ``craft``'s own."""
    get = fit.get if isinstance(fit, dict) else (lambda n: getattr(fit, n, None))
    vals = {n: float(get(n)) for n in of.FITTED_PARAMETERS if get(n) is not None and np.isfinite(get(n))}
    return replace(craft, **vals)


def _one_row(row: dict) -> pa.Table:
    """A one-row orbit_fit table (timestamps stay nanosecond Arrow values)."""
    cols = {k: (v if isinstance(v, pa.Array) else pa.array([v])) for k, v in row.items()}
    return schemas.get("orbit_fit").conform(pa.table(cols))


def _ts(t_tt_s) -> pa.Array:
    lab = timescales.tt_s_to_utc(np.atleast_1d(np.asarray(t_tt_s, float))).astype("datetime64[ns]")
    lab = _round_us(lab)
    return pa.array(lab, pa.timestamp("ns")).cast(schemas.TS_UTC)


def run(ctx: StageContext) -> StageResult:
    from pipeline.ingest.service import load_ephemeris

    cfg, wh, sat = ctx.config, ctx.warehouse, ctx.satellite
    fc = cfg["fit"]
    d0, _ = timescales.utc_day_bounds_tt_s(ctx.date)
    t_lo = d0 - float(fc["span_s"])
    try:
        e = load_ephemeris(wh, sat, t_lo, d0)
    except ValueError as exc:
        return StageResult("no_input", message=f"no GPS ephemeris of {sat} before {ctx.date}: {exc}")
    sel = (e.t_tt_s >= t_lo) & (e.t_tt_s < d0)
    idx = np.nonzero(sel)[0]
    if idx.size < int(fc["min_points"]):
        return StageResult("no_input", message=f"{idx.size} GPS positions of {sat} in the fit span "
                                               f"(need {fc['min_points']})")
    span_idx = idx
    flags = e.maneuver
    force, craft, sw = mission_force_and_spacecraft(cfg, wh)
    detected = None
    for _pass in range(2):
        idx, arc_note, arc_partial = maneuver_arc(e.t_tt_s, flags, span_idx, float(fc["min_arc_s"]))
        if detected is not None:
            arc_note = detected + "; " + arc_note
        if idx.size < int(fc["min_points"]):
            return StageResult("no_input", message=f"{idx.size} GPS positions of {sat} in the fit arc "
                                                   f"(need {fc['min_points']}); {arc_note}")
        estimate_drag = bool(fc["estimate_drag_scale"])
        if arc_note and e.t_tt_s[idx[-1]] - e.t_tt_s[idx[0]] < 0.5 * float(fc["span_s"]):
            estimate_drag = False
            arc_note += "; drag scale not estimated on this short arc"
        stride = int(np.ceil(idx.size / int(fc["max_points"])))
        use = idx[::-1][::stride][::-1]          # keep the last point (the fit epoch)
        t, r = e.t_tt_s[use], e.r_gcrf_m[use]
        epoch, r0, v0 = float(t[-1]), e.r_gcrf_m[use[-1]], e.v_gcrf_mps[use[-1]]
        row = {"object_id": sat, "date": ctx.date, "force_model": json.dumps(force.to_dict(), sort_keys=True),
               "fit_start_utc": _ts(t[0]), "fit_end_utc": _ts(t[-1]), "n_points": int(t.size),
               "maneuver_note": arc_note}
        try:
            f = of.fit_orbit(t, r, epoch, r0, v0, force, craft,
                             estimate_drag_scale=estimate_drag,
                             max_iterations=int(fc["max_iterations"]), outlier_sigma=float(fc["outlier_sigma"]),
                             convergence_m=float(fc["convergence_m"]), min_points=int(fc["min_points"]),
                             space_weather=sw, partials_force=prop.ForceModel(gravity_model="j2"),
                             estimate_cr=bool(fc.get("estimate_cr", True)) and estimate_drag,
                             estimate_along_accel=bool(fc.get("estimate_along_accel", False)) and estimate_drag)
        except of.OrbitFitError as exc:
            f, fail = None, exc
        if detected is not None or not bool(fc.get("detect_maneuvers", True)):
            break
        jump = _unflagged_maneuver(e, idx, f, force, craft, sw, fc)
        if jump is None:
            break
        lab = timescales.format_iso_utc(timescales.tt_s_to_utc(np.array([jump.t_tt_s])), 0)[0]
        rtn = of.to_rtn(jump.dv_mps[None, :], *_state_near(e, jump.t_tt_s))[0] if e.v_gcrf_mps is not None \
            else jump.dv_mps
        detected = (f"unflagged maneuver detected at {lab} (residual velocity jump {jump.dv_norm_mps * 1e3:.2f} mm/s, "
                    f"R/T/N {rtn[0] * 1e3:+.2f}/{rtn[1] * 1e3:+.2f}/{rtn[2] * 1e3:+.2f} mm/s, {jump.snr:.0f}× the noise)")
        flags = np.zeros(e.t_tt_s.size, bool) if flags is None else flags.copy()
        flags[np.searchsorted(e.t_tt_s, jump.t_tt_s)] = True
    if f is None:
        row.update(status="failed", message=str(fail))
        p = wh.write("orbit_fit", _one_row(row), date=ctx.date)
        return StageResult("failed", rows=1, message=f"orbit fit failed: {fail}", outputs=[str(p)])
    row.update({
        "epoch_utc": _ts(f.epoch_tt_s), "epoch_tt_s": f.epoch_tt_s,
        "x_m": f.r_gcrf_m[0], "y_m": f.r_gcrf_m[1], "z_m": f.r_gcrf_m[2],
        "vx_mps": f.v_gcrf_mps[0], "vy_mps": f.v_gcrf_mps[1], "vz_mps": f.v_gcrf_mps[2],
        "drag_scale": f.drag_scale, "drag_scale_estimated": f.estimate_drag_scale, "rms_m": f.rms_m,
        "cr": f.cr, "cr_estimated": f.estimate_cr,
        "along_accel_mps2": f.along_accel_mps2, "along_accel_estimated": f.estimate_along_accel,
        "rms_x_m": f.rms_xyz_m[0], "rms_y_m": f.rms_xyz_m[1], "rms_z_m": f.rms_xyz_m[2],
        "rms_radial_m": f.rms_rtn_m[0], "rms_along_m": f.rms_rtn_m[1], "rms_cross_m": f.rms_rtn_m[2],
        "iterations": f.iterations, "n_used": f.n_used, "n_rejected": f.n_rejected, "status": "converged",
        "message": "RMS history " + ", ".join(f"{h:.3f}" for h in f.history) + " m"
                   + (f"; {sw.status_note()}" if sw is not None else "") + (f"; {arc_note}" if arc_note else "")})
    tab = _one_row(row)
    p = wh.write("orbit_fit", tab, date=ctx.date)
    warn = [arc_note] if (arc_partial or detected) else []
    return StageResult("partial" if arc_partial else "ok", rows=1, outputs=[str(p)],
                       warnings=warn,
                       message=f"fit of {f.n_used}/{f.n_points} positions: RMS {f.rms_m:.2f} m "
                               f"(R/T/N {f.rms_rtn_m[0]:.2f}/{f.rms_rtn_m[1]:.2f}/{f.rms_rtn_m[2]:.2f}), "
                               f"drag scale {f.drag_scale:.3f}" + (f", C_R {f.cr:.3f}" if f.estimate_cr else "")
                               + (f", along-track {f.along_accel_mps2 * 1e9:+.3f} nm/s²" if f.estimate_along_accel else "")
                               + f", {f.iterations} iterations"
                               + (f"; {arc_note}" if arc_note else ""))


def _state_near(e, t_tt_s):
    k = int(np.clip(np.searchsorted(e.t_tt_s, t_tt_s), 0, e.t_tt_s.size - 1))
    return e.r_gcrf_m[k:k + 1], e.v_gcrf_mps[k:k + 1]


def _unflagged_maneuver(e, idx, f, force, craft, sw, fc):
    """A velocity jump in the full-rate residuals of the arc ``idx`` against the fitted orbit
    (``ops.orbit_fit.detect_velocity_jump``); when the fit failed, against the orbit propagated from the
    last tabulated state (its smooth error only raises the noise floor). None without velocities."""
    t = e.t_tt_s[idx]
    if f is not None:
        epoch, r0, v0 = f.epoch_tt_s, f.r_gcrf_m, f.v_gcrf_mps
        craft = fitted_spacecraft(craft, f)
    elif e.v_gcrf_mps is not None:
        epoch, r0, v0 = float(t[-1]), e.r_gcrf_m[idx[-1]], e.v_gcrf_mps[idx[-1]]
    else:
        return None
    tr = prop.propagate(epoch, r0, v0, t, force, craft, space_weather=sw)
    return of.detect_velocity_jump(t, e.r_gcrf_m[idx] - tr.r_m, float(fc.get("maneuver_min_dv_mps", 5e-4)),
                                   float(fc.get("maneuver_k_sigma", 20.0)))


def maneuver_arc(t_tt_s: np.ndarray, maneuver: np.ndarray | None, idx: np.ndarray,
                 min_arc_s: float) -> tuple[np.ndarray, str, bool]:
    """The fit arc within the span ``idx`` (indices into time-sorted ``t_tt_s``, TT s) given the per-epoch
    maneuver flags: (indices, note, partial) — see the module docstring. No flag: ``(idx, "", False)``."""
    if maneuver is None or idx.size == 0 or not maneuver[idx].any():
        return idx, "", False
    flagged = idx[maneuver[idx]]
    lab = lambda k: timescales.format_iso_utc(timescales.tt_s_to_utc(np.array([t_tt_s[k]])), 0)[0]  # noqa: E731
    after = idx[idx > flagged[-1]]
    if after.size >= 2 and t_tt_s[after[-1]] - t_tt_s[after[0]] >= min_arc_s:
        return after, (f"arc after the maneuver flagged at {lab(flagged[-1])} "
                       f"({(t_tt_s[after[-1]] - t_tt_s[after[0]]) / 3600:.1f} h)"), False
    before = idx[idx < flagged[0]]
    return before, (f"maneuver flagged at {lab(flagged[0])}: only "
                    f"{(t_tt_s[after[-1]] - t_tt_s[after[0]]) / 3600 if after.size >= 2 else 0.0:.1f} h of data after it "
                    f"(fit.min_arc_s {min_arc_s:.0f} s), the arc before it is fitted and the prediction does not "
                    f"contain the maneuver"), True
