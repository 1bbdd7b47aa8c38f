"""Stage ``roll_polynomials``: fit day D's roll profile and render the roll uplink load.

Input: ``roll_profile`` of D (the 1 Hz truth; ``ok`` rows). Fit (``ops.polyfit``, [pointing]): the GLAS
fixed scheme — consecutive ``segment_s`` segments of ``order`` over [D, D+1) — or, with ``adaptive =
true``, adaptive boundaries under ``tolerance_arcsec``; basis ``basis``, norm ``fit_method``. Outputs:
the ``roll_polynomials`` partition D and the load ``<warehouse>/products/D/roll_<D>.load``
(``products.uplink.roll``), verified from its parsed text against the truth before the stage returns:
a load over the tolerance is still written (for inspection) but the stage is ``partial`` and the
products stage refuses to release it; the message says why.
"""
from __future__ import annotations

import numpy as np
import pyarrow as pa

from ops import polyfit
from ops import timescales as ts
from pipeline.stages.base import StageContext, StageResult
from pipeline.warehouse import atomic_write_bytes
from products.uplink.roll import verify_roll_load, write_roll_load
from schemas import base as schemas

NAME = "roll_polynomials"
VERSION = 1
INPUTS = ["roll_profile"]
OUTPUTS = ["roll_polynomials"]
INPUT_DAYS = {"roll_profile": (0, 0)}


def _us(t_tt_s) -> np.ndarray:
    ns = ts.tt_s_to_utc(np.asarray(t_tt_s, float)).astype("datetime64[ns]").astype(np.int64)
    return (((ns + 500) // 1000) * 1000).astype("datetime64[ns]")


def segments_table(segs: list[polyfit.RollSegment], scheme: str, method: str) -> pa.Table:
    st = np.array([s.start_tt_s for s in segs])
    en = np.array([s.end_tt_s for s in segs])
    data = {
        "segment": np.arange(len(segs), dtype=np.int32),
        "start_utc": pa.array(_us(st), pa.timestamp("ns", tz="UTC")),
        "end_utc": pa.array(_us(en), pa.timestamp("ns", tz="UTC")),
        "start_tt_s": st, "end_tt_s": en,
        "duration_s": np.array([s.duration_s for s in segs]),
        "order": np.array([s.order for s in segs], dtype=np.int32),
        "basis": [s.basis for s in segs],
        "coefficients_arcsec": pa.array([list(s.coefs) for s in segs], pa.list_(pa.float64())),
        "rms_error_arcsec": np.array([s.rms_error_arcsec for s in segs]),
        "max_error_arcsec": np.array([s.max_error_arcsec for s in segs]),
        "n_samples": np.array([s.n_samples for s in segs], dtype=np.int32),
        "scheme": [scheme] * len(segs), "fit_method": [method] * len(segs),
    }
    return schemas.get("roll_polynomials").conform(pa.table(data))


def fit_day(t, y, d0, d1, pc: dict):
    """The configured fit over [d0, d1): (segments, scheme)."""
    if pc["adaptive"]:
        ok = np.isfinite(y)
        ar = polyfit.fit_adaptive(t[ok], y[ok], float(pc["tolerance_arcsec"]), basis=pc["basis"],
                                  method=pc["fit_method"], end_tt_s=d1)
        return ar.segments, "adaptive"
    return polyfit.fit_fixed(t, y, d0, d1, float(pc["segment_s"]), int(pc["order"]), pc["basis"],
                             pc["fit_method"]), "fixed"


def run(ctx: StageContext) -> StageResult:
    wh, cfg = ctx.warehouse, ctx.config
    pc = cfg["pointing"]
    if ctx.date not in wh.dates("roll_profile"):
        return StageResult("no_input", message=f"no roll_profile for {ctx.date}")
    t_in = wh.read("roll_profile", [ctx.date])
    t = t_in.column("epoch_tt_s").to_numpy()
    y = np.asarray(t_in.column("roll_arcsec").to_pylist(), dtype=float)
    o = np.argsort(t)
    t, y = t[o], y[o]
    if np.isfinite(y).sum() < 100:
        return StageResult("no_input", message=f"roll_profile of {ctx.date} has {int(np.isfinite(y).sum())} "
                                               "valid epochs")
    d0, d1 = ts.utc_day_bounds_tt_s(ctx.date)
    try:
        segs, scheme = fit_day(t, y, d0, d1, pc)
    except ValueError as exc:
        return StageResult("failed", message=f"roll fit: {exc}")
    table = segments_table(segs, scheme, pc["fit_method"])
    out = wh.write("roll_polynomials", table, date=ctx.date)
    created = np.datetime64(f"{ctx.date}T00:00:00", "ns") - np.timedelta64(1, "D")   # deterministic bytes
    text = write_roll_load(segs, mission=cfg["mission"]["name"], spacecraft=ctx.satellite,
                           load_id=f"ROLL-{ctx.satellite}-{ctx.date}", creation_utc=created)
    path = wh.root / "products" / ctx.date / f"roll_{ctx.date}.load"
    atomic_write_bytes(path, text.encode("ascii"))
    ver = verify_roll_load(text, t, y, float(pc["tolerance_arcsec"]), file=path.name)
    ncoef = sum(s.order + 1 for s in segs)
    warnings = []
    n_bad = int(np.sum(~np.isfinite(y)))
    if n_bad:
        warnings.append(f"{n_bad} profile epochs without a roll (not fitted)")
    msg = f"{scheme} set: {len(segs)} segments, {ncoef} coefficients; {ver.message()}"
    return StageResult("ok" if ver.released else "partial", rows=table.num_rows, message=msg,
                       warnings=warnings, outputs=[str(out), str(path)])
