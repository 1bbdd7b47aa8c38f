"""Stage ``nodes``: ``node_crossings`` and ``ground_track_error`` for day D.

Reads the ingested ``ephemeris`` of the satellite over [D, D+1) (with 10 min on either side so the
interpolation windows at the day's edges are centred); when none is stored for D it uses the newest
``predicted_ephemeris`` partition issued D−1 or D−2 that covers the day (the batch makes D's own
prediction after this stage), and says so in ``source``
(``ephemeris`` | ``predicted``). Nodes: ``ops.nodes.find_nodes`` with ``nodes.interpolation``.

Ground-track grid (TMLA control mode 2): DLONG = ``control.dlong_deg``, or 360·repeat_days/repeat_revs
when that is 0 (an exact repeat: R·DLONG = 360·days). The grid's rev-0 node is
- ``nodes.grid_reference = "first_node"``: the first ascending node of the earliest stored ephemeris
  day of the satellite (deterministic for a given warehouse);
- ``"config"``: longitude ``nodes.reference_lon_deg`` at epoch ``nodes.reference_epoch_utc`` (or
  ``orbit.reference_epoch_utc``).
Revolution numbers: round((t − t_ref)/P_n) with the nominal nodal period P_n = DLONG/(ω_e − Ω̇) of
the mean repeat orbit (``ops.meanmodel.sma_for_dlong_m`` at ``orbit.inclination_deg``,
``orbit.eccentricity``). The ephemeris is read from one nodal period before D so the first node of the
day has its previous revolution for the relative (mode 1) error (null only where a revolution is missing).
"""
from __future__ import annotations

import numpy as np
import pyarrow as pa

from ops import elements, meanmodel, timescales
from ops.nodes import NodeCrossings, find_nodes, ground_track_error
from pipeline.stages.base import StageContext, StageResult
from schemas import base as schemas

NAME = "nodes"
VERSION = 4
INPUTS = ["ephemeris", "predicted_ephemeris", "reference_track"]
OUTPUTS = ["node_crossings", "ground_track_error"]
INPUT_DAYS = {"ephemeris": (-1, 1), "predicted_ephemeris": (-2, -1)}
INPUT_EARLIEST = ("ephemeris",)   # grid_reference (first_node): the earliest stored ephemeris day
PAD_S = 600.0



def _round_us(lab):
    """UTC labels rounded to the microsecond (Arrow/Python datetimes carry µs; ``epoch_tt_s`` keeps
    the full precision)."""
    ns = np.asarray(lab, "datetime64[ns]").astype(np.int64)
    return (((ns + 500) // 1000) * 1000).astype("datetime64[ns]")

def grid_dlong_deg(cfg: dict) -> float:
    """DLONG [deg] of the mission's reference grid (module docstring)."""
    d = float(cfg["control"]["dlong_deg"])
    if d > 0:
        return d
    return 360.0 * float(cfg["orbit"]["repeat_days"]) / float(cfg["orbit"]["repeat_revs"])


def nominal_nodal_period_s(cfg: dict, dlong_deg: float) -> float:
    """P_n = DLONG / (ω_e − Ω̇) at the mean repeat orbit (Lee eq. 1 solved for P_n)."""
    i = np.radians(float(cfg["orbit"]["inclination_deg"]))
    e = float(cfg["orbit"]["eccentricity"])
    a = meanmodel.sma_for_dlong_m(dlong_deg, i, e)
    od, _, _ = elements.j2_secular_rates(a, e, i)
    return float(np.radians(dlong_deg) / (elements.OMEGA_EARTH_RADPS - od))


def _ts_utc(t_tt_s) -> pa.Array:
    lab = timescales.tt_s_to_utc(np.asarray(t_tt_s, float)).astype("datetime64[ns]")
    lab = _round_us(lab)
    return pa.array(lab, pa.timestamp("ns")).cast(schemas.TS_UTC)


def _ephemeris(wh, sat, t0, t1):
    from pipeline.ingest.service import load_ephemeris

    try:
        e = load_ephemeris(wh, sat, t0, t1)
    except ValueError:
        return None
    return e if len(e) else None


def _predicted(wh, sat, date, t0, t1):
    """(t, r, v) from the newest prediction partition issued D−1 or D−2 covering [t0, t1] (day D's own
    prediction is made after this stage in the batch); thinned to ≥ 10 s."""
    import datetime as dt

    d = dt.date.fromisoformat(date)
    have = set(wh.dates("predicted_ephemeris"))
    for k in (1, 2):
        p = (d - dt.timedelta(days=k)).isoformat()
        if p not in have:
            continue
        t = wh.read("predicted_ephemeris", [p])
        ids = np.asarray(t.column("object_id").to_pylist(), dtype=object)
        tt = t.column("epoch_tt_s").to_numpy(zero_copy_only=False)
        keep = (ids == sat) & (tt >= t0 - PAD_S) & (tt <= t1 + PAD_S)
        if keep.sum() < 20 or tt[keep].min() > t0 + 1.0 or tt[keep].max() < t1 - PAD_S:
            continue
        sel = np.nonzero(keep)[0]
        sel = sel[np.argsort(tt[sel])]
        step = np.median(np.diff(tt[sel]))
        thin = max(1, int(10.0 // step)) if step > 0 else 1
        sel = sel[::thin]
        r = np.stack([t.column(c).to_numpy(zero_copy_only=False)[sel] for c in ("x_m", "y_m", "z_m")], 1)
        v = np.stack([t.column(c).to_numpy(zero_copy_only=False)[sel] for c in ("vx_mps", "vy_mps", "vz_mps")], 1)
        return tt[sel], r, v, p
    return None


def reference_grid(wh, cfg: dict, sat: str, method: str):
    """The control grid of the mission (``[nodes] grid_reference``): ``"rgt"`` — the stored RGT set's
    ascending-node longitudes (``pipeline.rgt.grid_from_warehouse``, ``ops.rgt.ReferenceGrid``; DESIGN.md
    "one reference"); ``"first_node"`` / ``"config"`` — the linear grid lon_ref − rev·DLONG
    (``ops.nodes.LinearGrid``). Returns (grid, note); with ``"rgt"`` and no time-tagged set stored the
    linear first-node grid is used and the note says so."""
    from ops.nodes import LinearGrid
    from pipeline import rgt as prgt

    note = ""
    if cfg["nodes"]["grid_reference"] == "rgt":
        g = prgt.grid_from_warehouse(wh, cfg)
        if g is not None:
            return g, ""
        note = "no time-tagged RGT set stored: linear grid from the first stored node"
        cfg = {**cfg, "nodes": {**cfg["nodes"], "grid_reference": "first_node"}}
    dlong = grid_dlong_deg(cfg)
    t_ref, lon_ref = grid_reference(wh, cfg, sat, method)
    return LinearGrid(t_ref, lon_ref, dlong, nominal_nodal_period_s(cfg, dlong)), note


def grid_reference(wh, cfg: dict, sat: str, method: str) -> tuple[float, float]:
    """(t_ref_tt_s, lon_ref_deg) of the grid's rev-0 ascending node (module docstring)."""
    nd = cfg["nodes"]
    if nd["grid_reference"] == "config":
        text = nd["reference_epoch_utc"] or cfg["orbit"]["reference_epoch_utc"]
        t_ref = float(timescales.utc_to_tt_s(np.array([timescales.parse_iso(text)]))[0])
        return t_ref, float(nd["reference_lon_deg"])
    if nd["grid_reference"] not in ("first_node", "rgt"):
        raise ValueError(f"nodes.grid_reference: expected rgt | first_node | config, got {nd['grid_reference']!r}")
    for day in sorted(wh.dates("ephemeris")):
        t0, t1 = timescales.utc_day_bounds_tt_s(day)
        e = _ephemeris(wh, sat, t0, t1 + PAD_S)
        if e is None or len(e) < 12:
            continue
        n = find_nodes(e.t_tt_s, e.r_gcrf_m, e.v_gcrf_mps, method=method)
        asc = np.nonzero(n.ascending)[0]
        if asc.size:
            return float(n.t_tt_s[asc[0]]), float(n.lon_deg[asc[0]])
    raise LookupError(f"no stored ephemeris of {sat} with an ascending node (grid reference)")


def _subset(n: NodeCrossings, keep: np.ndarray) -> NodeCrossings:
    return NodeCrossings(**{k: (getattr(n, k)[keep] if isinstance(getattr(n, k), np.ndarray) else getattr(n, k))
                            for k in n.__dataclass_fields__})


def node_tables(n: NodeCrossings, sat: str, source: str, method: str, grid, keep: np.ndarray | None = None
                ) -> tuple[pa.Table, pa.Table]:
    """Rows of node_crossings and ground_track_error for the crossings ``n`` (only those in ``keep``;
    the others, e.g. the last node before the day, serve the relative error of the first node).
    ``grid``: the control grid (``reference_grid``); an ascending node's rev is the grid's, a descending
    node carries the rev of the ascending node before it; nodes with no RGT reference are left out of
    ``ground_track_error``."""
    keep = np.ones(len(n), bool) if keep is None else np.asarray(keep, bool)
    rev_all = np.full(len(n), -1, np.int64)
    asc_idx = np.flatnonzero(n.ascending)
    if asc_idx.size:
        rev_all[asc_idx] = grid.rev_of(n.t_tt_s[asc_idx])
        # a descending node: the rev of the preceding ascending node (the one before the first: rev − 1)
        last = np.maximum.accumulate(np.where(n.ascending, np.arange(len(n)), -1))
        desc = ~n.ascending
        has = desc & (last >= 0)
        rev_all[has] = rev_all[last[has]]
        first_rev = rev_all[asc_idx[0]]
        rev_all[desc & (last < 0)] = first_rev - 1 if first_rev >= 0 else -1
    asc_ok = n.ascending & (rev_all >= 0)
    g_all = ground_track_error(n.lon_deg[asc_ok], rev_all[asc_ok], grid)
    keep_asc = keep[asc_ok]
    g = type(g_all)(**{k: getattr(g_all, k)[keep_asc] for k in g_all.__dataclass_fields__})
    n = _subset(n, keep)
    rev = rev_all[keep]
    k = len(n)
    nc = pa.table({
        "object_id": [sat] * k, "source": [source] * k, "epoch_utc": _ts_utc(n.t_tt_s), "epoch_tt_s": n.t_tt_s,
        "direction": n.direction.tolist(), "lon_deg": n.lon_deg, "alt_m": n.alt_m, "rev": rev,
        "x_m": n.r_gcrf_m[:, 0], "y_m": n.r_gcrf_m[:, 1], "z_m": n.r_gcrf_m[:, 2],
        "vx_mps": n.v_gcrf_mps[:, 0], "vy_mps": n.v_gcrf_mps[:, 1], "vz_mps": n.v_gcrf_mps[:, 2],
        "interpolation": [method] * k})
    a = n.ascending & (rev >= 0)
    m = int(a.sum())
    t_ref, lon_ref = _grid_anchor(grid)
    ref_lab = _ts_utc(np.full(m, t_ref))
    ge = pa.table({
        "object_id": [sat] * m, "source": [source] * m, "epoch_utc": _ts_utc(n.t_tt_s[a]),
        "epoch_tt_s": n.t_tt_s[a], "rev": rev[a], "lon_deg": n.lon_deg[a], "grid_lon_deg": g.grid_lon_deg,
        "error_deg": g.error_deg, "error_m": g.error_m,
        "rel_error_deg": pa.array(g.rel_error_deg, from_pandas=True),
        "rel_error_m": pa.array(g.rel_error_m, from_pandas=True),
        "dlong_deg": np.full(m, grid.dlong_deg), "lon_ref_deg": np.full(m, lon_ref),
        "reference_epoch_utc": ref_lab})
    return schemas.get("node_crossings").conform(nc), schemas.get("ground_track_error").conform(ge)


def _grid_anchor(grid) -> tuple[float, float]:
    """(epoch, longitude) of the grid's reference node: RGT 1's node of the stored set (or the first
    stored RGT), or the linear grid's rev-0 node."""
    if hasattr(grid, "t_ref_tt_s"):
        return float(grid.t_ref_tt_s), float(grid.lon_ref_deg)
    return float(grid.node_t_tt_s[0]), float(grid.node_lon_deg[0])


def run(ctx: StageContext) -> StageResult:
    wh, cfg, sat = ctx.warehouse, ctx.config, ctx.satellite
    method = cfg["nodes"]["interpolation"]
    t0, t1 = timescales.utc_day_bounds_tt_s(ctx.date)
    dlong = grid_dlong_deg(cfg)
    period = nominal_nodal_period_s(cfg, dlong)
    # one revolution of lead-in: the previous ascending node gives the first node's relative error
    e = _ephemeris(wh, sat, t0 - period - PAD_S, t1 + PAD_S)
    source, note = "ephemeris", ""
    if e is not None and np.any((e.t_tt_s >= t0) & (e.t_tt_s < t1)):
        t, r, v = e.t_tt_s, e.r_gcrf_m, e.v_gcrf_mps
        note = f"{len(e)} ingested states"
    else:
        p = _predicted(wh, sat, ctx.date, t0, t1)
        if p is None:
            return StageResult("no_input", message=f"no ephemeris or prediction of {sat} covering {ctx.date}")
        t, r, v, pdate = p
        source, note = "predicted", f"prediction issued {pdate}"
    if t.size < 12:
        return StageResult("no_input", message=f"only {t.size} states of {sat} around {ctx.date}")
    n = find_nodes(t, r, v if method == "hermite" else None, method=method)
    inside = (n.t_tt_s >= t0) & (n.t_tt_s < t1)
    grid, grid_note = reference_grid(wh, cfg, sat, method)
    nc, ge = node_tables(n, sat, source, method, grid, inside)
    p1 = wh.write("node_crossings", nc, date=ctx.date, refresh=False)
    p2 = wh.write("ground_track_error", ge, date=ctx.date)
    span_h = (min(t[-1], t1) - max(t[0], t0)) / 3600.0
    status = "ok" if span_h > 23.0 and nc.num_rows > 0 else "partial"
    err = ge.column("error_m").to_numpy(zero_copy_only=False)
    msg = (f"{nc.num_rows} nodes ({ge.num_rows} ascending) from {source} ({note}); ground-track error "
           f"{err.min():.0f}..{err.max():.0f} m" if ge.num_rows else f"{nc.num_rows} nodes from {source}")
    if status == "partial":
        msg += f"; ephemeris covers only {span_h:.1f} h of the day"
    if grid_note:
        msg += f"; {grid_note}"
    return StageResult(status, rows=nc.num_rows + ge.num_rows, message=msg, outputs=[str(p1), str(p2)])
