"""Stage ``roll_profile``: the 1 Hz roll truth of day D (GLAS roll algorithm, ``ops.roll``).

Inputs: ``predicted_ephemeris`` of D (GCRF states of the satellite; Hermite-interpolated to the
[pointing] ``step_s`` grid over [D, D+1) unless already on it) and ``reference_track`` (all stored
tracks). Track points: the ``vertex`` rows in (track_id, point_index) order — the order the satellite
flies them; when the track carries time tags that overlap [D − 1 h, D + 1 + 1 h], only those points
(that window, widened over the untagged vertices that continue the track — consecutive point_index —
before its first and after its last tag, so that the roll is defined up to the track's final vertex) are
used, otherwise all vertices (a reference track from an earlier repeat cycle).
Heights: the track's own ``h_m``, or the [pointing] ``topography_file`` grid where it has data
(``pipeline.topography``, memo's topography note). Output: ``roll_profile`` partition D.
"""
from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from ops import timescales as ts
from ops.roll import STATUS_NAMES, RollProfile, roll_profile
from ops.topography import apply_topography
from pipeline.ephemeris_io import read_predicted, states_on_grid
from pipeline.stages.base import StageContext, StageResult
from schemas import base as schemas

NAME = "roll_profile"
VERSION = 4
INPUTS = ["predicted_ephemeris", "reference_track"]
OUTPUTS = ["roll_profile"]
INPUT_DAYS = {"predicted_ephemeris": (0, 0)}
TRACK_MARGIN_S = 3600.0


def track_points(t: pa.Table, window_tt_s: tuple[float, float] | None = None, topography=None):
    """Reference-track arrays from ``reference_track`` rows: (xyz ITRF (M,3) m, lat_deg, lon_deg, h_m,
    epoch_tt_s or NaN), vertices only, in (track_id, point_index) order; time window as in the module
    docstring; heights from the topography grid where it has data."""
    if t.num_rows == 0:
        raise ValueError("reference track is empty")
    keep = pc.fill_null(pc.equal(t.column("point_kind"), "vertex"), False).to_numpy(zero_copy_only=False)
    if not keep.any():
        keep = np.ones(t.num_rows, bool)
    tid = np.asarray(t.column("track_id").to_numpy(zero_copy_only=False))[keep]
    pidx = np.asarray(t.column("point_index").to_numpy(zero_copy_only=False))[keep]
    col = {c: np.asarray(t.column(c).cast(pa.float64()).to_numpy(zero_copy_only=False), dtype=float)[keep]
           for c in ("lat_deg", "lon_deg", "h_m", "epoch_tt_s")}
    o = np.lexsort((pidx, tid))
    col = {k: v[o] for k, v in col.items()}
    if window_tt_s is not None and np.isfinite(col["epoch_tt_s"]).any():
        et = col["epoch_tt_s"]
        inwin = np.isfinite(et) & (et >= window_tt_s[0] - TRACK_MARGIN_S) & (et <= window_tt_s[1] + TRACK_MARGIN_S)
        if inwin.sum() >= 4:
            k = np.flatnonzero(inwin)
            tid_o, pidx_o = tid[o], pidx[o]

            def untagged_run(i: int, step: int) -> int:
                # extend over the untagged vertices that follow (step +1) / precede (-1) vertex i on the same
                # track with consecutive point_index: the vertices between the window's last tag and the
                # track's final vertex (or before its first tag) are track too; a tagged row outside the
                # window (or one filtered out by read_track: a point_index gap) ends the run
                while 0 <= i + step < et.size and not np.isfinite(et[i + step]) and \
                        tid_o[i + step] == tid_o[i] and pidx_o[i + step] == pidx_o[i] + step:
                    i += step
                return i

            start, stop = untagged_run(int(k[0]), -1), untagged_run(int(k[-1]), 1)
            sl = slice(start, stop + 1)          # keep untagged vertices between tagged ones
            col = {kk: v[sl] for kk, v in col.items()}
    h, xyz = apply_topography(col["lat_deg"], col["lon_deg"], col["h_m"], topography)
    return xyz, col["lat_deg"], col["lon_deg"], h, col["epoch_tt_s"]


def read_track(wh, window_tt_s: tuple[float, float], cfg: dict | None = None) -> pa.Table:
    """The ``reference_track`` rows :func:`track_points` needs for a day.

    With a time-tagged RGT set (``pipeline.rgt.grid_from_warehouse``) the set is the reference of every
    cycle: the window is mapped into the stored cycle (t − k·T for each cycle k it touches, T =
    ``pipeline.rgt.cycle_length_s``), those points read with a filter, their epochs shifted back by k·T
    and their ``track_id`` replaced by the global revolution number (k·N + track − 1 + stored-cycle
    offset), so that (track_id, point_index) is the flight order across RGT and cycle boundaries — a day
    between two RGTs uses both. Without a tagged set: the time-tagged points within the window ±
    ``TRACK_MARGIN_S`` and every untagged point, or the whole table when fewer than 4 tagged points fall
    in the window (a track from an earlier repeat cycle without a cycle length)."""
    lo, hi = window_tt_s[0] - TRACK_MARGIN_S, window_tt_s[1] + TRACK_MARGIN_S
    et = pc.field("epoch_tt_s")
    grid = None
    if cfg is not None and cfg["nodes"]["grid_reference"] == "rgt":
        from pipeline import rgt as prgt

        grid = prgt.grid_from_warehouse(wh, cfg)
    if grid is not None:
        T, N = grid.cycle_s, grid.revs
        first = float(grid.node_t_tt_s[0]) - (int(grid.track_id[0]) - 1) * grid.nodal_period_s
        parts = []
        for k in range(int(np.floor((lo - first) / T)), int(np.floor((hi - first) / T)) + 1):
            part = wh.read("reference_track", filter=(et >= lo - k * T) & (et <= hi - k * T))
            if part.num_rows == 0:
                continue
            ep = part.column("epoch_tt_s").to_numpy(zero_copy_only=False) + k * T
            tid = part.column("track_id").to_numpy(zero_copy_only=False).astype(np.int64)
            rev = (grid.cycle + k - 1) * N + (tid - 1)
            part = part.set_column(part.schema.get_field_index("epoch_tt_s"), "epoch_tt_s", pa.array(ep))
            part = part.set_column(part.schema.get_field_index("track_id"), "track_id",
                                   pa.array(rev, pa.int64()))
            parts.append(part)
        if parts:
            return pa.concat_tables(parts, promote_options="permissive")
        return wh.read("reference_track", filter=et < -1e300)          # no RGT point in the window
    part = wh.read("reference_track", filter=((et >= lo) & (et <= hi)) | et.is_null(nan_is_null=True))
    ep = part.column("epoch_tt_s").to_numpy(zero_copy_only=False)
    return part if int(np.isfinite(ep).sum()) >= 4 else wh.read("reference_track")


def profile_table(rp: RollProfile) -> pa.Table:
    """A ``roll_profile`` table from an :class:`ops.roll.RollProfile`."""
    utc = ts.tt_s_to_utc(rp.t_tt_s)
    ns = utc.astype("datetime64[ns]").astype(np.int64)
    utc_us = (((ns + 500) // 1000) * 1000).astype("datetime64[ns]")   # Arrow/Python carry µs
    data = {
        "epoch_utc": pa.array(utc_us, pa.timestamp("ns", tz="UTC")),
        "epoch_tt_s": rp.t_tt_s,
        "roll_arcsec": pa.array(rp.roll_arcsec, from_pandas=True),
        "target_lat_deg": pa.array(rp.target_lat_deg, from_pandas=True),
        "target_lon_deg": pa.array(rp.target_lon_deg, from_pandas=True),
        "target_h_m": pa.array(rp.target_h_m, from_pandas=True),
        "target_x_itrf_m": pa.array(rp.target_itrf_m[:, 0], from_pandas=True),
        "target_y_itrf_m": pa.array(rp.target_itrf_m[:, 1], from_pandas=True),
        "target_z_itrf_m": pa.array(rp.target_itrf_m[:, 2], from_pandas=True),
        "status": np.asarray(STATUS_NAMES, dtype=object)[rp.status].tolist(),
        "track_index": pa.array(rp.track_index, from_pandas=True),
    }
    return schemas.get("roll_profile").conform(pa.table(data))


def day_grid(t_tab: np.ndarray, step_s: float, d0: float, d1: float) -> np.ndarray:
    lo = max(d0, float(t_tab[0]))
    hi = min(d1 - 1e-6, float(t_tab[-1]))
    k0 = int(np.ceil((lo - d0) / step_s - 1e-9))
    k1 = int(np.floor((hi - d0) / step_s + 1e-9))
    return d0 + step_s * np.arange(k0, k1 + 1, dtype=float)


states_on = states_on_grid       # the shared selection-or-Hermite (pipeline.ephemeris_io)


def _read_states(ctx: StageContext):
    p = read_predicted(ctx.warehouse, ctx.date, ctx.satellite)
    return None if p is None else (p.t_tt_s, p.r_gcrf_m, p.v_gcrf_mps)


def run(ctx: StageContext) -> StageResult:
    wh, cfg = ctx.warehouse, ctx.config
    pc = cfg["pointing"]
    if ctx.date not in wh.dates("predicted_ephemeris"):
        return StageResult("no_input", message=f"no predicted_ephemeris for {ctx.date}")
    states = _read_states(ctx)
    if states is None:
        return StageResult("no_input", message=f"no predicted_ephemeris rows of {ctx.satellite} on {ctx.date}")
    if not wh.files("reference_track"):
        return StageResult("no_input", message="no reference_track stored")
    d0, d1 = ts.utc_day_bounds_tt_s(ctx.date)
    grid = day_grid(states[0], float(pc["step_s"]), d0, d1)
    if grid.size < 2:
        return StageResult("no_input", message=f"predicted_ephemeris does not cover {ctx.date}")
    r, v = states_on(*states, grid)
    topo = None
    if pc["topography_file"]:
        from pipeline.ingest.base import IngestError
        from pipeline.topography import read_topography

        try:
            topo = read_topography(pc["topography_file"])
        except IngestError as exc:
            return StageResult("failed", message=f"topography file: {exc}")
    try:
        xyz, _, _, _, tags = track_points(read_track(wh, (d0, d1), cfg), (d0, d1), topo)
    except ValueError as exc:
        return StageResult("no_input", message=str(exc))
    rp = roll_profile(grid, r, v, xyz, roll_limit_deg=float(pc["roll_limit_deg"]), track_epoch_tt_s=tags)
    table = profile_table(rp)
    out = wh.write("roll_profile", table, date=ctx.date)
    counts = {n: int(np.sum(rp.status == k)) for k, n in enumerate(STATUS_NAMES) if np.any(rp.status == k)}
    ok = rp.status == 0
    cover = f"{grid.size} epochs at {pc['step_s']} s"
    if not ok.any():
        return StageResult("partial", rows=table.num_rows, outputs=[str(out)],
                           message=f"{cover}: no epoch reaches the reference track ({counts})")
    msg = (f"{cover}; roll {np.nanmin(rp.roll_arcsec):.1f}..{np.nanmax(rp.roll_arcsec):.1f} arcsec; "
           f"statuses {counts}; day coverage {grid.size * float(pc['step_s']) / (d1 - d0):.1%}")
    status = "ok" if ok.all() and grid[0] == d0 and grid[-1] >= d1 - float(pc["step_s"]) - 1e-6 else "partial"
    return StageResult(status, rows=table.num_rows, message=msg, outputs=[str(out)])
