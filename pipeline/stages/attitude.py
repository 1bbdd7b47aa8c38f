"""Stage ``attitude``: the day's command quaternions, yaw regimes, targets of opportunity, AEM and load.

Inputs (date D covers [D, D+1) UTC): ``predicted_ephemeris`` of D (``epoch_tt_s, x_m .. vz_mps`` GCRF,
the satellite's rows), ``roll_profile`` of D (``epoch_tt_s, roll_arcsec``; rows without a finite roll
give ``no_roll`` epochs at roll 0), and the previous day's ``attitude_quaternions`` (its last regime and
its last regime change, so the hysteresis/dwell rule of :func:`ops.attitude.yaw_regime_timeline`
continues across days; a previous day without a change counts as "changed long ago"; its last yaw
continues an unfinished yaw slew). The targets of
opportunity come from the request file named by ``[attitude] targets_file`` (``schemas/targets.py``;
empty = none).

Grid: every ``[attitude] step_s`` from D 00:00 UTC inside the prediction span; states are Hermite
interpolated (``ops.interpolation``) unless the prediction is already on the grid; the roll is
interpolated linearly (a gap in the profile longer than 1.5 of its steps stays a gap).

Writes ``attitude_quaternions`` for D and the products ``<warehouse>/products/D/attitude_<sat>_D.aem``
(CCSDS AEM, ``[attitude] aem_version``; segments by :func:`products.ccsds.aem.compact_segments`: the
smooth nominal attitude every ``aem_step_s`` with LAGRANGE interpolation of ``aem_interpolation_degree``,
slews and target tracks at every epoch) and ``quaternions_<sat>_D.load`` (QUATERNION_TABLE), both
atomically (``pipeline.warehouse.atomic_write_bytes``), after parsing each back and verifying it:
the AEM by :func:`products.ccsds.aem.check_against` (records equal to the table, < 1e-12; the
interpolation at every table epoch within ``aem_tolerance_arcsec``), the load by
:func:`products.uplink.quaternion.verify_quaternion_load`.
A failed verification makes the result ``partial`` with the reason (the file is still written so the
products stage can list it as not released).
"""
from __future__ import annotations

import numpy as np
import pyarrow as pa

from ops import attitude as A
from ops import timescales as ts
from pipeline.ephemeris_io import read_predicted, states_on_grid
from pipeline.stages.base import StageContext, StageResult
from pipeline.warehouse import atomic_write_bytes
from schemas import base as schemas

NAME = "attitude"
VERSION = 1
INPUTS = ["predicted_ephemeris", "roll_profile", "attitude_quaternions"]
OUTPUTS = ["attitude_quaternions"]
INPUT_DAYS = {"predicted_ephemeris": (0, 0), "roll_profile": (0, 0), "attitude_quaternions": (-1, -1)}
INPUTS = [t for t in INPUTS if t in schemas.all_tables()]
ARCSEC_PER_RAD = 180.0 * 3600.0 / np.pi


def attitude_grid(t_tab_tt_s: np.ndarray, step_s: float, start_tt_s: float | None = None,
                  end_tt_s: float | None = None) -> np.ndarray:
    """Epochs ``start + k·step_s`` (start default: the first tabulated epoch) inside the tabulated span
    and before ``end`` (exclusive)."""
    base = float(t_tab_tt_s[0]) if start_tt_s is None else float(start_tt_s)
    lo = max(base, float(t_tab_tt_s[0]))
    hi = float(t_tab_tt_s[-1]) if end_tt_s is None else min(float(end_tt_s) - 1e-6, float(t_tab_tt_s[-1]))
    k0 = int(np.ceil((lo - base) / step_s - 1e-9))
    k1 = int(np.floor((hi - base) / step_s + 1e-9))
    return base + step_s * np.arange(k0, k1 + 1, dtype=float)


def roll_on_grid(t_roll, roll_arcsec, t_grid) -> np.ndarray:
    """Roll (rad) at the grid epochs by linear interpolation between finite samples; NaN outside the
    profile and inside gaps longer than 1.5 profile steps."""
    t_roll = np.asarray(t_roll, float)
    roll = np.asarray(roll_arcsec, float)
    out = np.full(t_grid.size, np.nan)
    ok = np.isfinite(roll)
    if ok.sum() < 1:
        return out
    tr, rr = t_roll[ok], roll[ok]
    step = float(np.median(np.diff(t_roll))) if t_roll.size > 1 else 1.0
    k = np.clip(np.searchsorted(tr, t_grid, side="right") - 1, 0, max(tr.size - 2, 0))
    if tr.size == 1:
        near = np.abs(t_grid - tr[0]) <= 1e-6
        out[near] = rr[0]
        return out / ARCSEC_PER_RAD
    inside = (t_grid >= tr[0] - 1e-6) & (t_grid <= tr[-1] + 1e-6) & ((tr[k + 1] - tr[k]) <= 1.5 * step + 1e-6)
    vals = np.interp(t_grid, tr, rr)
    out[inside] = vals[inside]
    return out / ARCSEC_PER_RAD


def attitude_for_config(t, r, v, roll_rad, cfg: dict, targets=None, history: dict | None = None) -> A.AttitudeTable:
    """:func:`ops.attitude.compute_attitude` with the mission config's [attitude]/[pointing] keys."""
    att, pnt = cfg["attitude"], cfg["pointing"]
    bore = np.asarray(pnt["boresight_body"], float)
    if not np.allclose(bore / np.linalg.norm(bore), [0.0, 0.0, 1.0]):
        raise ValueError("[pointing] boresight_body must be +Z ([0, 0, 1]): the body frame of DESIGN.md "
                         "puts the laser on +Z")
    history = history or {}
    return A.compute_attitude(
        t, r, v, roll_rad, threshold_deg=att["yaw_beta_threshold_deg"], hysteresis_deg=att["hysteresis_deg"],
        min_dwell_s=att["min_dwell_s"], max_slew_rate_degps=att["max_slew_rate_degps"],
        initial_regime=history.get("regime"), last_switch_tt_s=history.get("last_switch_tt_s"),
        targets=targets, roll_limit_deg=pnt["roll_limit_deg"], track_s=att["target_track_s"],
        max_track_rate_degps=att["max_track_rate_degps"], initial_yaw_deg=history.get("yaw_deg"),
        initial_yaw_tt_s=history.get("yaw_epoch_tt_s"))


def table_from_attitude(att: A.AttitudeTable) -> pa.Table:
    """The ``attitude_quaternions`` rows (conformed to the schema)."""
    spec = schemas.get("attitude_quaternions")
    t = pa.table({
        "epoch_utc": pa.array(ts.tt_s_to_utc(att.t_tt_s).astype("datetime64[ns]")),
        "epoch_tt_s": att.t_tt_s,
        "q_x": att.q[:, 0], "q_y": att.q[:, 1], "q_z": att.q[:, 2], "q_w": att.q[:, 3],
        "roll_arcsec": att.roll_rad * ARCSEC_PER_RAD,
        "pitch_arcsec": att.pitch_rad * ARCSEC_PER_RAD,
        "yaw_deg": att.yaw_deg,
        "beta_prime_deg": att.beta_prime_deg,
        "regime": pa.array(list(att.regime), pa.string()),
        "mode": pa.array(list(att.mode), pa.string()),
        "target_name": pa.array(list(att.target_name), pa.string()),
    })
    return spec.conform(t)


def history_from_table(prev: pa.Table | None) -> dict:
    """Last regime and last regime change of the previous day's table (see the module doc)."""
    if prev is None or prev.num_rows == 0:
        return {}
    tt = prev.column("epoch_tt_s").to_numpy()
    o = np.argsort(tt)
    reg = np.asarray(prev.column("regime").to_pylist(), dtype=object)[o]
    tt = tt[o]
    ch = np.flatnonzero(reg[1:] != reg[:-1])
    out = {"regime": str(reg[-1]), "last_switch_tt_s": float(tt[ch[-1] + 1]) if ch.size else None}
    if "yaw_deg" in prev.column_names:
        out["yaw_deg"] = float(prev.column("yaw_deg").to_numpy(zero_copy_only=False)[o][-1])
        out["yaw_epoch_tt_s"] = float(tt[-1])
    return out


def render_products(att: A.AttitudeTable, cfg: dict, satellite: str, date: str,
                    creation_utc=None) -> tuple[str, str, list[str], bool]:
    """(AEM text, load text, verification messages, all verified) for a day's attitude."""
    from products.ccsds.aem import AemBlock, check_against, compact_segments, parse_aem, write_aem_segments
    from products.uplink.quaternion import select_records, verify_quaternion_load, write_quaternion_load

    att_cfg = cfg["attitude"]
    ep = ts.tt_s_to_utc(att.t_tt_s)
    created = creation_utc if creation_utc is not None else np.datetime64(f"{date}T00:00:00", "ns")
    regime_yaw = np.array([A.REGIME_YAW_DEG[r] for r in att.regime])
    slewing = np.abs(A.wrap_deg(np.asarray(att.yaw_deg, float) - regime_yaw)) > 1e-9
    tol = float(att_cfg["aem_tolerance_arcsec"])
    segs = compact_segments(att.t_tt_s, att.q, (att.mode == "nominal") & ~slewing,
                            step_s=float(att_cfg["aem_step_s"]), degree=int(att_cfg["aem_interpolation_degree"]),
                            tolerance_rad=0.5 * tol / ARCSEC_PER_RAD)
    aem = write_aem_segments([AemBlock(ep[i], att.q[i], m, d) for i, m, d in segs],
                             object_name=cfg["mission"]["name"], object_id=satellite,
                             version=att_cfg["aem_version"], creation_utc=created,
                             comments=[f"rgtops attitude {date}: q = q_B_GCRF (A = GCRF, B = SC_BODY_1 laser +Z)"])
    msgs, ok = [], True
    aem_ok, amsg, _ = check_against(parse_aem(aem, f"attitude_{satellite}_{date}.aem"), ep, att.q, tol)
    ok &= aem_ok
    msgs.append(f"AEM parsed back {'verified' if aem_ok else 'FAILED'}: {amsg}")
    idx = select_records(att.t_tt_s, att.mode, att.yaw_deg, regime_yaw, att_cfg["load_step_s"])
    load = write_quaternion_load(ep[idx], att.q[idx], att.mode[idx], mission=cfg["mission"]["name"],
                                 spacecraft=satellite, load_id=f"QUAT-{satellite}-{date}", creation_utc=created)
    lok, lmsg, _ = verify_quaternion_load(load, att.t_tt_s, att.q, tolerance_arcsec=att_cfg["load_tolerance_arcsec"])
    ok &= lok
    msgs.append(f"quaternion load {'verified' if lok else 'FAILED'}: {lmsg}")
    return aem, load, msgs, bool(ok)


def _read_states(ctx: StageContext):
    p = read_predicted(ctx.warehouse, ctx.date, ctx.satellite)
    return None if p is None else (p.t_tt_s, p.r_gcrf_m, p.v_gcrf_mps)


def _read_roll(ctx: StageContext):
    if "roll_profile" not in INPUTS or ctx.date not in ctx.warehouse.dates("roll_profile"):
        return None
    t = ctx.warehouse.read("roll_profile", [ctx.date])
    for idc in ("object_id", "satellite"):
        if idc in t.column_names:
            t = t.filter(pa.array(np.asarray(t.column(idc).to_pylist(), dtype=object) == ctx.satellite))
            break
    tt = t.column("epoch_tt_s").to_numpy(zero_copy_only=False)
    roll = t.column("roll_arcsec").to_numpy(zero_copy_only=False).astype(float)   # nulls -> NaN, as before
    o = np.argsort(tt)
    return tt[o], roll[o]


def run(ctx: StageContext) -> StageResult:
    wh, cfg = ctx.warehouse, ctx.config
    if "predicted_ephemeris" not in INPUTS or ctx.date not in wh.dates("predicted_ephemeris"):
        return StageResult("no_input", message=f"no predicted_ephemeris for {ctx.date}")
    states = _read_states(ctx)
    if states is None:
        return StageResult("no_input", message=f"no predicted_ephemeris rows of {ctx.satellite} on {ctx.date}")
    t_tab, r_tab, v_tab = states
    d0, d1 = ts.utc_day_bounds_tt_s(ctx.date)
    grid = attitude_grid(t_tab, float(cfg["attitude"]["step_s"]), d0, d1)
    if grid.size < 2:
        return StageResult("no_input", message=f"predicted_ephemeris does not cover {ctx.date}")
    r, v = states_on_grid(t_tab, r_tab, v_tab, grid)
    warnings = []
    rp = _read_roll(ctx)
    if rp is None:
        roll = np.zeros(grid.size)
        warnings.append(f"no roll_profile for {ctx.date}: nominal attitude with zero roll")
    else:
        roll = roll_on_grid(rp[0], rp[1], grid)
    targets = []
    tf = cfg["attitude"]["targets_file"]
    if tf:
        from pipeline.ingest.base import IngestError
        from pipeline.ingest.targets import read_targets_file

        try:
            targets, _ = read_targets_file(tf)
        except IngestError as exc:
            return StageResult("failed", message=f"targets file: {exc}")
    from datetime import date as _date, timedelta

    prev_date = (_date.fromisoformat(ctx.date) - timedelta(days=1)).isoformat()
    prev = wh.read("attitude_quaternions", [prev_date]) if prev_date in wh.dates("attitude_quaternions") else None
    try:
        att = attitude_for_config(grid, r, v, roll, cfg, targets, history_from_table(prev))
    except ValueError as exc:
        return StageResult("failed", message=f"attitude: {exc}")
    table = table_from_attitude(att)
    outs = [str(wh.write("attitude_quaternions", table, date=ctx.date))]
    aem, load, vmsgs, verified = render_products(att, cfg, ctx.satellite, ctx.date)
    folder = wh.root / "products" / ctx.date
    for name, text in ((f"attitude_{ctx.satellite}_{ctx.date}.aem", aem),
                       (f"quaternions_{ctx.satellite}_{ctx.date}.load", load)):
        path = folder / name
        atomic_write_bytes(path, text.encode("ascii"))
        outs.append(str(path))
    n_no_roll = int(np.count_nonzero(att.mode == "no_roll"))
    if n_no_roll:
        warnings.append(f"{n_no_roll} epochs without a roll value (roll 0)")
    sw = "; ".join(f"{ts.format_iso_utc(ts.tt_s_to_utc(np.array([s['epoch_tt_s']])), 0)[0]} {s['from']}->{s['to']}"
                   for s in att.timeline.switches) or "none"
    acc = [p for p in att.passes if p.accepted]
    refused = [f"{p.name}: {p.reason}" for p in att.passes if not p.accepted and p.reason]
    msg = (f"{table.num_rows} quaternions; beta' {att.beta_prime_deg.min():.2f}..{att.beta_prime_deg.max():.2f} deg; "
           f"yaw regime changes: {sw}; targets: {len(acc)} accepted, {len(refused)} refused; " + " | ".join(vmsgs))
    warnings += refused[:20]
    status = "ok" if verified else "partial"
    return StageResult(status, rows=table.num_rows, message=msg, warnings=warnings, outputs=outs)
