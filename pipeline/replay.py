"""``rgtops replay``: a real mission's files through the daily batch.

``replay(mission_path, warehouse, cfg)`` ingests the files named by the config's ``[replay]`` section
(``ephemeris_files`` for ``mission.satellite``, ``space_weather_files``), chooses the batch days the
ephemeris allows and runs the daily batch over them (``pipeline.runner.run_batch``, the same as
``rgtops run --date D1 --through D2``), then returns the per-day summary the README tables show
(``summary``). Paths are absolute, relative to the working directory, or else relative to the mission
file's folder. Days: from the first day D with a whole ``fit.span_s`` of positions before D 00:00
(``replay.start_date`` overrides) to the last day D whose previous day is covered to its end
(``replay.end_date`` overrides).

The reference ground track set: with ``nodes.grid_reference = "rgt"`` (the three shipped replay
configs) the mission's RGT set (``rgtops design rgt``: the config's ``[rgt]`` solution, anchored on
the first ascending node of the replayed file) is written to ``<warehouse>/replay_inputs/rgt/
rgt_set.csv`` and ingested before the batch (:func:`rgt_files`), so node crossings and the
ground-track error, the roll profile, the attitude targets and coverage all use that one reference,
as the demo's do. ``grid_reference = "first_node"`` keeps the linear grid and no RGT set.
"""
from __future__ import annotations

import datetime as dt
from pathlib import Path

import numpy as np

from ops import timescales
from pipeline import runner
from pipeline.ingest.base import IngestOptions
from pipeline.ingest.service import ingest_files, load_ephemeris
from pipeline.warehouse import Warehouse


class ReplayError(ValueError):
    """A replay that cannot start: names the config key or the file."""


def resolve_path(value: str, mission_path: str | Path | None, key: str) -> Path:
    p = Path(value)
    cands = [p] if p.is_absolute() else [Path.cwd() / p] + ([Path(mission_path).parent / p] if mission_path else [])
    for c in cands:
        if c.is_file():
            return c.resolve()
    raise ReplayError(f"{key}: file not found: {value}")


def replay_files(cfg: dict, mission_path) -> tuple[list[Path], list[Path]]:
    rp = cfg["replay"]
    eph = [resolve_path(v, mission_path, "replay.ephemeris_files") for v in rp["ephemeris_files"]]
    sw = [resolve_path(v, mission_path, "replay.space_weather_files") for v in rp["space_weather_files"]]
    if not eph:
        raise ReplayError("replay.ephemeris_files is empty: the mission names no real orbit to replay")
    return eph, sw


def batch_days(t_tt_s: np.ndarray, span_s: float) -> tuple[str, str]:
    """(first, last) batch day allowed by ephemeris epochs ``t_tt_s`` (module docstring)."""
    first_lab = timescales.tt_s_to_utc(np.array([t_tt_s[0] + span_s]))[0]
    d_first = (first_lab.astype("datetime64[D]") + np.timedelta64(1, "D"))
    last_lab = timescales.tt_s_to_utc(np.array([t_tt_s[-1]]))[0]
    d_last = last_lab.astype("datetime64[D]")
    return str(d_first), str(d_last)


def rgt_files(cfg: dict, folder: Path, progress=None) -> list[Path]:
    """The mission's RGT set as ``folder/rgt/rgt_set.csv`` (its cycle-1 epochs; ``pipeline.rgt``), the
    reference orbit's closure reported through ``progress``. [] unless ``nodes.grid_reference = "rgt"``."""
    if cfg["nodes"]["grid_reference"] != "rgt":
        return []
    from pipeline import rgt as prgt

    say = progress_text(progress)
    orbit = prgt.reference_orbit(cfg)
    say(f"replay: reference orbit closes to {orbit.closure_pos_m:.3f} m, {orbit.closure_vel_mps * 1e3:.3f} mm/s "
        f"after {orbit.revs} revolutions (ideal Earth, rgtops design rgt)")
    rset = prgt.rgt_set(cfg, orbit)
    _, _, node_cycle = prgt.anchor(cfg)
    return prgt.write_set(folder / "rgt", rset, cycle=node_cycle, set_cycle=int(cfg["rgt"]["set_cycle"]),
                          mission=cfg["mission"]["name"], per_track=False, with_index=False)


def progress_text(progress):
    """The replay's own progress lines: on stderr when the caller asked for the runner's progress lines
    (``progress`` takes stage outcomes, not text), else none."""
    if progress is None:
        return lambda msg: None
    import sys

    return lambda msg: print(msg, file=sys.stderr)


def replay(mission_path, warehouse, cfg: dict, *, progress=None, force: bool = False):
    """Ingest, then the daily batch over the replay days. Returns (ingest outcomes, dates, stage outcomes)."""
    eph, sw = replay_files(cfg, mission_path)
    wh = Warehouse(warehouse)
    sat = cfg["mission"]["satellite"]
    outs = ingest_files(wh, sw, IngestOptions()) + ingest_files(wh, eph, IngestOptions(satellite=sat))
    outs += ingest_files(wh, [str(p) for p in rgt_files(cfg, wh.root / "replay_inputs", progress)], IngestOptions())
    bad = [o for o in outs if o.status == "rejected"]
    if bad:
        raise ReplayError(f"{bad[0].name}: rejected by ingest: {bad[0].reason}")
    e = load_ephemeris(wh, sat)
    first, last = batch_days(e.t_tt_s, float(cfg["fit"]["span_s"]))
    first = cfg["replay"]["start_date"] or first
    last = cfg["replay"]["end_date"] or last
    if dt.date.fromisoformat(last) < dt.date.fromisoformat(first):
        raise ReplayError(f"replay: the files of {sat} allow no batch day (first {first}, last {last})")
    dates = runner.dates_between(first, last)
    outcomes = runner.run_batch(warehouse, dates, cfg, force=force, progress=progress)
    return outs, dates, outcomes


def summary(warehouse, dates: list[str], sat: str) -> list[dict]:
    """Per day: fit RMS R/T/N (and the fitted empirical along-track acceleration, nm/s², when estimated),
    the 24-h prediction check (largest along-track and 3-D), the ground-track
    error range against the grid, and the kinds of product released (the ``products`` table)."""
    wh = Warehouse(warehouse)
    rows = []

    def read(table, d):
        if d not in wh.dates(table):
            return None
        t = wh.read(table, [d])
        col = "object_id" if "object_id" in t.column_names else "satellite"
        return t.filter(np.array([x == sat for x in t.column(col).to_pylist()], dtype=bool))

    for d in dates:
        r = {"date": d}
        f = read("orbit_fit", d)
        if f is not None and f.num_rows and f.column("status")[0].as_py() == "converged":
            for k in ("rms_radial_m", "rms_along_m", "rms_cross_m", "drag_scale", "cr"):
                r[f"fit_{k}" if k.startswith("rms") else k] = f.column(k)[0].as_py()
            r["maneuver_note"] = f.column("maneuver_note")[0].as_py() or ""
            if "along_accel_estimated" in f.column_names and f.column("along_accel_estimated")[0].as_py():
                r["fit_along_accel_nmps2"] = f.column("along_accel_mps2")[0].as_py() * 1e9   # nm/s²
        c = read("prediction_check", d)
        if c is not None and c.num_rows:
            h = c.column("horizon_s").to_numpy()
            k = int(np.argmax(h))
            r["check_horizon_s"] = float(h[k])
            for col in ("max_abs_along_m", "along_at_end_m", "max_3d_m", "rms_along_m"):
                r[f"pred_{col}"] = c.column(col)[k].as_py()
        pr = read("products", d)
        if pr is not None:
            kinds = [k for k, ok in zip(pr.column("kind").to_pylist(), pr.column("released").to_pylist()) if ok]
            r["released"] = " ".join(sorted(kinds))
        g = read("ground_track_error", d)
        if g is not None and g.num_rows:
            em = g.column("error_m").to_numpy(zero_copy_only=False)
            em = em[np.isfinite(em)]
            if em.size:
                r["gte_min_m"], r["gte_max_m"] = float(em.min()), float(em.max())
        rows.append(r)
    return rows
