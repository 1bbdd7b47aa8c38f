"""A mission's reference ground track set: design from the mission config, files, and the warehouse grid.

``[rgt]`` in the mission TOML (``pipeline/missions/demo.toml`` lists every key):

- the anchor: RGT 1's ascending node at ``node_lon_deg`` (ITRF) and ``node_epoch_utc`` (in mission
  cycle ``node_cycle``; "" = ``orbit.reference_epoch_utc``);
- the solved reference orbit (``node_radius_m``, ``node_v_east_mps``, ``node_v_north_mps``,
  ``node_v_up_mps``, ``cycle_length_s``), printed by ``rgtops design rgt --solve``; all 0 = solve it
  (ops.rgt.solve_reference_orbit: about 20 s for a 25-day cycle, 1.5 min for 91 days);
- ``inclination_deg``: the mean inclination the design holds (0 = ``orbit.inclination_deg``): through
  RGT 1's node the exact-repeat orbits form a one-parameter family, their inclination;
- ``step_s``: the sampling step of the RGT vertices.

The design force model is the mission's gravity field (``[force_model]`` file, ``[rgt]`` degree/order —
the reference is designed once, whatever field the daily batch runs with) on the ideal
Earth of ``ops.rgt`` (uniform rotation, fixed pole), no drag and no third bodies: the part of the
dynamics that repeats in the Earth-fixed frame. The RGT set (``ops.rgt.RGTSet``) is written as CSV (the
rgtops reference-track CSV v1, one file per RGT and one file with the whole set), KML in the ICESat-2
layout, and an index CSV; stored once in ``reference_track`` it is the single reference of the batch:
:func:`grid_from_warehouse` gives the control grid (the RGTs' node longitudes, ``ops.rgt.ReferenceGrid``)
and :func:`cycle_length_s` the shift that maps its time tags into any cycle.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ops import rgt as ops_rgt
from ops import timescales as ts

DESIGN_MAX_STEP_S = 300.0         # DOP853 at rtol 1e-11 chooses ~200 s steps here; 120 s (the default) adds cost, not accuracy
INDEX_COLUMNS = "track_id,node_lon_deg,node_epoch_utc,cycle,cycle_length_s"


def design_force(cfg: dict):
    """ForceModel of the RGT design (module docstring)."""
    from ops.propagator import ForceModel

    fm, r = cfg["force_model"], cfg["rgt"]
    f = ForceModel.from_dict({
        "gravity": {"model": fm["gravity_model"], "file": fm["gravity_file"], "degree": r["degree"],
                    "order": r["order"]},
        "drag": {"model": "none"}, "third_body": []})
    f.earth_rotation = "uniform"
    return f


def _propagate_fn(cfg: dict):
    from ops.propagator import Spacecraft, propagate

    force = design_force(cfg)
    craft = Spacecraft(1000.0, 1.0, 2.2)          # no drag: mass and area do not enter

    def fn(t0, r0, v0, t_out):
        tr = propagate(t0, r0, v0, t_out, force, craft, max_step_s=DESIGN_MAX_STEP_S)
        return tr.r_m, tr.v_mps

    def node(t0, r0, v0, t_near):
        """Inertial state at the ascending node nearest ``t_near`` (searched up to 1/4 day after it)."""
        tr = propagate(t0, r0, v0, np.array([t_near + 21600.0]), force, craft, events=["ascending_node"],
                       max_step_s=DESIGN_MAX_STEP_S)
        hit = min((e for e in tr.events if e.kind == "ascending_node"), key=lambda e: abs(e.t_tt_s - t_near))
        return hit.t_tt_s, hit.r_m, hit.v_mps

    def traj(t0, r0, v0, t_out):
        tr = propagate(t0, r0, v0, t_out, force, craft, events=["ascending_node"], max_step_s=DESIGN_MAX_STEP_S)
        return tr.r_m, tr.v_mps, [e.t_tt_s for e in tr.events if e.kind == "ascending_node"]

    return fn, traj, node


def anchor(cfg: dict) -> tuple[float, float, int]:
    """(t_tt_s, lon_deg, cycle) of RGT 1's ascending node as the config gives it."""
    r = cfg["rgt"]
    text = r["node_epoch_utc"] or cfg["orbit"]["reference_epoch_utc"]
    t = float(ts.utc_to_tt_s(np.array([ts.parse_iso(text)]))[0])
    return t, float(r["node_lon_deg"]), int(r["node_cycle"])


def design_inclination_deg(cfg: dict) -> float:
    """Mean inclination (J2 first order, degrees) the design holds: ``rgt.inclination_deg``, else
    ``orbit.inclination_deg``."""
    return float(cfg["rgt"]["inclination_deg"]) or float(cfg["orbit"]["inclination_deg"])


def stored_orbit(cfg: dict) -> ops_rgt.ReferenceOrbit | None:
    """The solved reference orbit the config carries (None when its ``[rgt]`` state is 0)."""
    r = cfg["rgt"]
    if not (r["node_radius_m"] > 0 and r["cycle_length_s"] > 0):
        return None
    t, lon, _ = anchor(cfg)
    o = cfg["orbit"]
    return ops_rgt.ReferenceOrbit(t, lon, float(r["node_radius_m"]),
                                  np.array([r["node_v_east_mps"], r["node_v_north_mps"], r["node_v_up_mps"]], float),
                                  float(r["cycle_length_s"]), int(o["repeat_revs"]), int(o["repeat_days"]))


_ORBITS: dict = {}      # reference_orbit's results in this process, by the config sections they depend on


def reference_orbit(cfg: dict, solve: bool = False, progress=None) -> ops_rgt.ReferenceOrbit:
    """The mission's exact-repeat reference orbit with its closure measured (one propagation over the
    cycle): the stored solution, or solved when ``solve`` or when the config has none. A pure function
    of ``[rgt]``, ``[orbit]`` and ``[force_model]``: kept per process, so a process that designs or
    generates several times (the demo's inputs, ``design rgt`` from the API) propagates the cycle once
    (a copy is returned)."""
    import copy
    import json

    key = json.dumps([cfg["rgt"], cfg["orbit"], cfg["force_model"], bool(solve)], sort_keys=True, default=str)
    if key not in _ORBITS:
        _ORBITS[key] = _reference_orbit(cfg, solve, progress)
    return copy.deepcopy(_ORBITS[key])


def _reference_orbit(cfg: dict, solve: bool, progress) -> ops_rgt.ReferenceOrbit:
    fn, _, node = _propagate_fn(cfg)
    orb = None if solve else stored_orbit(cfg)
    if orb is None:
        t, lon, _ = anchor(cfg)
        o = cfg["orbit"]
        inc = design_inclination_deg(cfg)
        guess = ops_rgt.mean_repeat_guess(t, lon, int(o["repeat_revs"]), int(o["repeat_days"]), inc,
                                          float(o["eccentricity"]), float(o["argp_deg"]))
        orb = ops_rgt.solve_reference_orbit(guess, node, max_iterations=40, tol_pos_m=0.01, tol_vel_mps=1e-5,
                                            inclination_rad=np.radians(inc),
                                            progress=progress)
    orb.closure_pos_m, orb.closure_vel_mps = ops_rgt.closure_of(orb, fn)
    return orb


def rgt_set(cfg: dict, orbit: ops_rgt.ReferenceOrbit, step_s: float | None = None,
            tracks: int | None = None) -> ops_rgt.RGTSet:
    """Sample the reference orbit over one cycle (epochs of the anchor's cycle) and cut it into RGTs
    (only the first ``tracks`` RGTs when given)."""
    _, traj, _ = _propagate_fn(cfg)
    return ops_rgt.sample_rgt_set(orbit, traj, float(step_s or cfg["rgt"]["step_s"]), tracks)


def cycle_length_s(cfg: dict) -> float:
    """T of the mission's RGT set: ``rgt.cycle_length_s``, else N nominal nodal periods (Lee eq. 1)."""
    T = float(cfg["rgt"]["cycle_length_s"])
    if T > 0:
        return T
    from ops import elements, meanmodel

    o = cfg["orbit"]
    dl = float(cfg["control"]["dlong_deg"]) or 360.0 * float(o["repeat_days"]) / float(o["repeat_revs"])
    i, e = np.radians(float(o["inclination_deg"])), float(o["eccentricity"])
    od, _, _ = elements.j2_secular_rates(meanmodel.sma_for_dlong_m(dl, i, e), e, i)
    return float(o["repeat_revs"]) * float(np.radians(dl) / (elements.OMEGA_EARTH_RADPS - od))


def _labels(t_tt_s):
    return ts.tt_s_to_utc(np.asarray(t_tt_s, float))


def track_csv(s: ops_rgt.RGTSet, tracks, cycle_shift_s: float = 0.0, comments=()) -> bytes:
    """RGTs ``tracks`` of the set as rgtops reference-track CSV v1 (epochs shifted by ``cycle_shift_s``)."""
    from pipeline.ingest.reftrack_csv import write_csv

    k = np.isin(s.track, np.asarray(list(tracks)))
    return write_csv(s.track[k], s.lat_deg[k], s.lon_deg[k], np.zeros(int(k.sum())),
                     _labels(s.t_tt_s[k] + cycle_shift_s), comments=comments)


_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")


def _kml_times(seconds) -> tuple[list[str], np.ndarray]:
    """``dd-Mon-yyyy hh:mm:ss`` (English month names, as the ICESat-2 files) and day of year of
    ``datetime64[s]`` UTC labels, all at once."""
    sec = np.asarray(seconds, "datetime64[s]")
    doy = (sec.astype("datetime64[D]") - sec.astype("datetime64[Y]").astype("datetime64[D]")).astype(np.int64) + 1
    when = [f"{x[8:10]}-{_MONTHS[int(x[5:7]) - 1]}-{x[:4]} {x[11:19]}"
            for x in np.datetime_as_string(sec, unit="s").tolist()]
    return when, doy


def track_kml(s: ops_rgt.RGTSet, track: int, cycle: int, cycle_shift_s: float = 0.0,
              tag_every_s: float = 60.0) -> bytes:
    """One RGT as KML in the ICESat-2 layout (``pipeline.ingest.kml_rgt``): the LineString of every
    vertex, then one time-tagged Point a ``tag_every_s`` on vertices, description
    ``RGT n / dd-Mon-yyyy hh:mm:ss / DOY ddd / Cycle cc``."""
    from xml.sax.saxutils import escape

    k = np.flatnonzero(s.track == track)
    t = s.t_tt_s[k] + cycle_shift_s
    lat, lon = s.lat_deg[k], s.lon_deg[k]
    coords = " ".join(f"{float(lon[i])!r},{float(lat[i])!r},0" for i in range(k.size))
    out = ['<?xml version="1.0" encoding="utf-8"?>',
           '<kml xmlns="http://www.opengis.net/kml/2.2">', "<Document>",
           f"<name>IS2-layout RGT {track} cycle {cycle} (rgtops design rgt)</name>",
           f"<Placemark><name>RGT {track}</name><LineString><altitudeMode>clampToGround</altitudeMode>"
           f"<coordinates>{coords}</coordinates></LineString></Placemark>"]
    # one tag a tag_every_s from the node, on a vertex; the layout's descriptions carry whole UTC seconds,
    # so the tag's time is the vertex epoch rounded to the second (the CSV keeps microseconds)
    tags, last = [], -np.inf
    for i in range(k.size):
        if not t[i] - last < tag_every_s - 1e-6:
            tags.append(i)
            last = t[i]
    lab = np.asarray(_labels(t[tags]), "datetime64[ns]") + np.timedelta64(500, "ms")
    for i, when, doy in zip(tags, *_kml_times(lab.astype("datetime64[s]"))):
        desc = f"RGT {track}\n{when}\nDOY {doy:03d}\nCycle {cycle}"
        out.append(f"<Folder><Placemark><description>{escape(desc)}</description><Point>"
                   f"<altitudeMode>clampToGround</altitudeMode><coordinates>{float(lon[i])!r},{float(lat[i])!r},0</coordinates>"
                   f"</Point></Placemark><name>RGT {track} DOY-{doy:03d} {when}</name></Folder>")
    out += ["</Document>", "</kml>"]
    return ("\n".join(out) + "\n").encode()


def index_csv(s: ops_rgt.RGTSet, cycle: int, cycle_shift_s: float = 0.0) -> bytes:
    """RGT index: track, node longitude, node epoch (UTC, cycle ``cycle``), cycle, cycle length."""
    lab = ts.format_iso_utc(_labels(s.node_t_tt_s + cycle_shift_s), 6)
    rows = [INDEX_COLUMNS] + [f"{k + 1},{float(s.node_lon_deg[k])!r},{lab[k]},{cycle},{float(s.cycle_s)!r}"
                              for k in range(s.node_t_tt_s.size)]
    return ("\n".join(rows) + "\n").encode()


def write_set(out: Path, s: ops_rgt.RGTSet, cycle: int, set_cycle: int, mission: str,
              per_track: bool = True, with_index: bool = True) -> list[Path]:
    """Write the set's files under ``out`` (epochs of mission cycle ``cycle``; the set's own epochs are
    of ``set_cycle``): ``rgt_set.csv`` (every RGT), ``rgt_index.csv``, and per RGT ``RGT_nnnn.csv`` and
    ``RGT_nnnn.kml`` when ``per_track`` (the index only ``with_index``). Atomic writes."""
    from pipeline.warehouse import atomic_write_files

    out.mkdir(parents=True, exist_ok=True)
    shift = (int(cycle) - int(set_cycle)) * s.cycle_s
    note = (f"{mission} reference ground track set, cycle {cycle} epochs, {s.node_t_tt_s.size} RGTs, "
            f"cycle {s.cycle_s:.3f} s (rgtops design rgt)",)

    def files():                                  # rendered one at a time as they are written
        yield out / "rgt_set.csv", track_csv(s, range(1, s.node_t_tt_s.size + 1), shift, note)
        if with_index:
            yield out / "rgt_index.csv", index_csv(s, cycle, shift)
        if per_track:
            for k in range(1, s.node_t_tt_s.size + 1):
                yield out / f"RGT_{k:04d}.csv", track_csv(s, [k], shift, note)
                yield out / f"RGT_{k:04d}.kml", track_kml(s, k, cycle, shift)

    return atomic_write_files(files())


# --- the stored set in the warehouse ---------------------------------------------------------------

def _node_of(point_index, epoch_tt_s, lat_deg, lon_deg) -> tuple[float, float]:
    """Ascending node (epoch TT s, lon deg) of a track from its first vertices: the vertex epochs
    interpolated in point index between time tags, then the line through the first two vertices
    extrapolated to latitude 0 (the published ICESat-2 files start ~0.5 s after the node)."""
    tag = np.isfinite(epoch_tt_s)
    if tag.sum() < 2:
        return np.nan, np.nan
    tv = np.interp(point_index, point_index[tag], epoch_tt_s[tag])
    if abs(lat_deg[0]) < 1e-12 or lat_deg[1] == lat_deg[0]:
        return float(tv[0]), float(lon_deg[0])
    f = -lat_deg[0] / (lat_deg[1] - lat_deg[0])
    dlon = ((lon_deg[1] - lon_deg[0] + 180.0) % 360.0) - 180.0
    lon = ((lon_deg[0] + f * dlon + 180.0) % 360.0) - 180.0
    return float(tv[0] + f * (tv[1] - tv[0])), float(lon)


def grid_from_table(t, cfg: dict) -> ops_rgt.ReferenceGrid | None:
    """The RGT control grid from ``reference_track`` rows (every track that has time tags)."""
    import pyarrow.compute as pc

    if t is None or t.num_rows == 0:
        return None
    vert = pc.fill_null(pc.equal(t.column("point_kind"), "vertex"), False)
    t = t.filter(vert)
    if t.num_rows == 0:
        return None
    tid = t.column("track_id").to_numpy(zero_copy_only=False).astype(np.int64)
    pidx = t.column("point_index").to_numpy(zero_copy_only=False).astype(np.int64)
    ep = np.asarray(t.column("epoch_tt_s").cast("float64").to_numpy(zero_copy_only=False), float)
    lat = np.asarray(t.column("lat_deg").to_numpy(zero_copy_only=False), float)
    lon = np.asarray(t.column("lon_deg").to_numpy(zero_copy_only=False), float)
    cyc = t.column("cycle").to_pylist()
    o = np.lexsort((pidx, tid))
    tid, pidx, ep, lat, lon = tid[o], pidx[o], ep[o], lat[o], lon[o]
    cyc = [cyc[i] for i in o]
    starts = np.flatnonzero(np.r_[True, np.diff(tid) != 0])
    ends = np.r_[starts[1:], tid.size]
    tracks, nt, nl, cycles = [], [], [], set()
    for a, b in zip(starts, ends):
        tn, ln = _node_of(pidx[a:b], ep[a:b], lat[a:b], lon[a:b])
        if np.isfinite(tn):
            tracks.append(int(tid[a]))
            nt.append(tn)
            nl.append(ln)
            cycles.add(cyc[a] if cyc[a] is not None else int(cfg["rgt"]["set_cycle"]))
    if not tracks:
        return None
    if len(cycles) > 1:
        raise ValueError(f"reference_track holds RGTs of several cycles {sorted(cycles)}: store one set")
    return ops_rgt.ReferenceGrid(np.array(tracks), np.array(nt), np.array(nl), int(cfg["orbit"]["repeat_revs"]),
                                 cycle_length_s(cfg), int(cycles.pop()))


def read_grid_rows(wh):
    """The ``reference_track`` rows the grid needs: the first vertices of each track and the time tags
    (a filter: the whole 1.5 M-point set is not read for the grid)."""
    import pyarrow.compute as pc

    if not wh.files("reference_track"):
        return None
    f = pc.field("point_index")
    tagged = ~pc.field("epoch_tt_s").is_null(nan_is_null=True)
    return wh.read("reference_track", filter=(f <= 1) | ((f <= 200) & tagged))


_GRID_MEMO: dict = {}


def grid_from_warehouse(wh, cfg: dict) -> ops_rgt.ReferenceGrid | None:
    """The mission's control grid from the stored RGT set (None when no time-tagged set is stored).

    Four stages of a day ask for it (nodes, maneuver_plan, roll_profile, report): it is built once per
    process while the ``reference_track`` files (path, size, mtime, inode) and the config values it
    depends on are unchanged. Callers must not modify the returned grid."""
    files = wh.files("reference_track")
    if not files:
        return None
    stats = tuple((str(p.resolve()), st.st_size, st.st_mtime_ns, st.st_ino) for p in files for st in [p.stat()])
    key = (stats, int(cfg["orbit"]["repeat_revs"]), cycle_length_s(cfg), int(cfg["rgt"]["set_cycle"]))
    if key not in _GRID_MEMO:
        if len(_GRID_MEMO) > 64:
            _GRID_MEMO.clear()
        _GRID_MEMO[key] = grid_from_table(read_grid_rows(wh), cfg)
    return _GRID_MEMO[key]
