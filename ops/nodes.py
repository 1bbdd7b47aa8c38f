"""Equator crossings (ascending/descending nodes of the Earth-fixed equator) and ground-track error.

Input: a tabulated ephemeris in GCRF (TT seconds since J2000.0, metres, m/s). The state is interpolated
in GCRF (smooth, inertial) with :mod:`ops.interpolation` (Hermite with velocities, or Lagrange of order
8-10 on positions) and each node is the root of ``z_ITRF(t) = 0`` (ITRF equatorial plane, IAU 2006/2000A
with IERS EOP via :func:`ops.frames.transform_state`), found by safeguarded Newton iteration
(``dz/dt`` = ITRF velocity z) inside the bracketing sample interval, to ``tol_s`` (default 1 µs).

At each node: ITRF longitude in [-180, 180) east positive and geodetic height above WGS84
(:func:`ops.geodesy.ecef_to_geodetic`), and a revolution number: rev 0 begins at the first ascending
node of the data unless ``first_rev`` says otherwise; a descending node carries the number of the
ascending node before it (nodes before the first ascending node get ``first_rev - 1``).

Ground-track error (TMLA, seed 000, section 3): DLONG is the westward shift of the ascending node per
revolution (Lee et al. eq. 1, S = P_n (ω_e − Ω̇), positive), so the fixed longitude grid of control
mode 2 is ``lon_k = lon_ref − k·DLONG`` (east positive; the paper "adds" DLONG to west-measured
longitudes), the absolute error is ``wrap(lon − lon_k)`` and the relative error of control mode 1 is
``wrap(lon_k − (lon_{k−1} − DLONG))`` between successive ascending nodes. Errors are east positive in
degrees and in metres along the WGS84 equator (DESIGN.md conventions).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ops import frames, geodesy
from ops.interpolation import interpolate_states


@dataclass
class NodeCrossings:
    """Node crossings, one entry per node, time ordered."""
    t_tt_s: np.ndarray          # (K,) TT seconds since J2000.0
    ascending: np.ndarray       # (K,) bool
    lon_deg: np.ndarray         # (K,) ITRF longitude, [-180, 180), east positive
    alt_m: np.ndarray           # (K,) geodetic height above WGS84
    rev: np.ndarray             # (K,) int64 revolution number
    r_gcrf_m: np.ndarray        # (K, 3)
    v_gcrf_mps: np.ndarray      # (K, 3)
    v_itrf_mps: np.ndarray      # (K, 3)
    iterations: int = 0         # Newton iterations used
    residual_s: float = 0.0     # largest last correction |Δt|

    @property
    def direction(self) -> np.ndarray:
        return np.where(self.ascending, "ascending", "descending")

    def __len__(self) -> int:
        return int(self.t_tt_s.size)


def _z_itrf(t, r_g, v_g, eop=None):
    r_i, v_i = frames.transform_state(t, r_g, v_g, "GCRF", "ITRF", eop)
    return r_i, v_i


def find_nodes(t_tt_s, r_gcrf_m, v_gcrf_mps=None, *, method: str = "hermite", n_points: int | None = None,
               tol_s: float = 1e-6, max_iterations: int = 30, first_rev: int = 0,
               eop=None) -> NodeCrossings:
    """Every ascending and descending crossing of the ITRF equator in a GCRF ephemeris.

    t_tt_s (N,) strictly increasing TT s; r_gcrf_m (N, 3) m; v_gcrf_mps (N, 3) m/s (needed for Hermite,
    and used for the sign test when given). Crossings closer to an end of the table than the
    interpolation window reaches are still found (the window is clipped, not extrapolated).
    """
    t = np.asarray(t_tt_s, dtype=float)
    r = np.asarray(r_gcrf_m, dtype=float)
    v = None if v_gcrf_mps is None else np.asarray(v_gcrf_mps, dtype=float)
    if method == "hermite" and v is None:
        raise ValueError("Hermite node search needs velocities; pass method='lagrange' for positions only")
    z = frames.transform_position(t, r, "GCRF", "ITRF", eop)[:, 2]
    s = np.sign(z)
    # an exact zero at a sample: treat as belonging to the interval that starts there
    s[s == 0] = 1.0
    k = np.nonzero(s[:-1] != s[1:])[0]
    if k.size == 0:
        empty = np.zeros(0)
        return NodeCrossings(empty, np.zeros(0, bool), empty, empty, np.zeros(0, np.int64),
                             np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))
    lo, hi = t[k].copy(), t[k + 1].copy()
    z_lo = z[k]
    ascending = z[k + 1] > z[k]
    # initial guess: linear interpolation of z
    tc = lo + (hi - lo) * (z_lo / (z_lo - z[k + 1]))
    it = 0
    dt = np.full(tc.shape, np.inf)
    for it in range(1, max_iterations + 1):
        rq, vq = interpolate_states(t, r, v, tc, method, n_points)
        ri, vi = _z_itrf(tc, rq, vq, eop)
        f = ri[:, 2]
        # keep the bracket: sign of f relative to the sign at lo
        below = np.sign(f) == np.sign(z_lo)
        lo = np.where(below, tc, lo)
        hi = np.where(below, hi, tc)
        step = -f / vi[:, 2]
        tn = tc + step
        small = np.abs(step) < tol_s          # converged (possibly below the float resolution of t)
        bad = ~small & (~np.isfinite(tn) | (tn <= lo) | (tn >= hi))
        tn = np.where(bad, 0.5 * (lo + hi), tn)
        dt = np.where(small, np.abs(step), np.abs(tn - tc))
        tc = tn
        if np.all(dt < tol_s):
            break
    else:
        raise ArithmeticError(f"node search did not converge to {tol_s} s in {max_iterations} iterations "
                              f"(worst correction {dt.max():.3g} s)")
    rq, vq = interpolate_states(t, r, v, tc, method, n_points)
    ri, vi = _z_itrf(tc, rq, vq, eop)
    lat, lon, h = geodesy.ecef_to_geodetic(ri)
    rev = np.cumsum(ascending).astype(np.int64) - 1 + int(first_rev)
    return NodeCrossings(t_tt_s=tc, ascending=ascending, lon_deg=geodesy.wrap_lon_deg(np.degrees(lon)),
                         alt_m=np.asarray(h, float), rev=rev, r_gcrf_m=rq, v_gcrf_mps=vq, v_itrf_mps=vi,
                         iterations=it, residual_s=float(dt.max()))


def rev_from_reference(t_tt_s, reference_tt_s: float, nodal_period_s: float) -> np.ndarray:
    """Revolution number of ascending nodes counted from a reference ascending node epoch:
    ``round((t − t_ref) / P_n)`` (needs P_n right to better than P_n / (2·revs))."""
    return np.rint((np.asarray(t_tt_s, float) - reference_tt_s) / nodal_period_s).astype(np.int64)


@dataclass
class GroundTrackError:
    rev: np.ndarray                 # (K,) revolution number since the grid reference
    grid_lon_deg: np.ndarray        # (K,) fixed-grid longitude lon_ref − rev·DLONG, wrapped
    error_deg: np.ndarray           # (K,) absolute (mode 2), east positive
    error_m: np.ndarray             # (K,) along the WGS84 equator, east positive
    rel_error_deg: np.ndarray       # (K,) relative (mode 1); NaN where the previous rev is missing
    rel_error_m: np.ndarray


@dataclass
class LinearGrid:
    """The fixed grid ``lon_k = lon_ref − k·DLONG`` (TMLA control mode 2 with an analytic grid): rev 0 at
    ``t_ref_tt_s`` / ``lon_ref_deg``, revolutions counted with the nominal nodal period. The same
    interface as :class:`ops.rgt.ReferenceGrid` (``rev_of``, ``lon_of_rev``, ``dlong_deg``,
    ``nodal_period_s``); missions with an RGT set use that one."""

    t_ref_tt_s: float
    lon_ref_deg: float
    dlong_deg: float
    nodal_period_s: float

    def rev_of(self, t_tt_s) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t_tt_s, float))
        return np.floor((t - self.t_ref_tt_s) / self.nodal_period_s + 0.25).astype(np.int64)

    def lon_of_rev(self, rev) -> np.ndarray:
        return geodesy.wrap_lon_deg(self.lon_ref_deg - np.asarray(rev, np.int64) * float(self.dlong_deg))


def ground_track_error(lon_asc_deg, rev, lon_ref_deg, dlong_deg: float | None = None) -> GroundTrackError:
    """Ground-track error at ascending nodes (TMLA control modes 2 and 1, seed 000 section 3).

    lon_asc_deg (K,) ITRF longitudes of ascending nodes; rev (K,) their revolution numbers on the grid.
    The grid is either a grid object (``lon_of_rev(rev)``: :class:`LinearGrid`, or the RGT set's
    :class:`ops.rgt.ReferenceGrid`, whose grid longitudes are the RGTs' own node longitudes) passed as
    ``lon_ref_deg``, or ``lon_ref_deg``/``dlong_deg`` of the linear grid lon_ref − rev·DLONG.
    Absolute error = wrap(lon − grid_k); relative error between successive revolutions =
    wrap((lon_k − lon_{k−1}) − (grid_k − grid_{k−1})). Metres along the WGS84 equator, east positive.
    """
    lon = np.asarray(lon_asc_deg, float)
    rv = np.asarray(rev, np.int64)
    g = lon_ref_deg if hasattr(lon_ref_deg, "lon_of_rev") else LinearGrid(0.0, float(lon_ref_deg),
                                                                            float(dlong_deg), 1.0)
    grid = np.asarray(g.lon_of_rev(rv), float).reshape(lon.shape)
    err = geodesy.wrap_lon_deg(lon - grid)
    rel = np.full(lon.shape, np.nan)
    if lon.size > 1:
        consecutive = np.diff(rv) == 1
        d = geodesy.wrap_lon_deg((lon[1:] - lon[:-1]) - (grid[1:] - grid[:-1]))
        rel[1:] = np.where(consecutive, d, np.nan)
    return GroundTrackError(rev=rv, grid_lon_deg=grid, error_deg=err, error_m=geodesy.equatorial_arc_m(err),
                            rel_error_deg=rel, rel_error_m=geodesy.equatorial_arc_m(rel))
