"""Stage ``report``: the daily HTML summary and the index across days (``reports/<date>/summary.html``).

Sections: batch status and warnings; inputs received and gaps; orbit-fit residuals; ground-track error
history and predicted drift against the control band; next maneuver; roll profile and fit error per
segment; yaw-regime timeline with β′; coverage to date; products released and their verification (a
failed product in red). Everything comes from warehouse tables; the page is self-contained. Also a ground-track map (the
day's predicted sub-satellite track and the reference track the laser points at, equirectangular).

``reports/index.html`` lists every day with every stage of the graph that is not ok (failed, partial,
no input, or with no run record: "did not run"). ``reports/mission.html`` is the overview over all days
(:func:`mission_context`): it reads the small history tables (``ground_track_error``, ``products``,
through per-day memos ``reports/.mission/<date>.json`` keyed on the partitions' recorded sha256) and the
per-day digests ``reports/<date>/day.json`` that each day's report writes
from the rows its page already read (β′ range and yaw regimes, worst roll-fit error, planned burns), so
its cost per day stays O(days) small files, never the 1 Hz tables of other days.
"""
from __future__ import annotations

import contextlib
import datetime as dt
import json
import re

import numpy as np

from ops import timescales as ts
from pipeline.runner import STAGES
from pipeline.stages.base import StageContext, StageResult
from pipeline.warehouse import atomic_write_bytes
from products.html import render, svg
from schemas import base as schemas

NAME = "report"
VERSION = 1
OUTPUTS: list[str] = []
REQUIRES: list[str] = []  # always report, failures included
WHOLE_DAY = True          # reads what every earlier stage of the date made (pipeline.runner._conflict)
_WANTED = ["ingest_log", "ephemeris", "predicted_ephemeris", "orbit_fit", "ground_track_error", "node_crossings", "maneuver_plan",
           "roll_profile", "roll_polynomials", "attitude_quaternions", "coverage_summary", "products",
           "reference_track"]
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
_DAY_RE = re.compile(r"^\d{4}-\d{2}-\d{2}$")
DIGEST = "day.json"                     # reports/<date>/day.json: the day's aggregates for mission.html
OK_STATUSES = ("ok", "skipped")
STAGE_NAMES = STAGES                    # the stage graph (pipeline.runner), each day's index row checks all


def _rows(wh, table: str, dates=None) -> list[dict]:
    """The table's rows as dicts."""
    if table not in schemas.all_tables():
        return []
    try:
        return wh.read(table, dates=dates, cache=table in HISTORY_TABLES).to_pylist()
    except Exception:  # a missing or unreadable table shows as empty on the page, with the stage status
        return []


def _columns(wh, table: str, date: str, names: list[str]) -> dict | None:
    """The named columns of one day's partition as numpy arrays (None when missing, unreadable or
    empty): the 1 Hz tables (86400 rows) are plotted from arrays, not from 86400 row dicts."""
    if table not in schemas.all_tables():
        return None
    try:
        t = wh.read(table, dates=[date]).select(names)
    except Exception:  # a missing or unreadable table shows as empty on the page, with the stage status
        return None
    if not t.num_rows:
        return None
    return {n: t.column(n).to_numpy(zero_copy_only=False) for n in names}


def _hours_np(epochs_utc, day0: dt.datetime) -> np.ndarray:
    """Hours of UTC labels (datetime64) from ``day0`` (tz-aware UTC): the same numbers as :func:`_hours`
    on the row dicts, at microsecond resolution (what ``to_pylist`` datetimes carry)."""
    us = np.asarray(epochs_utc).astype("datetime64[us]").astype("int64")
    d0 = int(np.datetime64(day0.replace(tzinfo=None), "us").astype("int64"))
    return (us - d0) / 1e6 / 3600.0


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
    grid, _ = nodes_stage.reference_grid(ctx.warehouse, cfg, ctx.satellite, cfg["nodes"]["interpolation"])
    rev = grid.rev_of(n.t_tt_s[asc])
    ok = rev >= 0
    asc, rev = asc[ok], rev[ok]
    err = ground_track_error(n.lon_deg[asc], rev, grid)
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
        from pipeline.ingest.service import ingest_log_tail

        logs = ingest_log_tail(wh, 20).to_pylist()      # the page shows the last 20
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
         "rms_cross_m", "drag_scale", "cr", "along_accel_mps2", "fit_start_utc", "fit_end_utc", "message"],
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
    roll = _columns(wh, "roll_profile", date, ["epoch_utc", "roll_arcsec"])
    polys = _rows(wh, "roll_polynomials", [date])
    tol = float(cfg["pointing"]["tolerance_arcsec"])
    sec = _table_section("Roll profile and polynomial fit", polys,
                         ["segment", "start_utc", "end_utc", "order", "basis", "rms_error_arcsec", "max_error_arcsec",
                          "n_samples"], note=f"uplinked polynomial set against the 1 Hz truth; tolerance {tol:g} arcsec",
                         empty="no roll polynomial set for this date",
                         bad=lambda r: (r.get("max_error_arcsec") or 0.0) > tol)
    if roll:
        sec["plots"].append(svg.line_plot([{"x": _hours_np(roll["epoch_utc"], day0),
                                            "y": roll["roll_arcsec"], "label": "roll (1 Hz truth)"}],
                                          title="commanded roll", xlabel="hours (UTC)", ylabel="roll [arcsec]"))
    if polys:
        mid = [((r["start_utc"] - day0).total_seconds() + (r["end_utc"] - day0).total_seconds()) / 7200 for r in polys]
        sec["plots"].append(svg.line_plot(
            [{"x": mid, "y": [r["max_error_arcsec"] for r in polys], "label": "max", "markers": True},
             {"x": mid, "y": [r["rms_error_arcsec"] for r in polys], "label": "rms", "markers": True}],
            title="polynomial fit error per segment", xlabel="hours (UTC), segment centre",
            ylabel="error [arcsec]", hbands=[(0.0, tol)]))
    sections.append(sec)
    sections.append(ground_track_map_section(ctx, _columns(
        wh, "roll_profile", date, ["epoch_tt_s", "target_lat_deg", "target_lon_deg", "target_x_itrf_m",
                                   "target_y_itrf_m", "target_z_itrf_m"])))

    # attitude
    att = _columns(wh, "attitude_quaternions", date, ["epoch_utc", "epoch_tt_s", "beta_prime_deg", "yaw_deg", "regime"])
    sec = _table_section("Yaw regime and Sun beta angle", [], empty="no attitude for this date")
    if att:
        h = _hours_np(att["epoch_utc"], day0)
        sec["plots"].append(svg.line_plot([{"x": h, "y": att["beta_prime_deg"], "label": "β′"},
                                           {"x": h, "y": att["yaw_deg"], "label": "yaw"}],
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
            "warnings": warnings, "sections": sections,
            "digest": day_digest(date, att, polys, man, prods, latest)}


INDEX_MEMO = ".index"     # reports/.index/<date>.json: a day's index row and the records it came from


def _index_row(wh, d: str, runs: list, prods: list, current: bool) -> dict:
    """One day's row of ``index.html`` from its ``runs`` and ``products`` rows."""
    runs = {r["stage"]: r for r in runs}
    if current:             # this stage is writing the page now: its record comes after
        runs[NAME] = {"status": "ok"}
    problems = stage_problems(runs)
    problems += [f"{p['kind']} refused" for p in prods if not p.get("verified")]
    return {"date": d, "ok": sum(runs.get(k, {}).get("status") in OK_STATUSES for k in STAGE_NAMES),
            "n_stages": len(STAGE_NAMES),
            "released": sum(bool(p.get("released")) for p in prods), "problems": "; ".join(problems)}


def _records_by_day(sums: dict) -> dict:
    """{day: sorted [(table, partition, recorded sha256)]} of ``sums`` ({table: its _checksums record})."""
    out: dict = {}
    for t, rec in sums.items():
        for k, v in rec.items():
            if k.startswith("date="):
                out.setdefault(k[5:15], []).append((t, k, v))
    return {d: sorted(v) for d, v in out.items()}


def _day_records_key(records: list) -> str:
    """One digest of a day's recorded ``runs`` and ``products`` partitions (:func:`_records_by_day`)."""
    import hashlib

    return hashlib.sha256(json.dumps(records).encode()).hexdigest()


_NO_MEMO = object()


def _memo_get(memo, key: str, field: str):
    """``memo``'s ``field`` (a JSON file ``{"key": ..., field: ...}``) while its key is ``key``, else
    ``_NO_MEMO`` (missing, torn or out of date): the memos of the index's rows and of the mission
    page's history, each keyed on the digest of a day's recorded partitions (:func:`_day_records_key`)."""
    try:
        m = json.loads(memo.read_bytes())
        if m.get("key") == key and field in m:
            return m[field]
    except (OSError, ValueError):
        pass
    return _NO_MEMO


def _memo_put(memo, key: str, field: str, value, durable: bool = True) -> None:
    """Keep ``value`` in ``memo`` under ``key`` (:func:`_memo_get`)."""
    atomic_write_bytes(memo, json.dumps({"key": key, field: value}, sort_keys=True).encode(), durable=durable)


def _index(ctx: StageContext) -> str:
    """``index.html``: one row per day. A day's row is a function of its ``runs`` and ``products``
    partitions only, so it is kept in ``reports/.index/<day>.json`` with the digest of the partitions'
    recorded sha256 (:func:`_day_records_key`) and read again while that digest is unchanged: the page
    of day 365 reads 364 small memos, not ~4400 partitions (14 s in a fresh process). A day whose
    records changed (a re-run, a new run record) is read from its partitions and its memo rewritten;
    today's row is always computed (its report record does not exist yet)."""
    wh = ctx.warehouse
    by_day = _records_by_day({t: wh._recorded(t) for t in ("runs", "products") if t in schemas.all_tables()})
    memo_dir = wh.root / "reports" / INDEX_MEMO
    days = []
    for d in sorted(p.name for p in (wh.root / "reports").iterdir()
                    if p.is_dir() and _DAY_RE.match(p.name)):      # not reports/campaigns/
        current = d == ctx.date
        key = _day_records_key(by_day.get(d, []))
        memo = memo_dir / f"{d}.json"
        row = _NO_MEMO if current else _memo_get(memo, key, "row")
        if row is _NO_MEMO:
            row = _index_row(wh, d, _rows(wh, "runs", [d]), _rows(wh, "products", [d]), current)
            if not current:
                _memo_put(memo, key, "row", row)
        days.append(row)
    return render.render_index({"mission": ctx.config["mission"]["name"], "satellite": ctx.satellite, "days": days})


MISSION_MEMO = ".mission"   # reports/.mission/<date>.json: a day's history rows for mission.html
MISSION_TABLES = ("ground_track_error", "products")
_MEMO_VERSION = 1           # in each memo's key: bump it when a memo's content changes (e.g. epoch_utc's unit: int ns)
_GTE_COLUMNS = ("object_id", "source", "epoch_utc", "error_m")
_PRODUCT_COLUMNS = ("satellite", "date", "kind", "released", "verified")


def _day_history(wh, d: str) -> dict:
    """Day ``d``'s rows of the history tables the mission page plots, as JSON-able lists: the node
    errors (``ground_track_error``: object_id, source, epoch as int ns UTC, error_m) and the products
    (satellite, date, kind, released, verified)."""
    gte = wh.read("ground_track_error", dates=[d], cache=True)
    g = {c: gte.column(c).to_pylist() if c != "epoch_utc" else
         gte.column(c).cast("int64").to_pylist() for c in _GTE_COLUMNS if c in gte.column_names}
    prods = wh.read("products", dates=[d], cache=True)
    prods = prods.select([c for c in _PRODUCT_COLUMNS if c in prods.column_names]).to_pylist()
    return {"gte": g, "products": [{**r, "date": str(r["date"])[:10]} if "date" in r else r for r in prods]}


def mission_history(wh) -> dict[str, dict]:
    """{day: :func:`_day_history`} for every day holding a partition of ``MISSION_TABLES``. A day's
    rows are a function of its partitions only, so they are kept in ``reports/.mission/<day>.json``
    with the digest of the partitions' recorded sha256 (as the index's rows, :func:`_index`) and read
    again while that digest is unchanged: the overview of day 365 in a fresh process reads 365 small
    memos, not 730 partitions (1.5 s). A day whose partitions changed is read from them and its memo
    rewritten; a day that cannot be read is left out (the page shows what could be read)."""
    by_day = _records_by_day({t: wh._recorded(t) for t in MISSION_TABLES if t in schemas.all_tables()})
    memo_dir = wh.root / "reports" / MISSION_MEMO
    out = {}
    for d in sorted(by_day):
        key = _day_records_key([_MEMO_VERSION] + by_day[d])
        memo = memo_dir / f"{d}.json"
        rows = _memo_get(memo, key, "rows")
        if rows is _NO_MEMO:
            try:
                rows = _day_history(wh, d)
            except Exception:  # noqa: BLE001 — an unreadable day is missing from the overview, with its status
                continue
            with contextlib.suppress(OSError):    # a read-only warehouse: the page is still made
                _memo_put(memo, key, "rows", rows, durable=False)
        out[d] = rows
    return out


def _gte_arrays(history: dict, satellite: str) -> dict | None:
    """The node errors of ``satellite`` over every day of ``history`` as arrays (source, epoch_utc
    datetime64[ns], error_m), or None when there is none (a row with no object_id counts)."""
    src, ep, err = [], [], []
    for d in sorted(history):
        g = history[d]["gte"]
        n = len(g.get("error_m", []))
        ids = g.get("object_id") or [None] * n
        sources = g.get("source") or [None] * n
        for k in range(n):
            if ids[k] in (None, satellite):
                src.append("ephemeris" if sources[k] is None else sources[k])
                ep.append(g["epoch_utc"][k])
                err.append(g["error_m"][k])
    if not err:
        return None
    return {"source": np.array(src, dtype=object), "epoch_utc": np.array(ep, "int64").astype("datetime64[ns]"),
            "error_m": np.array([np.nan if v is None else v for v in err], float)}


def run(ctx: StageContext) -> StageResult:
    if not ctx.config["products"]["html"]:
        return StageResult("ok", message="HTML disabled by products.html = false")
    context = build_context(ctx)
    html = render.render_daily(context)
    out = ctx.warehouse.root / "reports" / ctx.date / "summary.html"
    atomic_write_bytes(out, html.encode("utf-8"))
    atomic_write_bytes(out.with_name(DIGEST), json.dumps(context["digest"], indent=1, sort_keys=True).encode())
    index = ctx.warehouse.root / "reports" / "index.html"
    atomic_write_bytes(index, _index(ctx).encode("utf-8"))
    mission_html = render.render_mission(mission_context(ctx))
    atomic_write_bytes(ctx.warehouse.root / "reports" / "mission.html", mission_html.encode("utf-8"))
    problems = render.check_html(html) + [f"mission.html: {p}" for p in render.check_html(mission_html)]
    status = "ok" if not problems else "failed"
    return StageResult(status, rows=1, message=f"report {out.relative_to(ctx.warehouse.root)}" +
                       (f"; {'; '.join(problems)}" if problems else ""), outputs=[str(out), str(index), str(index.with_name("mission.html"))])


# ---------------------------------------------------------------------------------------- new pages
def stage_problems(runs: dict) -> list[str]:
    """Every stage of the graph that is not ok/skipped on a day: ``"<stage> <status>"``, or
    ``"<stage> did not run"`` when it has no run record (``runs``: {stage: latest runs row})."""
    out = []
    for name in STAGE_NAMES:
        r = runs.get(name)
        if r is None:
            out.append(f"{name} did not run")
        elif r["status"] not in OK_STATUSES:
            out.append(f"{name} {r['status']}")
    out += [f"{k} {v['status']}" for k, v in runs.items() if k not in STAGE_NAMES and v["status"] not in OK_STATUSES]
    return out


def ground_track_map_section(ctx: StageContext, roll_rows: dict | None, step_s: float = 30.0) -> dict:
    """Section "Ground track": the day's sub-satellite track from ``predicted_ephemeris`` (ITRF → WGS84
    geodetic, ops.geodesy) and the reference track the laser points at (``roll_profile`` targets), every
    ``step_s`` over [D, D+1) UTC, on an equirectangular map; the note gives the largest distance between
    the sub-satellite point (on the ellipsoid) and its target at the same epoch [km]."""
    import pyarrow.compute as pc

    from ops import geodesy

    sec = _table_section("Ground track", [], empty="no predicted ephemeris or roll profile for this date")
    t0, t1 = ts.utc_day_bounds_tt_s(ctx.date)
    sat = None
    try:
        tab = ctx.warehouse.read("predicted_ephemeris", [ctx.date],
                                 filter=(pc.field("epoch_tt_s") >= t0) & (pc.field("epoch_tt_s") < t1))
        tab = tab.select(["object_id", "epoch_tt_s", "x_itrf_m", "y_itrf_m", "z_itrf_m"])
        ids = np.asarray(tab.column("object_id").to_pylist(), dtype=object)
        tt = tab.column("epoch_tt_s").to_numpy()[ids == ctx.satellite]
        xyz = np.stack([tab.column(c).to_numpy()[ids == ctx.satellite] for c in ("x_itrf_m", "y_itrf_m", "z_itrf_m")], 1)
        o = np.argsort(tt)
        tt, xyz = tt[o], xyz[o]
        keep = np.r_[True, np.diff(np.floor((tt - t0) / step_s)) > 0] if tt.size else np.zeros(0, bool)
        tt, xyz = tt[keep], xyz[keep]
        if tt.size:
            lat, lon, _h = geodesy.ecef_to_geodetic(xyz)
            sat = (tt, np.rad2deg(lat), np.rad2deg(lon))
    except Exception:  # no prediction for the day: the map shows the reference only
        sat = None
    ref = None
    if roll_rows:                    # the day's roll_profile columns as arrays (nulls are NaN)
        def col(name):
            return np.asarray(roll_rows[name], float)

        rt = col("epoch_tt_s")
        keep = np.r_[True, np.diff(np.floor((rt - t0) / step_s)) > 0]
        ref = (rt[keep], col("target_lat_deg")[keep], col("target_lon_deg")[keep],
               np.stack([col(f"target_{c}_itrf_m")[keep] for c in "xyz"], axis=1))
    if sat is None and ref is None:
        return sec
    note = "1 px ≈ 55 km at this scale: the two tracks overlie; the roll section shows the pointing offset."
    if sat is not None and ref is not None:
        common, i, j = np.intersect1d(np.round(sat[0], 3), np.round(ref[0], 3), return_indices=True)
        if common.size:
            foot = geodesy.geodetic_to_ecef(np.deg2rad(sat[1][i]), np.deg2rad(sat[2][i]), np.zeros(common.size))
            d_km = np.linalg.norm(np.asarray(foot) .reshape(-1, 3) - ref[3][j], axis=1) / 1e3
            if np.isfinite(d_km).any():
                note = (f"largest distance from the sub-satellite point to its reference target: "
                        f"{np.nanmax(d_km):.2f} km (median {np.nanmedian(d_km):.2f} km, {common.size} epochs at "
                        f"{step_s:g} s); " + note)
    tracks = []
    if ref is not None:
        tracks.append({"lat_deg": ref[1], "lon_deg": ref[2], "label": "reference track (roll targets)",
                       "stroke_width": 3.0})
    if sat is not None:
        tracks.append({"lat_deg": sat[1], "lon_deg": sat[2], "label": "ground track (today's prediction)"})
    sec["plots"].append(svg.ground_track_map(tracks, title=f"ground track {ctx.date} (UTC day), equirectangular"))
    sec["note"] = note
    return sec


def _to_datetime(v):
    """A numpy datetime64 (UTC) as a tz-aware datetime for ``_fmt`` (other values unchanged)."""
    if isinstance(v, np.datetime64):
        us = int(v.astype("datetime64[us]").astype(np.int64))
        return dt.datetime(1970, 1, 1, tzinfo=dt.timezone.utc) + dt.timedelta(microseconds=us)
    return v


def day_digest(date: str, att: dict | None, polys: list[dict], man: list[dict], prods: list[dict],
               runs: dict) -> dict:
    """The day's aggregates for the mission page, from rows the daily page already read: β′ range [deg],
    yaw regimes and their changes, worst roll-fit error [arcsec], the planned burns, product counts."""
    d: dict = {"date": date}
    if att:                          # the day's attitude columns as arrays (``_columns``)
        order = np.argsort(np.asarray(att["epoch_tt_s"], float), kind="stable")
        beta = np.asarray(att["beta_prime_deg"], float)[order]
        reg = np.asarray(att["regime"], dtype=object)[order]
        yaw = np.asarray(att["yaw_deg"], float)[order]
        ep = np.asarray(att["epoch_utc"])[order]
        d["beta_prime_min_deg"] = float(np.nanmin(beta))
        d["beta_prime_max_deg"] = float(np.nanmax(beta))
        d["regime_first"], d["regime_last"] = str(reg[0]), str(reg[-1])
        d["yaw_first_deg"] = float(yaw[0])
        d["yaw_last_deg"] = float(yaw[-1])
        ch = np.flatnonzero(reg[1:] != reg[:-1])
        d["regime_changes"] = [{"epoch_utc": _fmt(_to_datetime(ep[k + 1])), "from": str(reg[k]), "to": str(reg[k + 1])}
                               for k in ch]
    if polys:
        d["roll_fit_max_arcsec"] = float(max(r["max_error_arcsec"] for r in polys))
    d["burns"] = [{"maneuver_id": r.get("maneuver_id"), "burn_index": r.get("burn_index"),
                   "ignition_utc": _fmt(r.get("ignition_utc")),
                   "dv_mps": float(np.sqrt(sum((r.get(c) or 0.0) ** 2 for c in ("dv_r_mps", "dv_t_mps", "dv_n_mps")))),
                   "fuel_kg": r.get("fuel_kg"), "mass_after_kg": r.get("mass_after_kg"),
                   "verified": r.get("verified")} for r in man if r.get("ignition_utc") is not None]
    # whether the day made a plan: a day waiting for a commanded maneuver (or whose plan failed) leaves
    # the burns planned before it standing (mission_context)
    from pipeline.stages.maneuver_plan import is_pending

    d["plan_made"] = bool(man) and not any(is_pending(r) for r in man)
    d["products_released"] = sorted(p["kind"] for p in prods if p.get("released"))
    d["products_refused"] = sorted(p["kind"] for p in prods if not p.get("verified"))
    d["stages_not_ok"] = stage_problems({**runs, NAME: {"status": "ok"}})   # this stage is running now
    return d


def _read_digests(wh) -> list[dict]:
    base = wh.root / "reports"
    out = []
    for p in sorted(base.glob(f"*/{DIGEST}")) if base.exists() else []:
        try:
            out.append(json.loads(p.read_text()))
        except (OSError, ValueError):   # a damaged digest: that day is missing from the overview
            continue
    return out


def _day_number(date: str, first: dt.date) -> float:
    return float((dt.date.fromisoformat(date[:10]) - first).days)


def mission_context(ctx: StageContext) -> dict:
    """The mission overview over every day with a report: ground-track error at the ascending nodes
    against ±[control] band_m; worst roll-fit error per day against [pointing] tolerance_arcsec; products
    released per day (``products``); the burns (Δv, fuel left = [spacecraft] fuel_kg − the fuel of
    the burns listed), each as last planned before its ignition; β′ range per day against ±[attitude]
    yaw_beta_threshold_deg and the yaw of the regime flown. Reads the rows of ``ground_track_error`` and
    ``products`` (:func:`mission_history`: one memo per day, kept while the day's partitions are
    unchanged) and the per-day digests."""
    wh, cfg = ctx.warehouse, ctx.config
    digests = {d["date"]: d for d in _read_digests(wh)}
    digests.setdefault(ctx.date, {"date": ctx.date})
    dates = sorted(digests)
    first = dt.date.fromisoformat(dates[0])
    xlabel = f"days from {dates[0]}"
    band = float(cfg["control"]["band_m"])
    tol = float(cfg["pointing"]["tolerance_arcsec"])
    thr = float(cfg["attitude"]["yaw_beta_threshold_deg"])
    sections, summary = [], []

    # ground-track error
    history = mission_history(wh)
    gte = _gte_arrays(history, ctx.satellite)
    sec = _table_section("Ground-track error at ascending nodes", [], empty="no node crossings")
    if gte is not None:
        series = []
        day0 = np.datetime64(first.isoformat(), "us")
        src_all = gte["source"]
        for src in sorted(set(src_all)):
            k = np.flatnonzero(src_all == src)
            ep = gte["epoch_utc"][k].astype("datetime64[us]")
            o = np.argsort(ep, kind="stable")
            series.append({"x": (ep[o] - day0).astype(np.int64) / 86400e6,
                           "y": gte["error_m"][k[o]], "label": src, "markers": True})
        err = np.asarray(gte["error_m"], float)
        out = int(np.sum(np.abs(err) > band))
        sec["note"] = (f"{err.size} ascending nodes: {np.nanmin(err):.0f} .. {np.nanmax(err):.0f} m; "
                       f"{out} outside the band ±{band:g} m")
        summary.append(("ground-track error", sec["note"]))
        sec["plots"].append(svg.line_plot(series, title="ground-track error (east positive) against the band",
                                          xlabel=xlabel, ylabel="error at equator [m]", hbands=[(-band, band)]))
    sections.append(sec)

    # roll fit
    sec = _table_section("Worst roll-fit error per day", [], empty="no roll polynomial sets")
    have = [d for d in dates if "roll_fit_max_arcsec" in digests[d]]
    if have:
        worst = np.array([digests[d]["roll_fit_max_arcsec"] for d in have])
        over = [d for d in have if digests[d]["roll_fit_max_arcsec"] > tol]
        sec["note"] = (f"{len(have)} days with a roll set: worst {worst.max():.3f} arcsec; {len(over)} over the "
                       f"tolerance {tol:g} arcsec" + (f" ({', '.join(over[:10])}{' …' if len(over) > 10 else ''})" if over else ""))
        summary.append(("roll fit", sec["note"]))
        sec["plots"].append(svg.line_plot([{"x": [_day_number(d, first) for d in have], "y": worst,
                                            "label": "max |fit − 1 Hz truth| of the day", "markers": True}],
                                          title="worst roll-fit error per day against the tolerance",
                                          xlabel=xlabel, ylabel="error [arcsec]", hbands=[(0.0, tol)]))
    sections.append(sec)

    # products
    prods = [p for d in sorted(history) for p in history[d]["products"] if p.get("satellite") in (None, ctx.satellite)]
    by_day: dict = {}
    for p in prods:
        by_day.setdefault(str(p["date"])[:10], []).append(p)
    sec = _table_section("Products released per day", [], empty="no products")
    if by_day:
        pd_ = sorted(by_day)
        rel = [sum(bool(p.get("released")) for p in by_day[d]) for d in pd_]
        bad = [sum(not p.get("verified") for p in by_day[d]) for d in pd_]
        kinds = sorted({p["kind"] for p in prods})
        rows = [{"kind": k, "days_released": sum(any(p["kind"] == k and p.get("released") for p in by_day[d]) for d in pd_),
                 "days_refused": sum(any(p["kind"] == k and not p.get("verified") for p in by_day[d]) for d in pd_)}
                for k in kinds]
        sec = _table_section("Products released per day", rows, ["kind", "days_released", "days_refused"],
                             bad=lambda r: r["days_refused"] > 0)
        sec["note"] = f"{len(pd_)} days with products; {sum(rel)} files released, {sum(bad)} refused"
        summary.append(("products", sec["note"]))
        sec["plots"].append(svg.line_plot([{"x": [_day_number(d, first) for d in pd_], "y": rel, "label": "released",
                                            "markers": True},
                                           {"x": [_day_number(d, first) for d in pd_], "y": bad, "label": "refused",
                                            "markers": True}],
                                          title="product files per day", xlabel=xlabel, ylabel="files"))
    sections.append(sec)

    # maneuvers: a day's plan supersedes every earlier-planned burn not yet ignited on that day, so the
    # list holds each burn as last planned before its ignition (the burns of the last day are pending).
    # A day that made no plan — a commanded maneuver pending (the burn day itself, usually), or no plan
    # rows — supersedes nothing; a digest from before ``plan_made`` counts as a plan
    burns: list = []
    for d in dates:
        if digests[d].get("plan_made", True):
            burns = [b for b in burns if b["ignition_utc"][:10] < d]
        burns += [{**b, "planned_on": d} for b in digests[d].get("burns", []) if b.get("ignition_utc")
                  and b["ignition_utc"][:10] >= d]
    rows = sorted(burns, key=lambda b: (b["ignition_utc"], b.get("burn_index") or 0))
    fuel0 = float(cfg["spacecraft"]["fuel_kg"])
    used = np.cumsum([r.get("fuel_kg") or 0.0 for r in rows])
    for r, u in zip(rows, used):
        r["fuel_left_kg"] = fuel0 - float(u)
        r["state"] = "pending" if r["planned_on"] == dates[-1] else "last plan before ignition"
    sec = _table_section("Maneuvers (as last planned before ignition)", rows,
                         ["ignition_utc", "maneuver_id", "burn_index", "dv_mps", "fuel_kg", "fuel_left_kg",
                          "planned_on", "state", "verified"], empty="no burn planned",
                         bad=lambda r: r.get("verified") is False)
    if rows:
        x = [_day_number(r["ignition_utc"], first) for r in rows]
        sec["note"] = (f"{len(rows)} burns: total Δv {sum(r['dv_mps'] for r in rows):.4f} m/s, fuel "
                       f"{float(used[-1]):.4f} kg; fuel left after the last {rows[-1]['fuel_left_kg']:.3f} kg "
                       f"([spacecraft] fuel_kg {fuel0:g} kg minus the fuel of the burns listed)")
        summary.append(("maneuvers", sec["note"]))
        sec["plots"].append(svg.line_plot([{"x": x, "y": [r["dv_mps"] for r in rows], "label": "Δv per burn",
                                            "markers": True}], title="Δv per burn", xlabel=xlabel, ylabel="Δv [m/s]"))
        sec["plots"].append(svg.line_plot([{"x": x, "y": [r["fuel_left_kg"] for r in rows], "label": "fuel left",
                                            "markers": True}], title="fuel left after each burn",
                                          xlabel=xlabel, ylabel="fuel [kg]"))
    sections.append(sec)

    # beta prime and yaw regime
    have = [d for d in dates if "beta_prime_min_deg" in digests[d]]
    changes = [{"date": d, **c} for d in have for c in digests[d].get("regime_changes", [])]
    sec = _table_section("Sun beta angle and yaw regime", changes, ["date", "epoch_utc", "from", "to"],
                         empty="no attitude")
    if have:
        x = [_day_number(d, first) for d in have]
        xs = [v for v in x for _ in (0, 1)]
        sec["note"] = (f"β′ {min(digests[d]['beta_prime_min_deg'] for d in have):.2f} .. "
                       f"{max(digests[d]['beta_prime_max_deg'] for d in have):.2f} deg; {len(changes)} yaw regime "
                       f"changes (threshold ±{thr:g} deg)")
        summary.append(("β′ and yaw", sec["note"]))
        sec["plots"].append(svg.line_plot(
            [{"x": x, "y": [digests[d]["beta_prime_min_deg"] for d in have], "label": "β′ min"},
             {"x": x, "y": [digests[d]["beta_prime_max_deg"] for d in have], "label": "β′ max"}],
            title="Sun beta angle per day against the yaw threshold", xlabel=xlabel, ylabel="β′ [deg]",
            hbands=[(-thr, thr)]))
        sec["plots"].append(svg.line_plot(
            [{"x": [v + (0.999 if k % 2 else 0.0) for k, v in enumerate(xs)],
              "y": [digests[d][f"yaw_{'last' if k else 'first'}_deg"] for d in have for k in (0, 1)],
              "label": "yaw of the regime (start and end of each day)"}],
            title="yaw regime", xlabel=xlabel, ylabel="yaw [deg]"))
    sections.append(sec)

    # days with a problem
    bad_days = [{"date": d, "problems": "; ".join(digests[d].get("stages_not_ok", []) +
                                                    [f"{k} refused" for k in digests[d].get("products_refused", [])])}
                for d in dates if digests[d].get("stages_not_ok") or digests[d].get("products_refused")]
    sections.append(_table_section("Days with a problem", bad_days, ["date", "problems"],
                                   empty="none: every stage ok and every product verified on every day",
                                   bad=lambda r: True))
    return {"mission": cfg["mission"]["name"], "satellite": ctx.satellite, "first_date": dates[0],
            "last_date": dates[-1], "n_days": len(dates), "summary": summary, "sections": sections}
