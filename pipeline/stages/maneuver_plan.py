"""Stage ``maneuver_plan``: the next ground-track maintenance maneuver from the day's predicted ephemeris.

Reads ``predicted_ephemeris`` of the date (GCRF samples: ``epoch_tt_s, x_m .. vz_mps``; the satellite's
rows), finds its ascending nodes (``ops.nodes.find_nodes``), measures the offsets from the reference
grid ``lon_ref − rev·DLONG`` of the ``nodes`` stage (``[nodes] grid_reference``, DLONG =
``[control] dlong_deg`` or 360°·repeat_days/repeat_revs, the same revolution numbering), fits the SMA decay, and plans with ``ops.plan_verify.plan_from_prediction`` (Lee et al.
1997 section 4.2; burns per ``[maneuver] burn_mode``). When ``[maneuver] verify`` is true the plan is
propagated with the mission force model (``ops.propagator``, space weather per ``[atmosphere]``) over
the planned cycle (or ``verify_days``) and the result is recorded on every row.

Writes the ``maneuver_plan`` partition for the date and, when a burn is planned, the products
``<warehouse>/products/<date>/maneuver_<sat>_<date>.load`` (MANEUVER_COMMANDS) and
``maneuver_<sat>_<date>.opm`` (CCSDS OPM 2.0 with maneuver blocks), atomically. "No maneuver needed
in the horizon" is an ``ok`` result with one ``kind = none`` row whose message says so. So is a day with
a commanded burn (``maneuver_commands``, known before D 00:00) pending in the horizon: the prediction
flies it, and a new plan made before it has been flown would command the same correction twice
(:func:`pending_table`).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from ops import plan_verify as pv
from ops import timescales as ts
from ops.nodes import find_nodes
from pipeline.maneuver_inputs import plan_inputs
from pipeline.ephemeris_io import read_predicted
from pipeline.stages.base import StageContext, StageResult
from pipeline.warehouse import atomic_write_bytes
from schemas import base as schemas

NAME = "maneuver_plan"
VERSION = 4
INPUTS = ["predicted_ephemeris", "ephemeris", "reference_track", "maneuver_commands"]
OUTPUTS = ["maneuver_plan"]
REQUIRES = ["predicted_ephemeris"]
INPUT_DAYS = {"predicted_ephemeris": (0, 0), "ephemeris": (0, -1)}   # no ephemeris day of its own, but:
INPUT_EARLIEST = ("ephemeris",)   # grid_reference first_node (no RGT set): the earliest stored ephemeris day


def grid_for(ctx_or_wh, cfg: dict, satellite: str):
    """The ground-track control grid exactly as the ``nodes`` stage defines it
    (``pipeline.stages.nodes.reference_grid``: the RGT set's node longitudes, or a linear grid)."""
    from pipeline.stages import nodes as nodes_stage

    wh = getattr(ctx_or_wh, "warehouse", ctx_or_wh)
    return nodes_stage.reference_grid(wh, cfg, satellite, cfg["nodes"]["interpolation"])[0]


@dataclass
class PlanBundle:
    table: pa.Table
    plan: pv.PredictionPlan
    verification: pv.PlanVerification | None
    opm_text: str | None
    load_text: str | None
    burns: list[dict]
    message: str


def flux_decay_scale(series, t, r, v, horizon_days: float):
    """Decay scale over the horizon from the space-weather forecast: the NRLMSISE-00 orbit-mean density
    (``ops.maneuvers.orbit_mean_density_kgpm3``) with each day's F10.7 / F10.7a / Ap of ``series``,
    relative to the first day of the prediction. Returns (vectorized callable of TT s, note)."""
    from ops import maneuvers as mv

    h = np.cross(r[0], v[0])
    inc = math.acos(h[2] / np.linalg.norm(h))
    raan = math.atan2(h[0], -h[1])
    a = float(np.mean(1.0 / (2.0 / np.linalg.norm(r, axis=1) - np.einsum("ij,ij->i", v, v) / mv.MU_M3PS2)))
    days = np.arange(0.0, horizon_days + 1.0)
    tt = t[0] + days * 86400.0
    mjd = ts.mjd_from_labels(ts.tt_s_to_utc(tt))
    rho, status = [], set()
    for tk, mk in zip(tt, mjd):
        try:
            sw = series.at_mjd_utc(float(mk), allow_extrapolation=True)
        except Exception:            # a forecast that ends: keep the last day's density
            rho.append(rho[-1] if rho else float("nan"))
            continue
        status.add(sw.status)
        rho.append(mv.orbit_mean_density_kgpm3(float(tk), a, inc, raan, "nrlmsise00", sw.f107_prev_day_sfu,
                                               sw.f107a_sfu, sw.ap_daily))
    rho = np.asarray(rho, float)
    if not np.isfinite(rho[0]):
        return None, "no space weather for the prediction start: constant decay"
    ratio = rho / rho[0]
    note = (f"decay scaled by the flux forecast ({'/'.join(sorted(status))}): "
            f"x{ratio.min():.2f}..x{ratio.max():.2f} over {horizon_days:.0f} days")
    return (lambda tq: np.interp(np.asarray(tq, float), tt, ratio)), note


def _ascii(text: str) -> str:
    """OPM comments are ASCII (CCSDS 502.0 KVN): the plan message with its symbols spelled out."""
    for a, b in (("Δ", "d"), ("κ", "kappa"), ("²", "^2"), ("±", "+/-"), ("µ", "u"), ("°", " deg")):
        text = text.replace(a, b)
    return text.encode("ascii", "replace").decode("ascii")


def _utc(t_tt_s: float) -> np.datetime64:
    """UTC label of a TT epoch, rounded to the microsecond (the load's and the table's resolution)."""
    lab = np.asarray(ts.tt_s_to_utc(np.array([t_tt_s])))[0].astype("datetime64[ns]").astype(np.int64)
    return np.datetime64(int((lab + 500) // 1000) * 1000, "ns")


CORRECTION_ATTEMPTS = 4
CORRECTION_FACTOR = 1.2
CORRECTION_PAD_M = 10.0


def corrected_plan(pp, ver, p, plan, check):
    """An operator's correction of a plan whose propagation check left the band: the restart point
    (east) or the west turn point the plan aims at is moved inward by ``CORRECTION_FACTOR`` times the
    excess the propagation showed plus ``CORRECTION_PAD_M`` (10 m: an aim point that only just
    reaches the edge is not a plan), the plan is redone (``plan(restart_m, west_m)``) and checked
    again (``check(plan)``), at most ``CORRECTION_ATTEMPTS`` times; each attempt moves on from the
    previous attempt's aim points (the corrections accumulate). The periodic node-longitude terms of
    the weeks ahead, and a cycle's drift acceleration a few per cent off the horizon's, can exceed the
    margin taken from the prediction's fit residuals; this uses the propagated truth instead. Returns
    the first passing plan, else the one with the smallest excess (its message says what was done)."""
    best = (pp, ver)

    def excess(v):
        return max(v.sim_offset_max_m - p.band_m, -p.band_m - v.sim_offset_min_m, 0.0)

    notes = []
    r_cur = min(p.restart_m, p.band_m - pp.margin_m)
    w_cur = -r_cur if p.west_turn_m is None else max(p.west_turn_m, -(p.band_m - pp.margin_m))
    for _ in range(CORRECTION_ATTEMPTS):
        if ver.passed:
            break
        east, west = ver.sim_offset_max_m - p.band_m, -p.band_m - ver.sim_offset_min_m
        if east <= 0 and west <= 0:          # failed on the e-vector, not the band: nothing to move
            break
        r_new = r_cur - (CORRECTION_FACTOR * east + CORRECTION_PAD_M) if east > 0 else r_cur
        w_new = w_cur + (CORRECTION_FACTOR * west + CORRECTION_PAD_M) if west > 0 else w_cur
        if r_new - w_new < 0.2 * p.band_m:
            notes.append("no room left in the band for a corrected cycle")
            break
        q = plan(r_new, w_new)
        if not q.burns:
            break
        qv = check(q)
        notes.append(f"corrected after the propagation check: restart {r_cur:.0f} -> {r_new:.0f} m, west turn "
                     f"{w_cur:.0f} -> {w_new:.0f} m ({'passed' if qv.passed else 'failed'})")
        pp, ver, r_cur, w_cur = q, qv, r_new, w_new
        if excess(qv) < excess(best[1]):
            best = (q, qv)
    if not ver.passed:
        pp, ver = best
    if notes:
        pp.message += "; " + "; ".join(notes)
    return pp, ver


def build_plan(t_tt_s, r_gcrf_m, v_gcrf_mps, cfg: dict, date: str, satellite: str,
               grid, space_weather=None, verify: bool | None = None,
               force=None, drag_scale: float = 1.0) -> PlanBundle:
    """Plan (and verify) from a predicted ephemeris; pure except for the propagation. See the module doc."""
    from ops.propagator import ForceModel, Spacecraft
    from products.ccsds.opm import OPM, OPMManeuver, write_opm
    from products.uplink.maneuver import write_maneuver_load

    t = np.asarray(t_tt_s, float)
    r = np.asarray(r_gcrf_m, float)
    v = np.asarray(v_gcrf_mps, float)
    p = plan_inputs(cfg)
    man = cfg["maneuver"]
    lon_ref, dlong = grid, grid.dlong_deg          # the grid object stands for lon_ref (ops.nodes.ground_track_error)
    force = force or ForceModel.from_mission(cfg)
    horizon_s = float(man["horizon_days"]) * 86400.0
    scale_fn, scale_note = None, ""
    if horizon_s > (t[-1] - t[0]) + 3600.0:
        # the offset over the coming weeks: the predicted state propagated over the horizon with the same
        # force model and the space-weather forecast (60 s samples, node events)
        from ops.propagator import propagate

        sc0 = Spacecraft(p.mass_kg, p.area_m2, p.cd, drag_scale=drag_scale)
        ext = propagate(t[0], r[0], v[0], t[0] + np.arange(0.0, horizon_s + 30.0, 60.0), force=force,
                        spacecraft=sc0, events=("ascending_node", "descending_node"), space_weather=space_weather,
                        max_step_s=pv.PLAN_MAX_STEP_S)
        tp, rp_, vp = ext.t_tt_s, ext.r_m, ext.v_mps
        reference = ext
        nodes = pv.nodes_from_events(ext.events)
        scale_note = f"offsets over the {horizon_s / 86400:.0f}-day horizon propagated from the prediction's first state"
    else:
        tp, rp_, vp = t, r, v
        reference = None
        step = max(1, int(round(30.0 / max(np.median(np.diff(t)), 1e-3))))
        nc = find_nodes(t[::step], r[::step], v[::step])
        nodes = (nc.t_tt_s[nc.ascending], nc.lon_deg[nc.ascending], not bool(nc.ascending[0]))
        if space_weather is not None and force.drag_model == "nrlmsise00":
            scale_fn, scale_note = flux_decay_scale(space_weather, t, r, v, float(man["horizon_days"]))
    if nodes[0].size < 4:
        raise ValueError("the predicted ephemeris holds fewer than 4 ascending nodes")
    rev0 = int(grid.rev_of(nodes[0][0])[0])                          # the nodes stage's rev numbering
    if rev0 < 0:
        raise ValueError("the first predicted ascending node has no RGT in the stored reference set")
    def plan(restart_m, west_m):
        return pv.plan_from_prediction(tp, rp_, vp, nodes, lon_ref, dlong, rev0, p.band_m, restart_m, west_m,
                                       float(man["horizon_days"]) * 86400.0, p.mass_kg, p.thrust_n, p.isp_s,
                                       mode=p.burn_mode, decay_scale=scale_fn)

    pp = plan(p.restart_m, p.west_turn_m)
    ver = None
    do_verify = bool(man["verify"]) if verify is None else verify
    if pp.burns and do_verify:
        sc = Spacecraft(p.mass_kg, p.area_m2, p.cd, drag_scale=drag_scale, isp_s=p.isp_s)

        def check(q):
            span = float(man["verify_days"]) * 86400.0 or (q.t_edge_tt_s - t[0] + q.cycle_s)
            return pv.verify_plan(t[0], r[0], v[0], q, span, force, sc, lon_ref, dlong, rev0, p.band_m,
                                  space_weather=space_weather, reference=reference)

        ver = check(pp)
        pp, ver = corrected_plan(pp, ver, p, plan, check)
    if scale_note:
        pp.message += f"; {scale_note}"
    plan_id = f"{satellite}-{date}"
    status = "not_run" if ver is None else ver.status
    common = dict(date=date, satellite=satellite, plan_id=plan_id, decay_m_per_day=pp.decay.decay_m_per_day,
                  cycle_days=pp.cycle_s / 86400.0, band_m=p.band_m, pred_offset_min_m=pp.pred_offset_min_m,
                  pred_offset_max_m=pp.pred_offset_max_m, verification_status=status,
                  verified=None if ver is None else ver.passed,
                  sim_offset_min_m=None if ver is None else ver.sim_offset_min_m,
                  sim_offset_max_m=None if ver is None else ver.sim_offset_max_m,
                  pred_dex=None if ver is None else ver.pred_dex, pred_dey=None if ver is None else ver.pred_dey,
                  sim_dex=None if ver is None else ver.sim_dex, sim_dey=None if ver is None else ver.sim_dey)
    msg = pp.message + ("" if ver is None else f"; verification {ver.message}")
    if pp.burns and ver is None:
        msg += "; verification not run (maneuver.verify = false)"
    rows, burns = [], []
    mid = f"M{date.replace('-', '')}"
    for k, pb in enumerate(pp.burns, start=1):
        b = pb.burn
        t_imp = ver.burn_epochs_tt_s[k - 1] if ver is not None and len(ver.burn_epochs_tt_s) == len(pp.burns) else pb.t_tt_s
        t_ign = t_imp - 0.5 * b.burn_s
        row = dict(common, maneuver_id=mid, kind="maintenance", burn_index=k, impulse_utc=_utc(t_imp),
                   impulse_tt_s=t_imp, ignition_utc=_utc(t_ign), ignition_tt_s=t_ign, arg_lat_deg=b.arg_lat_deg,
                   dv_r_mps=b.dv_r_mps, dv_t_mps=b.dv_t_mps, dv_n_mps=b.dv_n_mps, burn_s=b.burn_s,
                   burn_exact_s=b.burn_exact_s, fuel_kg=b.fuel_kg, mass_before_kg=b.mass_before_kg,
                   mass_after_kg=b.mass_after_kg, delta_sma_m=b.delta_sma_m, sma_before_m=b.sma_before_m,
                   ex_after=b.ex_after, ey_after=b.ey_after, offset_after_m=p.restart_m, message=msg)
        rows.append(row)
        burns.append(row)
    if not rows:
        due = "" if pp.t_edge_tt_s is None else f" (band edge {pp.edge} at {ts.format_iso_utc(_utc(pp.t_edge_tt_s))[0]})"
        rows.append(dict(common, maneuver_id="", kind="none", burn_index=0, message=msg + due))
    sch = schemas.get("maneuver_plan")
    trows = [{k: (int(v.astype("datetime64[ns]").astype(np.int64)) if isinstance(v, np.datetime64) else v)
              for k, v in r.items()} for r in rows]
    table = sch.conform(pa.Table.from_pylist(trows, schema=sch.schema))
    opm_text = load_text = None
    if burns:
        created = np.datetime64(date, "ns")
        load_text = write_maneuver_load(cfg["mission"]["name"], satellite, f"MAN-{satellite}-{date}", created,
                                        burns, p.thrust_n)
        m = OPM(object_name=cfg["mission"]["name"], object_id=satellite, epoch_utc=_utc(float(t[0])),
                r_m=tuple(r[0]), v_mps=tuple(v[0]), creation_utc=created, mass_kg=p.mass_kg,
                drag_area_m2=p.area_m2, drag_coeff=p.cd, comments=[f"rgtops maneuver plan {plan_id}", _ascii(msg)[:200]],
                maneuvers=[OPMManeuver(b["ignition_utc"], b["burn_s"], -b["fuel_kg"], "RTN",
                                       (b["dv_r_mps"], b["dv_t_mps"], b["dv_n_mps"]),
                                       [f"burn {b['burn_index']} of {b['maneuver_id']}, impulse "
                                        f"{ts.format_iso_utc(b['impulse_utc'])[0]}, u {b['arg_lat_deg']:.3f} deg"])
                           for b in burns])
        opm_text = write_opm(m)
    return PlanBundle(table, pp, ver, opm_text, load_text, burns, msg)


def _read_prediction(ctx: StageContext):
    p = read_predicted(ctx.warehouse, ctx.date, ctx.satellite)
    if p is None:
        return None
    t, meta = p.table, {}
    if "force_model" in t.column_names and t.column("force_model")[0].as_py():
        meta["force_model"] = t.column("force_model")[0].as_py()
    if "drag_scale" in t.column_names and t.column("drag_scale")[0].as_py() is not None:
        meta["drag_scale"] = float(t.column("drag_scale")[0].as_py())
    return (p.t_tt_s, p.r_gcrf_m, p.v_gcrf_mps), meta


PENDING_NOTE = "no new plan until it has been flown"    # in the message of a pending day's row


def is_pending(row: dict) -> bool:
    """Whether a ``maneuver_plan`` row is the one of a day that made no plan because a commanded
    maneuver was pending (:func:`pending_table`): the burns planned before stand."""
    return row.get("kind") == "none" and PENDING_NOTE in (row.get("message") or "")


def pending_table(date: str, satellite: str, band_m: float, message: str) -> pa.Table:
    """The one ``kind = none`` row of a day whose plan waits for a commanded maneuver."""
    sch = schemas.get("maneuver_plan")
    row = dict(date=date, satellite=satellite, plan_id=f"{satellite}-{date}", maneuver_id="", kind="none",
               burn_index=0, band_m=band_m, verification_status="not_run", message=message)
    return sch.conform(pa.Table.from_pylist([row], schema=sch.schema))


def write_products(ctx: StageContext, load_text: str | None, opm_text: str | None) -> list[str]:
    """Write the day's maneuver load and OPM atomically (their paths returned); a product with no text is
    removed, so a re-run that no longer plans a burn does not leave an earlier plan's products."""
    folder = ctx.warehouse.root / "products" / ctx.date
    outs = []
    for name, text in ((f"maneuver_{ctx.satellite}_{ctx.date}.load", load_text),
                       (f"maneuver_{ctx.satellite}_{ctx.date}.opm", opm_text)):
        path = folder / name
        if text is not None:
            atomic_write_bytes(path, text.encode("ascii"))
            outs.append(str(path))
        elif path.exists():
            path.unlink()
    return outs


def run(ctx: StageContext) -> StageResult:
    from pipeline.maneuver_inputs import commanded_burns
    from pipeline.spaceweather_io import series_from_config

    wh = ctx.warehouse
    if ctx.date not in wh.dates("predicted_ephemeris"):
        return StageResult("no_input", message=f"no predicted_ephemeris for {ctx.date}")
    got = _read_prediction(ctx)
    if got is None:
        return StageResult("no_input", message=f"no predicted_ephemeris rows of {ctx.satellite} on {ctx.date}")
    cfg = ctx.config
    t_pred = got[0][0]
    pending = commanded_burns(wh, ctx.satellite, np.datetime64(ctx.date, "ns"), float(t_pred[0]) - 1e-6,
                              float(t_pred[0]) + float(cfg["maneuver"]["horizon_days"]) * 86400.0)
    if pending:
        first = ts.format_iso_utc(ts.tt_s_to_utc(np.array([pending[0].t_tt_s])), 0)[0]
        msg = (f"commanded maneuver {', '.join(sorted({c.maneuver_id for c in pending}))} pending ({len(pending)} burns, "
               f"first at {first}, ΔV_t {sum(c.dv_rtn_mps[1] for c in pending):+.4f} m/s): {PENDING_NOTE} "
               f"(the prediction includes it)")
        table = pending_table(ctx.date, ctx.satellite, plan_inputs(cfg).band_m, msg)
        outs = [str(wh.write("maneuver_plan", table, date=ctx.date))] + write_products(ctx, None, None)
        return StageResult("ok", rows=1, message=msg, outputs=outs)
    sw = None
    if cfg["force_model"]["drag_model"] == "nrlmsise00" or '"nrlmsise00"' in (got[1].get("force_model") or ""):
        sw = series_from_config(cfg["atmosphere"], wh)
    pred, meta = got
    try:
        from ops.propagator import ForceModel

        # verify with the prediction's own force model and drag scale (what produced the input)
        force = ForceModel.from_dict(json.loads(meta["force_model"])) if "force_model" in meta else None
        grid = grid_for(wh, cfg, ctx.satellite)
        bundle = build_plan(*pred, cfg, ctx.date, ctx.satellite, grid, space_weather=sw, force=force,
                            drag_scale=meta.get("drag_scale", 1.0))
    except (ValueError, LookupError) as exc:
        return StageResult("failed", message=f"maneuver planning: {exc}")
    outs = [str(wh.write("maneuver_plan", bundle.table, date=ctx.date))]
    outs += write_products(ctx, bundle.load_text, bundle.opm_text)
    status = "ok"
    warnings = []
    if bundle.verification is not None and not bundle.verification.passed:
        status = "partial"
        warnings.append(f"plan verification failed: {bundle.verification.message}")
    return StageResult(status, rows=bundle.table.num_rows, message=bundle.message, warnings=warnings, outputs=outs)
