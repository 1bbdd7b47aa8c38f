"""The memo's on-board study: the roll from a *sparse* stored reference track (seed 002, "Roll Profile
Calculation in the On-board Environment": Interpolation Problem, FORTRAN Implementation, Double
Interpolation with Geodetic Latitude, Double Interpolation with Argument of Latitude, Linear-Fit across
Crossover region).

The reference track is stored every ``spacing`` seconds (10 s, 60 s, ...). Methods (all return the roll
β in arcsec per epoch, DESIGN.md sign, via the memo's steps 5-7 on the interpolated g*):

- ``time`` — time-based interpolation: the sparse track is interpolated in its time tags (cubic
  Lagrange through the 4 nearest points, each coordinate) back to 1 s, then the dense algorithm
  (``ops.roll``) runs on it. Needs time tags aligned with the epochs (the reference pass time).
- ``pointer`` — the memo's single interpolation: the pointers p_i = (g_i − ρ)·V̂_h of the 4 sparse
  points around the bracket are the independent variable; each coordinate of g is interpolated (cubic
  Lagrange in p) to p = 0. Lagrange reproduces linear functions, so g* lies exactly in the roll plane.
- ``geodetic_latitude`` — double interpolation: first the 4 sparse points are interpolated with geodetic
  latitude as the independent variable to the current sub-satellite latitude, giving a track point near
  the roll plane; it joins the set and the pointer interpolation uses the 4 points of smallest |p|.
  Ill-conditioned where latitude is stationary (the memo's "discontinuities at extreme latitudes").
- ``argument_of_latitude`` — the same with the argument of latitude (reference orbit's u stored with each
  sparse point; the current orbit's u at the epoch) as the first independent variable.
- ``linear_crossover`` — the ``pointer`` profile with the memo's linear fit across each crossover: from
  where |β| falls below ``crossover_arcsec`` (50) to the zero (time found by linear interpolation of the
  sign change) and on to where |β| is back above it, β is replaced by straight lines through zero.

``onboard_study`` compares each method with the dense (1 Hz track) truth and returns the table of
maximum and RMS errors.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ops.geodesy import ecef_to_geodetic
from ops.roll import ARCSEC_PER_RAD, RollGeometry, roll_geometry, roll_profile, roll_to_target

METHODS = ("time", "pointer", "geodetic_latitude", "argument_of_latitude", "linear_crossover")


@dataclass(frozen=True)
class MethodResult:
    method: str
    spacing_s: float
    max_error_arcsec: float
    rms_error_arcsec: float
    max_error_crossover_arcsec: float   # within ±60 s of a crossover
    n_epochs: int


def _lagrange_weights(x_nodes: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(N, m) Lagrange basis weights of m nodes per row at x (N,)."""
    n, m = x_nodes.shape
    w = np.ones((n, m))
    for a in range(m):
        for b in range(m):
            if a != b:
                w[:, a] *= (x - x_nodes[:, b]) / (x_nodes[:, a] - x_nodes[:, b])
    return w


def _window(j: np.ndarray, m: int, size: int = 4) -> np.ndarray:
    lo = np.clip(j - (size // 2 - 1), 0, m - size)
    return lo[:, None] + np.arange(size)[None, :]


def _pointers(geo: RollGeometry, pts: np.ndarray) -> np.ndarray:
    """p = (g − ρ)·X_o for points (N, m, 3)."""
    return np.einsum("nmk,nk->nm", pts - geo.rho_m[:, None, :], geo.x_o)


def _interp_to_zero_pointer(geo, pts):
    p = _pointers(geo, pts)
    w = _lagrange_weights(p, np.zeros(p.shape[0]))
    return np.einsum("nm,nmk->nk", w, pts)


def _beta(geo, target):
    return roll_to_target(geo.rho_m, geo.n, geo.y_o, target) * ARCSEC_PER_RAD


def roll_time_interp(sparse_t, sparse_xyz, dense_t):
    """``time`` method, first step: the sparse track by cubic Lagrange in time at ``dense_t``."""
    j = np.clip(np.searchsorted(sparse_t, dense_t) - 1, 0, sparse_t.size - 2)
    win = _window(j, sparse_t.size)
    w = _lagrange_weights(sparse_t[win], dense_t)
    return np.einsum("nm,nmk->nk", w, sparse_xyz[win])


def _bracket(t_tt_s, geo, sparse_xyz):
    """Index j of the sparse point just behind the roll plane (moving window of ops.roll)."""
    rp = roll_profile(t_tt_s, None, None, sparse_xyz, geometry=geo, roll_limit_deg=90.0)
    idx = rp.track_index
    ok = np.isfinite(idx)
    return np.where(ok, np.floor(np.where(ok, idx, 0)).astype(np.int64), -1)


def onboard_rolls(t_tt_s, geo: RollGeometry, sparse_t, sparse_xyz, sparse_u_rad, cur_u_rad,
                  crossover_arcsec: float = 50.0) -> dict[str, np.ndarray]:
    """Roll (arcsec) per method (see module docstring) at the epochs of ``geo``; NaN where the bracket
    is not found."""
    m = sparse_xyz.shape[0]
    out = {}
    # time: densify at the epochs themselves, then the dense algorithm
    dense = roll_time_interp(sparse_t, sparse_xyz, np.asarray(t_tt_s, float))
    out["time"] = roll_profile(t_tt_s, None, None, dense, geometry=geo).roll_arcsec
    j = _bracket(t_tt_s, geo, sparse_xyz)
    ok = j >= 0
    win = _window(np.where(ok, j, 0), m)
    pts = sparse_xyz[win]
    beta = _beta(geo, _interp_to_zero_pointer(geo, pts))
    out["pointer"] = np.where(ok, beta, np.nan)
    lat_sp = np.rad2deg(ecef_to_geodetic(sparse_xyz)[0])
    lat_cur = np.rad2deg(ecef_to_geodetic(geo.rho_m)[0])
    u_sp = np.asarray(sparse_u_rad, float)
    for name, xs, xq in (("geodetic_latitude", lat_sp, lat_cur), ("argument_of_latitude", u_sp, cur_u_rad)):
        w1 = _lagrange_weights(xs[win], np.asarray(xq, float))
        g_a = np.einsum("nm,nmk->nk", w1, pts)                       # first interpolation
        cand = np.concatenate([pts, g_a[:, None, :]], axis=1)        # (N, 5, 3)
        p = _pointers(geo, cand)
        keep = np.argsort(np.abs(p), axis=1)[:, :4]                  # the 4 points nearest the roll plane
        sel = np.take_along_axis(cand, keep[:, :, None], axis=1)
        beta = _beta(geo, _interp_to_zero_pointer(geo, sel))
        out[name] = np.where(ok, beta, np.nan)
    out["linear_crossover"] = linear_across_crossovers(np.asarray(t_tt_s, float), out["pointer"],
                                                       crossover_arcsec)
    return out


def linear_across_crossovers(t, beta, threshold_arcsec: float = 50.0) -> np.ndarray:
    """The memo's linear fit across crossovers (module docstring) applied to a roll time series."""
    b = np.array(beta, float)
    s = np.sign(b)
    zc = np.flatnonzero(np.isfinite(b[:-1]) & np.isfinite(b[1:]) & (s[:-1] * s[1:] < 0))
    for z in zc:
        tz = t[z] - b[z] * (t[z + 1] - t[z]) / (b[z + 1] - b[z])        # zero time
        a = z
        while a > 0 and np.isfinite(b[a - 1]) and abs(beta[a]) < threshold_arcsec:
            a -= 1
        c = z + 1
        while c < b.size - 1 and np.isfinite(b[c + 1]) and abs(beta[c]) < threshold_arcsec:
            c += 1
        left = slice(a + 1, z + 1)
        right = slice(z + 1, c)
        b[left] = beta[a] * (tz - t[left]) / (tz - t[a])
        b[right] = beta[c] * (t[right] - tz) / (t[c] - tz)
    return b


def onboard_study(t_tt_s, r_gcrf_m, v_gcrf_mps, track_t_tt_s, track_itrf_m, track_u_rad, cur_u_rad,
                  spacings_s=(10.0, 60.0), gcrf_to_itrf=None, crossover_arcsec: float = 50.0):
    """Errors of every method against the dense truth for each sparse spacing. The dense track is
    ``track_itrf_m`` at ``track_t_tt_s`` (1 s); the sparse one keeps every ``spacing``-th second of it.
    Returns (truth roll arcsec, {spacing: {method: roll}}, [MethodResult ...])."""
    t = np.asarray(t_tt_s, float)
    geo = roll_geometry(t, r_gcrf_m, v_gcrf_mps, gcrf_to_itrf)
    truth = roll_profile(t, None, None, track_itrf_m, geometry=geo).roll_arcsec
    zc = np.flatnonzero(np.sign(truth[1:]) * np.sign(truth[:-1]) < 0)
    near = np.zeros(t.size, bool)
    for z in zc:
        near[max(z - 60, 0):z + 61] = True
    tt = np.asarray(track_t_tt_s, float)
    step = float(np.median(np.diff(tt)))
    rolls, table = {}, []
    for sp in spacings_s:
        k = max(1, int(round(sp / step)))
        sl = slice(0, None, k)
        res = onboard_rolls(t, geo, tt[sl], np.asarray(track_itrf_m)[sl], np.asarray(track_u_rad)[sl],
                            np.asarray(cur_u_rad), crossover_arcsec)
        rolls[sp] = res
        for name in METHODS:
            d = res[name] - truth
            ok = np.isfinite(d)
            # the study's span: where every method has a value (the sparse ends are excluded)
            table.append(MethodResult(name, float(sp), float(np.max(np.abs(d[ok]))) if ok.any() else np.nan,
                                      float(np.sqrt(np.mean(d[ok] ** 2))) if ok.any() else np.nan,
                                      float(np.max(np.abs(d[ok & near]))) if (ok & near).any() else np.nan,
                                      int(ok.sum())))
    return truth, rolls, table
