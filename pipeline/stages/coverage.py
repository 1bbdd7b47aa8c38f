"""Stage ``coverage``: equator coverage of the current cycle from the ``node_crossings`` table.

Takes the satellite's node crossings up to the end of ``ctx.date`` (UTC) within the window
(``COVERAGE_WINDOW_DAYS`` back; a TMLA cycle is 220-230 days), keeps the latest
``n_min_crossings`` of them (the theoretical minimum 2πRₑ/(swath − overlap), TMLA section 5; fewer
when the cycle is not complete yet, and the summary says so) and writes ``coverage_crossings`` (the
crossings sorted by longitude with spacing, gap and overlap) and ``coverage_summary`` (one row:
``ops.coverage.equator_coverage``) for the date. Config: ``[coverage] swath_km, overlap_km,
n_crossings, histogram_bin_km``.

Incremental (issue 15: the day's cost must not grow with the warehouse): when the previous day's
``coverage_crossings`` exist, the crossings are those (the latest N of D−1's window, cut at the start
of D's window) and the day's own ``node_crossings`` — the same latest N as reading the whole window,
since a crossing among the latest N to D is either of day D or among the latest N to D−1 (induction
from the first day). Only without a previous day's partition (the first day, a day after one with no
coverage at all) is the window read, partition by partition; those earlier node crossings then lie
before the first batch, outside the fingerprint, as the runner's "days before mission.start_date" are.
"""
from __future__ import annotations

import numpy as np
import pyarrow as pa

from ops import repeat as rp
from ops.coverage import equator_coverage
from pipeline.stages.base import StageContext, StageResult
from schemas import base as schemas

NAME = "coverage"
VERSION = 1
COVERAGE_WINDOW_DAYS = 240
INPUTS = ["node_crossings", "coverage_crossings"]
REQUIRES = ["node_crossings"]
OUTPUTS = ["coverage_crossings", "coverage_summary"]
INPUT_DAYS = {"node_crossings": (0, 0), "coverage_crossings": (-1, -1)}


def n_crossings_wanted(cfg: dict) -> int:
    cov = cfg["coverage"]
    if cov["n_crossings"] > 0:
        return int(cov["n_crossings"])
    return rp.n_min_crossings((cov["swath_km"] - cov["overlap_km"]) * 1e3)


def coverage_tables(epoch_utc, direction, lon_deg, cfg: dict, date: str, satellite: str,
                    n_crossings: int | None = None, take: str = "last"):
    """(coverage_crossings table, coverage_summary table, CoverageReport) of time-ordered crossings.

    ``take`` = ``last`` keeps the latest ``n_crossings`` (a cycle to date), ``first`` the earliest
    (TMLA: the first N_min crossings of a run)."""
    epoch = np.asarray(epoch_utc).astype("datetime64[ns]")
    lon = np.asarray(lon_deg, dtype=float)
    direction = np.asarray(direction).astype(str)
    order = np.argsort(epoch, kind="stable")
    epoch, lon, direction = epoch[order], lon[order], direction[order]
    n_min = n_crossings_wanted(cfg)
    n = min(n_crossings or n_min, lon.size)
    sl = slice(lon.size - n, lon.size) if take == "last" else slice(0, n)
    epoch, lon, direction = epoch[sl], lon[sl], direction[sl]
    cov = cfg["coverage"]
    swath_m = cov["swath_km"] * 1e3
    rep = equator_coverage(lon, swath_m, bin_km=cov["histogram_bin_km"])
    o = rep.order
    sp = rep.spacing_km
    cross = pa.table({
        "date": [date] * n, "satellite": [satellite] * n,
        "epoch_utc": pa.array(epoch[o].astype("datetime64[ns]"), pa.timestamp("ns")).cast(schemas.TS_UTC),
        "direction": direction[o].tolist(), "lon_deg": rep.lon_sorted_deg, "rank": np.arange(n, dtype=np.int64),
        "spacing_km": sp, "gap_km": np.maximum(sp - rep.swath_km, 0.0),
        "overlap_km": np.maximum(rep.swath_km - sp, 0.0)})
    s = rep.summary()
    row = {k: s[k] for k in ("n_crossings", "swath_km", "coverage_percent", "uncovered_km", "n_gaps",
                             "gap_mean_km", "gap_max_km", "overlap_total_km", "overlap_mean_km",
                             "spacing_mean_km", "spacing_min_km", "spacing_max_km", "spacing_std_km",
                             "histogram_bin_km")}
    row.update(date=date, satellite=satellite, n_min_crossings=n_min, complete_cycle=bool(n >= n_min),
               histogram_counts=s["histogram_counts"])
    summ = pa.Table.from_pylist([row])
    summ = summ.append_column("first_epoch_utc", pa.array([epoch[0]], pa.timestamp("ns")).cast(schemas.TS_UTC))
    summ = summ.append_column("last_epoch_utc", pa.array([epoch[-1]], pa.timestamp("ns")).cast(schemas.TS_UTC))
    return (schemas.get("coverage_crossings").conform(cross), schemas.get("coverage_summary").conform(summ), rep)


def read_node_crossings(wh, satellite: str, dates=None, source: str = "ephemeris") -> pa.Table:
    """The satellite's rows of ``node_crossings`` found in the measured ephemeris (``source``; predicted
    crossings are not coverage), one row per epoch (to the microsecond), time ordered."""
    t = wh.read("node_crossings", dates)
    for idc in ("object_id", "satellite"):
        if idc in t.column_names:
            mask = np.asarray(t.column(idc).to_pylist(), dtype=object) == satellite
            t = t.filter(pa.array(mask))
            break
    if "source" in t.column_names and source:
        t = t.filter(pa.array(np.asarray(t.column("source").to_pylist(), dtype=object) == source))
    if t.num_rows:
        ep = t.column("epoch_utc").cast(pa.timestamp("ns")).to_numpy(zero_copy_only=False).astype("datetime64[us]")
        _, first = np.unique(ep, return_index=True)
        t = t.take(pa.array(np.sort(first)))
        ep = t.column("epoch_utc").cast(pa.timestamp("ns")).to_numpy(zero_copy_only=False)
        t = t.take(pa.array(np.argsort(ep, kind="stable")))
    return t


def _crossing_arrays(t: pa.Table):
    """(epoch datetime64[ns], direction object array, lon_deg) of a crossings table."""
    ep = t.column("epoch_utc").cast(pa.timestamp("ns")).to_numpy(zero_copy_only=False).astype("datetime64[ns]")
    return (ep, np.asarray(t.column("direction").to_pylist(), dtype=object),
            t.column("lon_deg").to_numpy(zero_copy_only=False).astype(float))


def _previous_cycle(wh, satellite: str, day: str, window_start):
    """The crossings ``coverage`` kept for ``day`` (its ``coverage_crossings``), time ordered, from
    ``window_start`` (datetime64[ns]) on."""
    t = wh.read("coverage_crossings", [day])
    if "satellite" in t.column_names:
        t = t.filter(pa.array(np.asarray(t.column("satellite").to_pylist(), dtype=object) == satellite))
    ep, direc, lon = _crossing_arrays(t)
    o = np.argsort(ep, kind="stable")
    o = o[ep[o] >= window_start]
    return ep[o], direc[o], lon[o]


def run(ctx: StageContext) -> StageResult:
    import datetime as dt

    wh = ctx.warehouse
    d = dt.date.fromisoformat(ctx.date)
    lo = (d - dt.timedelta(days=COVERAGE_WINDOW_DAYS)).isoformat()
    prev_day = (d - dt.timedelta(days=1)).isoformat()
    end = np.datetime64(ctx.date, "ns") + np.timedelta64(1, "D")
    if prev_day in wh.dates("coverage_crossings"):
        ep, direc, lon = _previous_cycle(wh, ctx.satellite, prev_day, np.datetime64(lo, "ns"))
        how = f"{ep.size} crossings to {prev_day} + this day's"
        if ctx.date in wh.dates("node_crossings"):
            e2, d2, l2 = _crossing_arrays(read_node_crossings(wh, ctx.satellite, [ctx.date]))
            ep, direc, lon = np.r_[ep, e2], np.r_[direc, d2], np.r_[lon, l2]
            _, first = np.unique(ep.astype("datetime64[us]"), return_index=True)
            ep, direc, lon = ep[first], direc[first], lon[first]
    else:
        have = [x for x in wh.dates("node_crossings") if lo <= x <= ctx.date]
        if not have:
            return StageResult("no_input", message=f"no node_crossings on or before {ctx.date}")
        ep, direc, lon = _crossing_arrays(read_node_crossings(wh, ctx.satellite, have))
        how = f"window {lo}..{ctx.date} read ({len(have)} days)"
    keep = ep < end
    if keep.sum() < 2:
        return StageResult("no_input", message=f"fewer than two node crossings of {ctx.satellite} to {ctx.date}")
    cross, summ, rep = coverage_tables(ep[keep], direc[keep], lon[keep], ctx.config, ctx.date, ctx.satellite)
    p1 = wh.write("coverage_crossings", cross, date=ctx.date, refresh=False)
    p2 = wh.write("coverage_summary", summ, date=ctx.date)
    n_min = summ.column("n_min_crossings")[0].as_py()
    status = "ok"
    msg = (f"{rep.n_crossings} crossings: {rep.coverage_percent:.3f} % of the equator, {rep.n_gaps} gaps "
           f"({rep.uncovered_km:.1f} km)")
    if rep.n_crossings < n_min:
        msg += f"; cycle incomplete ({rep.n_crossings}/{n_min} crossings)"
    msg += f" ({how})"
    return StageResult(status, rows=cross.num_rows + 1, message=msg, outputs=[str(p1), str(p2)])
