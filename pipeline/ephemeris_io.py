"""Ephemeris rows in memory: :class:`EphemerisArrays` and the one conversion every ephemeris parser uses.

:func:`ephemeris_table` turns parsed states (calendar labels in a named time scale, positions/velocities in
a named frame, SI units) into ``ephemeris`` rows: TT seconds since J2000.0 and UTC labels
(:mod:`ops.timescales`), GCRF and ITRF states (:func:`ops.frames.transform_state`, IAU 2006/2000A
CIO-based with IERS EOP). :func:`arrays_from_table` goes back from rows to arrays.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa

from ops import frames, timescales

_NS_PER_S = 1_000_000_000


@dataclass
class EphemerisArrays:
    """States of one object, sorted by time.

    ``t_tt_s`` (N,) TT seconds since J2000.0; ``r_gcrf_m`` (N,3) m and ``v_gcrf_mps`` (N,3) m/s in GCRF;
    ``r_itrf_m``/``v_itrf_mps`` the Earth-fixed state (velocity relative to ITRF) when known;
    ``source`` lineage (file names, sha256, format, original frame and time scale)."""

    object_id: str
    t_tt_s: np.ndarray
    r_gcrf_m: np.ndarray
    v_gcrf_mps: np.ndarray
    r_itrf_m: np.ndarray | None = None
    v_itrf_mps: np.ndarray | None = None
    source: dict = field(default_factory=dict)
    maneuver: np.ndarray | None = None      # (N,) bool: the SP3-c/d 'M' flag (a maneuver since the previous epoch)

    def __len__(self) -> int:
        return int(self.t_tt_s.shape[0])

    @property
    def epoch_utc(self) -> np.ndarray:
        """UTC labels (datetime64[ns])."""
        return timescales.tt_s_to_utc(self.t_tt_s)

    def state(self, frame: str) -> tuple[np.ndarray, np.ndarray]:
        """(r_m, v_mps) (N,3) in ``frame`` (GCRF, EME2000, ITRF, TEME or an alias)."""
        name = frames.canonical_frame(frame)
        if name == "GCRF":
            return self.r_gcrf_m.copy(), self.v_gcrf_mps.copy()
        if name == "ITRF" and self.r_itrf_m is not None:
            return self.r_itrf_m.copy(), self.v_itrf_mps.copy()
        return frames.transform_state(self.t_tt_s, self.r_gcrf_m, self.v_gcrf_mps, "GCRF", name)


def civil_to_labels(year, month, day, hour, minute, sec) -> np.ndarray:
    """Vectorized calendar fields → ``datetime64[ns]`` labels (proleptic Gregorian; scale is the caller's).

    ``sec`` may be fractional and may be 60.x (leap second: carried into the next minute, as
    :func:`ops.timescales.parse_iso` does). Days from civil: H. Hinnant's ``days_from_civil`` algorithm."""
    y = np.asarray(year, dtype=np.int64) - (np.asarray(month) <= 2)
    m = np.asarray(month, dtype=np.int64)
    d = np.asarray(day, dtype=np.int64)
    era = np.floor_divide(y, 400)
    yoe = y - era * 400
    mp = (m + 9) % 12
    doy = (153 * mp + 2) // 5 + d - 1
    doe = yoe * 365 + yoe // 4 - yoe // 100 + doy
    days = era * 146097 + doe - 719468
    sec_ns = np.round(np.asarray(sec, dtype=float) * _NS_PER_S).astype(np.int64)
    ns = (days * 86400 + np.asarray(hour, dtype=np.int64) * 3600 + np.asarray(minute, dtype=np.int64) * 60) \
        * _NS_PER_S + sec_ns
    return ns.astype("datetime64[ns]")


EPOCH_RANGE_UTC = (np.datetime64("1960-01-01", "ns"), np.datetime64("2100-01-01", "ns"))
MAX_RADIUS_M = 1.0e10   # far beyond any Earth-centred orbit (the Moon is at 3.8e8 m)


def check_states(labels, r, v, source_file: str, source_line=None, t_tt_s=None, acc=None) -> None:
    """Refuse (``IngestError`` with the record's line) epochs that are NaT or outside
    :data:`EPOCH_RANGE_UTC` (the span of the leap-second/EOP tables; no satellite ephemeris predates it),
    positions that are not finite or farther than :data:`MAX_RADIUS_M`, and infinite velocities (NaN is a
    missing velocity, allowed)."""
    from pipeline.ingest.base import IngestError

    bad = ~np.isfinite(r).all(axis=1) | (np.linalg.norm(np.where(np.isfinite(r), r, 0.0), axis=1) > MAX_RADIUS_M)
    what = "position not finite or farther than 1e10 m"
    bad_v = np.isinf(v).any(axis=1) | (np.abs(np.where(np.isfinite(v), v, 0.0)) > 1e6).any(axis=1)
    if acc is not None:  # NaN = not given; infinite accelerations are refused with the velocities
        bad_v |= np.isinf(np.asarray(acc, dtype=float).reshape(-1, 3)).any(axis=1)
    if labels is not None:
        lab = np.asarray(labels).astype("datetime64[ns]")
        bad_t = np.isnat(lab) | (lab < EPOCH_RANGE_UTC[0]) | (lab >= EPOCH_RANGE_UTC[1])
    else:
        bad_t = ~np.isfinite(np.asarray(t_tt_s, dtype=float)) | (np.asarray(t_tt_s, dtype=float) < -1.2625e9) \
            | (np.asarray(t_tt_s, dtype=float) > 3.1558e9)  # 1960-2100 in TT seconds since J2000.0
    for mask, reason in ((bad_t, "epoch missing or outside 1960-2100"), (bad, what),
                         (bad_v, "velocity (or acceleration) infinite, or velocity above 1e6 m/s")):
        if mask.any():
            k = int(np.flatnonzero(mask)[0])
            line = int(np.asarray(source_line)[k]) if source_line is not None and np.size(source_line) > k else 0
            raise IngestError(source_file, line, f"state record {k + 1}: {reason}",
                              "finite epoch, position and velocity of an Earth-centred orbit")


def ephemeris_table(object_id, labels, time_scale: str, r_m, v_mps, frame: str, *, fmt: str,
                    source_file: str, source_sha256: str, orig_frame: str | None = None,
                    orig_time_scale: str | None = None, orig_center: str = "EARTH", segment_index=0,
                    source_line=None, acc_mps2=None, velocity_derived=False,
                    t_tt_s=None, maneuver_flag=None) -> pa.Table:
    """Rows of the ``ephemeris`` table from states in ``frame`` at labels in ``time_scale``.

    ``labels`` datetime64 read in ``time_scale`` (UTC, TAI, TT, GPS), or pass ``t_tt_s`` directly;
    ``r_m`` (N,3) m, ``v_mps`` (N,3) m/s (NaN allowed: stored as null in GCRF and ITRF); ``frame`` one of
    :data:`ops.frames.FRAMES` or an alias. GCRF and ITRF columns are both filled; when ``frame`` is
    ITRF the ITRF columns are the given numbers. Rows are not sorted here (the service sorts).
    ``maneuver_flag``: (N,) bool from formats that carry one (SP3-c/d 'M'), else the column stays null.

    Every parser's states pass :func:`check_states` here: a non-finite or implausible position or epoch
    raises :class:`~pipeline.ingest.base.IngestError` naming ``source_file`` and the record's line."""
    r = np.asarray(r_m, dtype=float).reshape(-1, 3)
    v = np.asarray(v_mps, dtype=float).reshape(-1, 3)
    n = r.shape[0]
    if t_tt_s is None:
        lab = np.asarray(labels).astype("datetime64[ns]")
        check_states(lab, r, v, source_file, source_line, acc=acc_mps2)
        t = timescales.labels_to_tt_s(lab, time_scale)
    else:
        t = np.asarray(t_tt_s, dtype=float)
        check_states(None, r, v, source_file, source_line, t_tt_s=t, acc=acc_mps2)
    utc = timescales.tt_s_to_utc(t)
    src = frames.canonical_frame(frame)
    v_ok = np.where(np.isfinite(v), v, 0.0)
    if src == "ITRF":
        r_i, v_i = r, v
        r_g, v_g = frames.transform_state(t, r, v_ok, "ITRF", "GCRF") if n else (r, v)
    else:
        r_g, v_g = frames.transform_state(t, r, v_ok, src, "GCRF") if n else (r, v)
        r_i, v_i = frames.transform_state(t, r_g, v_g, "GCRF", "ITRF") if n else (r, v)
    bad_v = ~np.isfinite(v).all(axis=1)
    if bad_v.any():
        v_g = v_g.copy()
        v_g[bad_v] = np.nan
        if src != "ITRF":
            v_i = v_i.copy()
            v_i[bad_v] = np.nan

    def arr(x):  # NaN (a missing velocity) is stored as null
        return pa.array(np.ascontiguousarray(x), type=pa.float64(), from_pandas=True)

    cols = {
        "object_id": pa.array(np.broadcast_to(np.asarray(object_id, dtype=object), (n,)).tolist(), pa.string()),
        "epoch_utc": pa.array(utc.astype("datetime64[ns]"), type=pa.timestamp("ns", tz="UTC")),
        "epoch_tt_s": arr(t),
        "x_m": arr(r_g[:, 0]), "y_m": arr(r_g[:, 1]), "z_m": arr(r_g[:, 2]),
        "vx_mps": arr(v_g[:, 0]), "vy_mps": arr(v_g[:, 1]), "vz_mps": arr(v_g[:, 2]),
        "x_itrf_m": arr(r_i[:, 0]), "y_itrf_m": arr(r_i[:, 1]), "z_itrf_m": arr(r_i[:, 2]),
        "vx_itrf_mps": arr(v_i[:, 0]), "vy_itrf_mps": arr(v_i[:, 1]), "vz_itrf_mps": arr(v_i[:, 2]),
    }
    if acc_mps2 is not None:
        a = np.asarray(acc_mps2, dtype=float).reshape(-1, 3)
        for k, name in enumerate(("ax_orig_mps2", "ay_orig_mps2", "az_orig_mps2")):
            cols[name] = pa.array(a[:, k], type=pa.float64(), from_pandas=True)  # NaN → null
    cols["velocity_derived"] = pa.array(np.broadcast_to(np.asarray(velocity_derived, dtype=bool), (n,)))
    if maneuver_flag is not None:
        cols["maneuver_flag"] = pa.array(np.asarray(maneuver_flag, dtype=bool).reshape(n))
    cols["orig_frame"] = pa.array([orig_frame or frame] * n, pa.string())
    cols["orig_time_scale"] = pa.array([orig_time_scale or time_scale] * n, pa.string())
    cols["orig_center"] = pa.array([orig_center] * n, pa.string())
    cols["format"] = pa.array([fmt] * n, pa.string())
    cols["segment_index"] = pa.array(np.broadcast_to(np.asarray(segment_index, dtype=np.int32), (n,)))
    if source_line is not None:
        cols["source_line"] = pa.array(np.asarray(source_line, dtype=np.int64))
    cols["source_file"] = pa.array([source_file] * n, pa.string())
    cols["source_sha256"] = pa.array([source_sha256] * n, pa.string())
    return pa.table(cols)


def _col(t: pa.Table, name: str) -> np.ndarray:
    return t.column(name).to_numpy(zero_copy_only=False).astype(float)


def arrays_from_table(t: pa.Table, object_id: str | None = None) -> EphemerisArrays:
    """``ephemeris`` rows of one object → :class:`EphemerisArrays` (sorted by ``epoch_tt_s``)."""
    ids = sorted(set(t.column("object_id").to_pylist())) if t.num_rows else []
    if object_id is None:
        if len(ids) != 1:
            raise ValueError(f"expected one object, found {len(ids)}: {', '.join(ids) or 'none'}")
        object_id = ids[0]
    tt = _col(t, "epoch_tt_s")
    order = np.argsort(tt, kind="stable")
    r = np.column_stack([_col(t, c) for c in ("x_m", "y_m", "z_m")])[order]
    v = np.column_stack([_col(t, c) for c in ("vx_mps", "vy_mps", "vz_mps")])[order]
    ri = np.column_stack([_col(t, c) for c in ("x_itrf_m", "y_itrf_m", "z_itrf_m")])[order]
    vi = np.column_stack([_col(t, c) for c in ("vx_itrf_mps", "vy_itrf_mps", "vz_itrf_mps")])[order]
    src = {}
    for c in ("source_file", "source_sha256", "format", "orig_frame", "orig_time_scale"):
        if c in t.column_names:
            src[c] = sorted({x for x in t.column(c).to_pylist() if x is not None})
    man = None
    if "maneuver_flag" in t.column_names:
        man = t.column("maneuver_flag").fill_null(False).to_numpy(zero_copy_only=False).astype(bool)[order]
    return EphemerisArrays(object_id, tt[order], r, v, ri, vi, src, man)


@dataclass
class PredictedStates:
    """The day's ``predicted_ephemeris`` of one satellite, time-sorted: GCRF arrays at the product step
    (``prediction.step_s``, restored by Hermite interpolation of the stored rows, read-only) and the
    stored rows themselves (``table``, every ``prediction.store_step_s``)."""

    t_tt_s: np.ndarray
    r_gcrf_m: np.ndarray
    v_gcrf_mps: np.ndarray
    table: pa.Table


_PREDICTED_MEMO: dict = {}   # (files' identities, satellite) -> PredictedStates; the last few only


def states_on_grid(t_tab, r_tab, v_tab, t_grid):
    """GCRF states at the grid epochs (TT s): the tabulated rows when every grid epoch is tabulated (to
    1 µs — the day's 1 s grid inside a 2-day 1 s prediction), else 6-point Hermite interpolation
    (ops.interpolation)."""
    t_tab, t_grid = np.asarray(t_tab, float), np.asarray(t_grid, float)
    if t_tab.size and t_grid.size:
        k = np.minimum(np.searchsorted(t_tab, t_grid - 1e-6), t_tab.size - 1)
        if np.all(np.abs(t_tab[k] - t_grid) <= 1e-6):
            return r_tab[k], v_tab[k]
    from ops.interpolation import hermite

    return hermite(t_tab, r_tab, v_tab, t_grid, 6)


def _restore_grid(tt: np.ndarray, r: np.ndarray, v: np.ndarray, step_s: float):
    """The product grid ``tt[0] + i·step_s`` (i = 0 .. N−1, N from the stored span; the same floats as
    the prediction stage's ``d0 + arange(0, span, step)``) by 6-point Hermite interpolation
    (``ops.interpolation.hermite``) of the stored GCRF states; the stored epochs keep their stored
    values exactly. Returns None when the stored epochs are not on that grid (then the rows are used as
    they are)."""
    from ops.interpolation import hermite

    n = int(round((tt[-1] - tt[0]) / step_s)) + 1
    if n <= tt.size or tt.size < 6:
        return None
    t_full = tt[0] + np.arange(0.0, n * step_s - 1e-9 * step_s, step_s)
    at = np.searchsorted(t_full, tt)
    if t_full.size != n or np.any(at >= n) or not np.array_equal(t_full[np.minimum(at, n - 1)], tt):
        return None
    rq, vq = hermite(tt, r, v, t_full, n_points=6)
    rq[at], vq[at] = r, v
    return t_full, rq, vq


def read_predicted(warehouse, date: str, satellite: str) -> PredictedStates | None:
    """``predicted_ephemeris`` of ``date`` for ``satellite`` (None when there is none) — the one reader
    the roll, attitude, maneuver and report stages share. States at the product step (``interp_step_s``
    of the rows; see :func:`_restore_grid`); memoized per process while the partition's files are
    unchanged (size, mtime, inode), since five stages of a batch read the same day."""
    files = list(warehouse.files("predicted_ephemeris", [date]))
    ident = []
    for f in files:
        st = f.stat()
        ident.append((str(f), st.st_size, st.st_mtime_ns, st.st_ino))
    key = (str(warehouse.root), date, satellite, tuple(ident))
    hit = _PREDICTED_MEMO.get(key)
    if hit is not None:
        return hit
    t = warehouse.read("predicted_ephemeris", [date])
    if "object_id" in t.column_names:
        t = t.filter(pa.array(np.asarray(t.column("object_id").to_pylist(), dtype=object) == satellite))
    if t.num_rows == 0:
        return None
    tt = t.column("epoch_tt_s").to_numpy()
    o = np.argsort(tt, kind="stable")
    t = t.take(pa.array(o))
    tt = tt[o]
    r = np.stack([t.column(c).to_numpy() for c in ("x_m", "y_m", "z_m")], axis=1)
    v = np.stack([t.column(c).to_numpy() for c in ("vx_mps", "vy_mps", "vz_mps")], axis=1)
    step = t.column("interp_step_s")[0].as_py() if "interp_step_s" in t.column_names else None
    if step:
        full = _restore_grid(tt, r, v, float(step))
        if full is not None:
            tt, r, v = full
    for a in (tt, r, v):
        a.flags.writeable = False
    out = PredictedStates(tt, r, v, t)
    if len(_PREDICTED_MEMO) >= 4:
        _PREDICTED_MEMO.pop(next(iter(_PREDICTED_MEMO)))
    _PREDICTED_MEMO[key] = out
    return out
