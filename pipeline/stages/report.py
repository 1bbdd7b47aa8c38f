"""Stage ``report``: the daily HTML summary and the index across days (``reports/<date>/summary.html``).

Sections: batch status and warnings; inputs received and gaps; orbit-fit residuals; ground-track error
history and predicted drift against the control band; next maneuver; roll profile and fit error per
segment; yaw-regime timeline with β′; coverage to date; products released and their verification (a
failed product in red). Everything comes from warehouse tables; the page is self-contained.
"""
from __future__ import annotations

import datetime as dt
import json

import numpy as np

from ops import timescales as ts
from pipeline.stages.base import StageContext, StageResult
from pipeline.warehouse import atomic_write_bytes
from products.html import render, svg
from schemas import base as schemas

NAME = "report"
VERSION = 1
OUTPUTS: list[str] = []
REQUIRES: list[str] = []  # always report, failures included
_WANTED = ["ingest_log", "ephemeris", "predicted_ephemeris", "orbit_fit", "ground_track_error", "node_crossings", "maneuver_plan",
           "roll_profile", "roll_polynomials", "attitude_quaternions", "coverage_summary", "products"]
# ``runs`` is read for the status line but is not an input: the report's own run record would
# otherwise change its fingerprint on every invocation.
HISTORY_DAYS = 30    # ground-track error history on the page: D-30 .. D


def _known(names):
    have = schemas.all_tables()
    return [n for n in names if n in have]


INPUTS = _known(_WANTED)
# the day's own partitions, plus the earlier days the page reads (the runner's fingerprint and its
# earlier-day check use exactly these windows)
INPUT_DAYS = {t: (0, 0) for t in INPUTS}
INPUT_DAYS.update({"ground_track_error": (-HISTORY_DAYS, 0), "predicted_ephemeris": (-1, 0), "ephemeris": (-1, 0)})
INPUT_EARLIEST = ("ephemeris",)   # grid_reference (first_node): the earliest stored ephemeris day


HISTORY_TABLES = {"runs", "products", "ground_track_error"}      # small, read for every day: cached reads


def _rows(wh, table: str, dates=None) -> list[dict]:
    if table not in schemas.all_tables():
        return []
    try:
        return wh.read(table, dates=dates, cache=table in HISTORY_TABLES).to_pylist()
    except Exception:  # a missing or unreadable table shows as empty on the page, with the stage status
        return []


def _hours(epochs, day0: dt.datetime) -> np.ndarray:
    return np.array([(e - day0).total_seconds() / 3600.0 for e in epochs])


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, dt.datetime):
        return v.strftime("%Y-%m-%dT%H:%M:%S") + "Z"
    if isinstance(v, (list, dict)):
        s = json.dumps(v)
        return s if len(s) < 80 else s[:77] + "…"
    return v


def _table_section(title, rows, columns=None, note=None, empty=None, bad=None):
    if rows and columns is None:
        columns = [c for c in rows[0] if c not in ("source_sha256", "inputs_json", "coefficients")][:12]
    out = []
    for r in rows:
        d = {c: _fmt(r.get(c)) for c in columns or []}
        d["_class"] = "bad" if bad and bad(r) else ""
        out.append(d)
    return {"title": title, "rows": out, "columns": columns or [], "plots": [], "note": note, "empty": empty}


def _day_rows(rows, key, day0, day1):
    return [r for r in rows if r.get(key) is not None and day0 <= r[key] < day1]


def predicted_drift(ctx: StageContext):
    """Ground-track error at the ascending nodes of the day's prediction, on the grid of the ``nodes``
    stage (TMLA mode 2): (days from D 00:00, error_m) — the drift the batch expects."""
    from ops.nodes import find_nodes, ground_track_error
    from pipeline.ephemeris_io import read_predicted
    from pipeline.stages import nodes as nodes_stage

    p = read_predicted(ctx.warehouse, ctx.date, ctx.satellite)
    if p is None:
        return None
    cfg = ctx.config
    k = max(1, int(round(30.0 / max(float(np.median(np.diff(p.t_tt_s))), 1e-3))))  # 30 s is plenty for Hermite
    n = find_nodes(p.t_tt_s[::k], p.r_gcrf_m[::k], p.v_gcrf_mps[::k], method=cfg["nodes"]["interpolation"])
    asc = np.nonzero(n.ascending)[0]
    if not asc.size:
        return None
    dlong = nodes_stage.grid_dlong_deg(cfg)
    t_ref, lon_ref = nodes_stage.grid_reference(ctx.warehouse, cfg, ctx.satellite, cfg["nodes"]["interpolation"])
    period = nodes_stage.nominal_nodal_period_s(cfg, dlong)
    rev = np.round((n.t_tt_s[asc] - t_ref) / period).astype(int)
    err = ground_track_error(n.lon_deg[asc], rev, lon_ref, dlong)
    day0 = ts.utc_day_bounds_tt_s(ctx.date)[0]
    return (n.t_tt_s[asc] - day0) / 86400.0, err.error_m


def prediction_residuals(ctx: StageContext):
    """Yesterday's prediction against the GPS-derived ephemeris of yesterday (both GCRF), in RTN of the
    GPS state: (hours from D−1 00:00, radial, along-track, cross-track [m]) — how good the prediction was."""
    from ops.interpolation import interpolate_states
    from ops.orbit_fit import to_rtn
    from pipeline.ephemeris_io import read_predicted
    from pipeline.ingest.service import load_ephemeris

    prev = (dt.date.fromisoformat(ctx.date) - dt.timedelta(days=1)).isoformat()
    p = read_predicted(ctx.warehouse, prev, ctx.satellite)
    if p is None:
        return None
    t0, t1 = ts.utc_day_bounds_tt_s(prev)
    try:
        e = load_ephemeris(ctx.warehouse, ctx.satellite, t0, t1)
    except Exception:  # no GPS data for that day: no residuals to show
        return None
    inside = (e.t_tt_s >= p.t_tt_s[0]) & (e.t_tt_s <= p.t_tt_s[-1])
    if inside.sum() < 2:
        return None
    r_pred, _ = interpolate_states(p.t_tt_s, p.r_gcrf_m, p.v_gcrf_mps, e.t_tt_s[inside])
    d = to_rtn(r_pred - e.r_gcrf_m[inside], e.r_gcrf_m[inside], e.v_gcrf_mps[inside])
    return (e.t_tt_s[inside] - t0) / 3600.0, d[:, 0], d[:, 1], d[:, 2]


def build_context(ctx: StageContext) -> dict:
    wh, date, cfg = ctx.warehouse, ctx.date, ctx.config
    day0 = dt.datetime.fromisoformat(date).replace(tzinfo=dt.timezone.utc)
    prev = (day0 - dt.timedelta(days=1)).date().isoformat()
    runs = _rows(wh, "runs", [date])
    latest = {}
    for r in runs:
        latest[r["stage"]] = r
    stages = [{"stage": k, "status": v["status"]} for k, v in latest.items() if k != NAME]
    warnings = sorted({w for r in latest.values() for w in json.loads(r["warnings_json"] or "[]")})
    sections = []

    # inputs received and gaps
    try:
        from pipeline.ingest.service import ingest_log_table

        lt = ingest_log_table(wh)
        logs = lt.slice(max(0, lt.num_rows - 20)).to_pylist()      # the page shows the last 20
    except Exception:  # unreadable: shown as empty, with the stage status
        logs = []
    try:
        et = wh.read("ephemeris", dates=[prev]).select(["object_id", "epoch_tt_s"])
        ids = np.asarray(et.column("object_id").to_pylist(), dtype=object)
        eph = np.asarray(et.column("epoch_tt_s").to_numpy(zero_copy_only=False), float)[ids == ctx.satellite]
    except Exception:
        eph = np.array([])
    note = None
    if eph.size:
        t = np.sort(eph)
        gaps = np.diff(t)
        note = (f"GPS ephemeris for {prev} (the fit day): {len(t)} epochs, step {np.median(gaps):.0f} s, "
                f"largest gap {gaps.max():.0f} s" if len(t) > 1 else f"{len(t)} epoch")
    else:
        note = f"no GPS ephemeris for {prev}: the orbit fit and everything after it could not be made"
        warnings.append(note)
    sections.append(_table_section("Inputs received", logs,
                                   [c for c in ("file_name", "format", "status", "rows", "reason") if logs and c in logs[0]],
                                   note=note, bad=lambda r: r.get("status") == "rejected"))

    # orbit fit
    fit = _rows(wh, "orbit_fit", [date])
    res = prediction_residuals(ctx)
    resid_plot = None
    if res is not None:
        h, dr, dt_, dn = res
        resid_plot = svg.line_plot([{"x": h, "y": dr, "label": "radial"}, {"x": h, "y": dt_, "label": "along-track"},
                                    {"x": h, "y": dn, "label": "cross-track"}],
                                   title=f"yesterday's prediction minus GPS ({prev})", xlabel=f"hours of {prev} (UTC)",
                                   ylabel="difference [m]")
    sections.append(_table_section(
        "Orbit fit to GPS data", fit,
        ["epoch_utc", "status", "n_used", "n_rejected", "iterations", "rms_m", "rms_radial_m", "rms_along_m",
         "rms_cross_m", "drag_scale", "fit_start_utc", "fit_end_utc", "message"],
        note="residuals of the fitted orbit to the GPS-derived positions (radial / along-track / cross-track)",
        empty="no orbit fit for this date", bad=lambda r: r.get("status") not in ("ok", "converged")))
    if resid_plot:
        sections[-1]["plots"].append(resid_plot)

    # ground-track error history and predicted drift
    lo = (day0 - dt.timedelta(days=HISTORY_DAYS)).date().isoformat()
    gte = _rows(wh, "ground_track_error", [d for d in wh.dates("ground_track_error") if lo <= d <= date])
    sec = _table_section("Ground-track error at ascending nodes", [], empty="no node crossings yet")
    errcol = next((c for c in ("error_m", "grid_error_m", "gt_error_m") if gte and c in gte[0]), None)
    if gte and errcol:
        band = float(cfg["control"]["band_m"])
        series = []
        for src in sorted({r.get("source", "ephemeris") for r in gte}):
            rs = sorted((r for r in gte if r.get("source", "ephemeris") == src), key=lambda r: r["epoch_utc"])
            series.append({"x": [(r["epoch_utc"] - day0).total_seconds() / 86400 for r in rs],
                           "y": [r[errcol] for r in rs], "label": src, "markers": True})
        drift = predicted_drift(ctx)
        if drift is not None:
            series.append({"x": drift[0], "y": drift[1], "label": "predicted (from today's fit)", "markers": True})
        sec["plots"].append(svg.line_plot(series, title="ground-track error (east positive)",
                                          xlabel=f"days from {date}", ylabel="error at equator [m]",
                                          hbands=[(-band, band)]))
    sections.append(sec)

    # maneuvers
    man = _rows(wh, "maneuver_plan", [date])
    sections.append(_table_section(
        "Next maneuver", man,
        ["maneuver_id", "kind", "burn_index", "ignition_utc", "arg_lat_deg", "dv_t_mps", "burn_s", "fuel_kg",
         "mass_after_kg", "delta_sma_m", "cycle_days", "sim_offset_min_m", "sim_offset_max_m",
         "verification_status"],
        note=(man[0].get("message") if man else None), empty="no maneuver planned in the horizon",
        bad=lambda r: r.get("verified") is False))

    # roll
    roll = _rows(wh, "roll_profile", [date])
    polys = _rows(wh, "roll_polynomials", [date])
    tol = float(cfg["pointing"]["tolerance_arcsec"])
    sec = _table_section("Roll profile and polynomial fit", polys,
                         ["segment", "start_utc", "end_utc", "order", "basis", "rms_error_arcsec", "max_error_arcsec",
                          "n_samples"], note=f"uplinked polynomial set against the 1 Hz truth; tolerance {tol:g} arcsec",
                         empty="no roll polynomial set for this date",
                         bad=lambda r: (r.get("max_error_arcsec") or 0.0) > tol)
    if roll:
        sec["plots"].append(svg.line_plot([{"x": _hours([r["epoch_utc"] for r in roll], day0),
                                            "y": [r["roll_arcsec"] for r in roll], "label": "roll (1 Hz truth)"}],
                                          title="commanded roll", xlabel="hours (UTC)", ylabel="roll [arcsec]"))
    if polys:
        mid = [((r["start_utc"] - day0).total_seconds() + (r["end_utc"] - day0).total_seconds()) / 7200 for r in polys]
        sec["plots"].append(svg.line_plot(
            [{"x": mid, "y": [r["max_error_arcsec"] for r in polys], "label": "max", "markers": True},
             {"x": mid, "y": [r["rms_error_arcsec"] for r in polys], "label": "rms", "markers": True}],
            title="polynomial fit error per segment", xlabel="hours (UTC), segment centre",
            ylabel="error [arcsec]", hbands=[(0.0, tol)]))
    sections.append(sec)

    # attitude
    att = _rows(wh, "attitude_quaternions", [date])
    sec = _table_section("Yaw regime and Sun beta angle", [], empty="no attitude for this date")
    if att:
        h = _hours([r["epoch_utc"] for r in att], day0)
        sec["plots"].append(svg.line_plot([{"x": h, "y": [r["beta_prime_deg"] for r in att], "label": "β′"},
                                           {"x": h, "y": [r["yaw_deg"] for r in att], "label": "yaw"}],
                                          title="β′ and yaw regime", xlabel="hours (UTC)", ylabel="deg"))
    sections.append(sec)

    # coverage
    sections.append(_table_section(
        "Coverage to date", _rows(wh, "coverage_summary", [date]),
        ["first_epoch_utc", "last_epoch_utc", "n_crossings", "n_min_crossings", "coverage_percent", "n_gaps",
         "gap_max_km", "spacing_mean_km", "swath_km", "complete_cycle"],
        note="equator coverage from the ascending and descending node longitudes to date (TMLA section 5)",
        empty="no coverage summary"))
    # products
    prods = _rows(wh, "products", [date])
    sections.append(_table_section("Products and their verification", prods,
                                   ["kind", "path", "verified", "released", "verification", "crc32"],
                                   bad=lambda r: not r.get("verified"), empty="no products rendered"))
    return {"mission": cfg["mission"]["name"], "satellite": ctx.satellite, "date": date, "stages": stages,
            "warnings": warnings, "sections": sections}


def _index(ctx: StageContext) -> str:
    wh = ctx.warehouse
    days = []
    by_day: dict = {}
    for table in ("runs", "products"):          # each history read once (cached partitions), grouped by day
        for r in _rows(wh, table):
            by_day.setdefault((table, r.get("date")), []).append(r)
    for d in sorted(p.name for p in (wh.root / "reports").iterdir() if p.is_dir()):
        runs = {r["stage"]: r for r in by_day.get(("runs", d), [])}
        prods = by_day.get(("products", d), [])
        problems = [f"{k} {v['status']}" for k, v in runs.items() if v["status"] not in ("ok", "skipped")]
        problems += [f"{p['kind']} refused" for p in prods if not p.get("verified")]
        days.append({"date": d, "ok": sum(v["status"] == "ok" for v in runs.values()),
                     "released": sum(bool(p.get("released")) for p in prods), "problems": "; ".join(problems)})
    return render.render_index({"mission": ctx.config["mission"]["name"], "satellite": ctx.satellite, "days": days})


def run(ctx: StageContext) -> StageResult:
    if not ctx.config["products"]["html"]:
        return StageResult("ok", message="HTML disabled by products.html = false")
    html = render.render_daily(build_context(ctx))
    out = ctx.warehouse.root / "reports" / ctx.date / "summary.html"
    atomic_write_bytes(out, html.encode("utf-8"))
    index = ctx.warehouse.root / "reports" / "index.html"
    atomic_write_bytes(index, _index(ctx).encode("utf-8"))
    problems = render.check_html(html)
    status = "ok" if not problems else "failed"
    return StageResult(status, rows=1, message=f"report {out.relative_to(ctx.warehouse.root)}" +
                       (f"; {'; '.join(problems)}" if problems else ""), outputs=[str(out), str(index)])
