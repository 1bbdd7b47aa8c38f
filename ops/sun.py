"""The Sun as seen from the Earth's centre, and the Sun beta angle of an orbit.

- Position: the **geometric** geocentric Sun, ``r_sun = -(heliocentric Earth position)`` from ERFA
  ``epv00`` (SOFA; Bretagnon & Francou VSOP2000-based series fitted to DE405), BCRS axes, which are the
  GCRF axes to well under a milliarcsecond (the GCRS is a kinematically non-rotating frame aligned to the
  ICRS). No light time, no aberration. Time argument TDB is taken as TT (|TDB − TT| < 1.7 ms, which moves
  the Sun by < 0.05 km). Measured against Orekit's Sun with JPL DE440 in ``tests/test_sun.py``.
- Many epochs: ``epv00`` is evaluated exactly on a grid (``GRID_STEP_S``, 600 s) and interpolated with a
  cubic Hermite through the grid positions and ERFA's velocities; the interpolation error is under
  1 m (the Earth's orbital acceleration over 10 min bends the path by ~2 km; cubic Hermite leaves
  < 1e-6 of it). Epochs sparser than the grid (fewer epochs than grid points over their span, e.g.
  97 over 8 years: a 420 000-point grid, 14 s) are evaluated exactly, each once.
- Beta angle (DESIGN.md "Sun beta angle"): ``β′ = asin(ĥ · ŝ)``, ``h = r × v`` in GCRF, ``ŝ`` the unit
  geometric geocentric Sun direction; positive when the Sun is on the orbit-normal side.

Units: metres, seconds, radians unless a name says ``_deg``. Epochs are TT seconds since J2000.0.
"""
from __future__ import annotations

import erfa
import numpy as np

from ops import timescales as ts

AU_M = 149597870700.0          # IAU 2012 Resolution B2 (exact)
GRID_STEP_S = 600.0
_DIRECT_MAX = 64


def _epv00_sun(t_tt_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact ERFA epv00 geocentric Sun position (m) and velocity (m/s), (N,3), GCRF axes."""
    d1, d2 = ts.jd_tt_two_part(t_tt_s)
    pvh, _pvb = erfa.epv00(d1, d2)
    r = -np.asarray(pvh["p"]) * AU_M
    v = -np.asarray(pvh["v"]) * (AU_M / ts.SECONDS_PER_DAY)
    return r.reshape(-1, 3), v.reshape(-1, 3)


def sun_position_gcrf(t_tt_s) -> np.ndarray:
    """Geometric geocentric Sun position (N,3) in metres, GCRF axes, at TT epochs (s since J2000.0).

    ERFA ``epv00`` (see module doc); many epochs go through an exact 600 s grid and cubic Hermite
    interpolation (error < 1 m)."""
    t = np.atleast_1d(np.asarray(t_tt_s, dtype=float))
    if t.size <= _DIRECT_MAX:
        return _epv00_sun(t)[0]
    t0 = np.floor(t.min() / GRID_STEP_S) * GRID_STEP_S
    t1 = np.ceil(t.max() / GRID_STEP_S) * GRID_STEP_S
    if (t1 - t0) / GRID_STEP_S + 1 >= t.size:       # the grid would cost more epv00 calls than the epochs
        return _epv00_sun(t)[0]
    grid = np.arange(t0, t1 + 0.5 * GRID_STEP_S, GRID_STEP_S)
    if grid.size < 2:
        grid = np.array([t0, t0 + GRID_STEP_S])
    rg, vg = _epv00_sun(grid)
    k = np.clip(((t - grid[0]) // GRID_STEP_S).astype(np.int64), 0, grid.size - 2)
    h = GRID_STEP_S
    s = ((t - grid[k]) / h)[:, None]
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * rg[k] + h10 * h * vg[k] + h01 * rg[k + 1] + h11 * h * vg[k + 1]


def sun_direction_gcrf(t_tt_s) -> np.ndarray:
    """Unit geometric geocentric Sun direction ŝ (N,3), GCRF."""
    r = sun_position_gcrf(t_tt_s)
    return r / np.linalg.norm(r, axis=1, keepdims=True)


def beta_prime_rad(t_tt_s, r_gcrf_m, v_gcrf_mps, sun_dir_gcrf: np.ndarray | None = None) -> np.ndarray:
    """Sun beta angle β′ = asin(ĥ·ŝ) (rad), h = r × v (GCRF), at N epochs (DESIGN.md "Sun beta angle").

    ``r_gcrf_m`` (N,3) m, ``v_gcrf_mps`` (N,3) m/s; ``sun_dir_gcrf`` may pass a precomputed ŝ."""
    r = np.atleast_2d(np.asarray(r_gcrf_m, dtype=float))
    v = np.atleast_2d(np.asarray(v_gcrf_mps, dtype=float))
    h = np.cross(r, v)
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    s = sun_direction_gcrf(t_tt_s) if sun_dir_gcrf is None else sun_dir_gcrf
    return np.arcsin(np.clip(np.einsum("ij,ij->i", h, s), -1.0, 1.0))


def beta_prime_deg(t_tt_s, r_gcrf_m, v_gcrf_mps) -> np.ndarray:
    """β′ in degrees (see :func:`beta_prime_rad`)."""
    return np.rad2deg(beta_prime_rad(t_tt_s, r_gcrf_m, v_gcrf_mps))
