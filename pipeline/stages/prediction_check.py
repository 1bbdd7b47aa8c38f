"""Stage ``prediction_check``: the prediction issued for D − 1 against the ephemeris of D − 1 that day D's
batch received — the real prediction error, per day, in RTN (``schemas/prediction_check.py``).

The ``predicted_ephemeris`` partition D − 1 (propagated from the fit to the positions before
D − 1 00:00) is interpolated at the ingested ``ephemeris`` epochs in [D − 1 00:00, D − 1 00:00 +
horizon] (``ops.orbit_fit.prediction_error_rtn``) for every ``prediction_check.horizons_s``; one row per
horizon with RMS and largest differences per axis and the largest 3-D difference. The first day of
the record (no prediction issued before D): ``ok``, no rows, and the message says so; no prediction for
D − 1 after earlier ones, or no ephemeris in its span: ``no_input`` with the reason.
"""
from __future__ import annotations

import datetime as dt

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from ops import orbit_fit as of
from ops import timescales
from pipeline.stages.base import StageContext, StageResult
from pipeline.stages.orbit_fit import _ts
from schemas import base as schemas

NAME = "prediction_check"
VERSION = 1
INPUTS = ["predicted_ephemeris", "ephemeris"]
OUTPUTS = ["prediction_check"]
REQUIRES: list[str] = []          # it checks yesterday's prediction, not today's
INPUT_DAYS = {"predicted_ephemeris": (-1, -1), "ephemeris": (-2, 0)}


def check_rows(date: str, sat: str, pred: dict, t_obs, r_obs, horizons_s) -> list[dict]:
    """The prediction_check rows for one day: ``pred`` holds t_tt_s, r_m, v_mps (GCRF) of the prediction
    and its ``start_tt_s`` (D − 1 00:00 TT), ``prediction_date`` and ``fit_epoch_utc``."""
    t, d = of.prediction_error_rtn(pred["t_tt_s"], pred["r_m"], pred["v_mps"], t_obs, r_obs)
    rows = []
    for h in horizons_s:
        m = t <= pred["start_tt_s"] + float(h) + 1e-6
        if m.sum() < 2:
            continue
        dh = d[m]
        rms = np.sqrt(np.mean(dh ** 2, axis=0))
        mx = np.abs(dh).max(axis=0)
        rows.append({"date": date, "satellite": sat, "prediction_date": pred["prediction_date"],
                     "horizon_s": float(h), "start_utc": _ts(t[m][0])[0].as_py(), "end_utc": _ts(t[m][-1])[0].as_py(),
                     "n_points": int(m.sum()), "rms_radial_m": float(rms[0]), "rms_along_m": float(rms[1]),
                     "rms_cross_m": float(rms[2]), "max_abs_radial_m": float(mx[0]),
                     "max_abs_along_m": float(mx[1]), "max_abs_cross_m": float(mx[2]),
                     "along_at_end_m": float(dh[-1, 1]), "max_3d_m": float(np.linalg.norm(dh, axis=1).max()),
                     "fit_epoch_utc": pred["fit_epoch_utc"]})
    return rows


def run(ctx: StageContext) -> StageResult:
    from pipeline.ingest.service import load_ephemeris

    cfg, wh, sat = ctx.config, ctx.warehouse, ctx.satellite
    prev = (dt.date.fromisoformat(ctx.date) - dt.timedelta(days=1)).isoformat()
    have = wh.dates("predicted_ephemeris")
    if prev not in have:
        if not any(d < ctx.date for d in have):
            # the first day of the record: there is no earlier prediction to check, by construction
            path = wh.write("prediction_check", schemas.get("prediction_check").empty(), date=ctx.date)
            return StageResult("ok", rows=0, outputs=[str(path)],
                               message=f"nothing to check yet: no prediction was issued before {ctx.date}")
        return StageResult("no_input", message=f"no predicted_ephemeris for {prev} (yesterday) to check")
    p = wh.read("predicted_ephemeris", [prev], filter=pc.field("object_id") == sat)
    if p.num_rows < 2:
        return StageResult("no_input", message=f"no prediction of {sat} issued for {prev}")
    p = p.sort_by("epoch_tt_s")
    col = lambda *n: np.column_stack([p.column(c).to_numpy(zero_copy_only=False) for c in n])  # noqa: E731
    t0, _ = timescales.utc_day_bounds_tt_s(prev)
    pred = {"t_tt_s": p.column("epoch_tt_s").to_numpy(zero_copy_only=False), "r_m": col("x_m", "y_m", "z_m"),
            "v_mps": col("vx_mps", "vy_mps", "vz_mps"), "start_tt_s": t0, "prediction_date": prev,
            "fit_epoch_utc": p.column("fit_epoch_utc")[0].as_py()}
    horizons = [float(h) for h in cfg["prediction_check"]["horizons_s"]]
    try:
        e = load_ephemeris(wh, sat, t0, t0 + max(horizons))
    except ValueError as exc:
        return StageResult("no_input", message=f"no ephemeris of {sat} in the span of the {prev} prediction: {exc}")
    rows = check_rows(ctx.date, sat, pred, e.t_tt_s, e.r_gcrf_m, horizons)
    if not rows:
        return StageResult("no_input", message=f"no ephemeris of {sat} inside the {prev} prediction")
    sch = schemas.get("prediction_check")
    tab = sch.conform(pa.Table.from_pylist(rows, schema=sch.schema))
    path = wh.write("prediction_check", tab, date=ctx.date)
    last = rows[-1]
    return StageResult("ok", rows=len(rows), outputs=[str(path)],
                       message=f"prediction of {prev} vs {last['n_points']} ephemeris epochs over "
                               f"{last['horizon_s'] / 3600:g} h: RMS R/T/N {last['rms_radial_m']:.2f}/"
                               f"{last['rms_along_m']:.2f}/{last['rms_cross_m']:.2f} m, along-track at the end "
                               f"{last['along_at_end_m']:+.2f} m, max 3-D {last['max_3d_m']:.2f} m")
