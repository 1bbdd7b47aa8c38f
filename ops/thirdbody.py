"""Sun and Moon geocentric positions (GCRF) and point-mass third-body accelerations.

- Sun: ERFA ``epv00`` (Earth heliocentric/barycentric position, VSOP2000-based fit, ICRS/BCRS axes);
  the geocentric geometric Sun is minus the heliocentric Earth. Stated accuracy of epv00: a few km in
  the Earth's heliocentric position over 1900-2100 (SOFA documentation), ~0.01 arcsec.
- Moon: ERFA ``moon98`` (Meeus 1998 ch. 47, the simplified ELP-2000/82, rotated to GCRS): stated
  accuracy ~10 arcsec in longitude, ~4 arcsec latitude, ~a few km in distance (SOFA documentation),
  i.e. a relative error ~3e-5, which changes a LEO's lunar tidal acceleration (~1e-6 m/s²) by ~3e-11 m/s².
- Epochs are TT seconds since J2000.0; ERFA takes TDB, taken equal to TT here (|TDB-TT| < 2 ms, < 2 m of
  lunar motion).
- :class:`BodyGrid` tabulates both on a regular grid (default 1800 s) and interpolates with 8-point
  Lagrange (error < 1 mm for the Moon at 1800 s), for the propagator.
- Third-body acceleration (Montenbruck & Gill 2000, eq. 3.37), indirect term included:
  ``a = GM_b ( (s - r)/|s - r|³ - s/|s|³ )``.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import erfa
import numpy as np

AU_M = 149597870700.0
GM_SUN_M3PS2 = 1.32712440041e20      # DE440 (Park et al. 2021), TDB-compatible
GM_MOON_M3PS2 = 4.9028000661637961e12  # DE440 (GM_Earth/EMRAT relation), Park et al. 2021
GM = {"sun": GM_SUN_M3PS2, "moon": GM_MOON_M3PS2}


def _jd(t_tt_s):
    t = np.atleast_1d(np.asarray(t_tt_s, dtype=float))
    return np.full_like(t, 2451545.0), t / 86400.0


def sun_position_gcrf_m(t_tt_s) -> np.ndarray:
    """Geometric geocentric Sun position [m], GCRF axes, (N,3). ERFA epv00."""
    d1, d2 = _jd(t_tt_s)
    pvh, _pvb = erfa.epv00(d1, d2)
    return -np.asarray(pvh["p"]) * AU_M


def moon_position_gcrf_m(t_tt_s) -> np.ndarray:
    """Geometric geocentric Moon position [m], GCRF, (N,3). ERFA moon98."""
    d1, d2 = _jd(t_tt_s)
    pv = erfa.moon98(d1, d2)
    return np.asarray(pv["p"]) * AU_M


def body_position_gcrf_m(body: str, t_tt_s) -> np.ndarray:
    if body == "sun":
        return sun_position_gcrf_m(t_tt_s)
    if body == "moon":
        return moon_position_gcrf_m(t_tt_s)
    raise ValueError(f"unknown third body {body!r}; valid: sun, moon")


def third_body_accel(r_m, s_m, gm_m3ps2: float) -> np.ndarray:
    """Point-mass perturbation (M&G eq. 3.37) at satellite positions r (N,3) [m] from a body at s (N,3)."""
    r = np.atleast_2d(r_m)
    s = np.atleast_2d(s_m)
    d = s - r
    dn = np.linalg.norm(d, axis=1)[:, None]
    sn = np.linalg.norm(s, axis=1)[:, None]
    return gm_m3ps2 * (d / dn ** 3 - s / sn ** 3)


def lagrange_weights(grid_t0: float, step: float, n_pts: int, t: float, order: int = 8):
    """Start index and weights of ``order``-point Lagrange interpolation on a regular grid."""
    u = (t - grid_t0) / step
    i0 = int(np.floor(u)) - order // 2 + 1
    i0 = min(max(i0, 0), n_pts - order)
    x = u - i0
    w = np.ones(order)
    for j in range(order):
        for k in range(order):
            if k != j:
                w[j] *= (x - k) / (j - k)
    return i0, w


@functools.lru_cache(maxsize=16)
def _tabulate(t0_tt_s: float, n: int, step_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Sun and Moon GCRF positions at ``t0 + k·step`` (k < n): the nodes are multiples of the step, so
    propagations over the same span share one table (cached; callers do not write into it)."""
    t = t0_tt_s + step_s * np.arange(n)
    return sun_position_gcrf_m(t), moon_position_gcrf_m(t)


@dataclass
class BodyGrid:
    """Sun and Moon GCRF positions tabulated on a regular TT grid covering [t_start, t_end] with margin."""

    t0_tt_s: float
    step_s: float
    sun_m: np.ndarray   # (K,3)
    moon_m: np.ndarray  # (K,3)

    @classmethod
    def build(cls, t_start_tt_s: float, t_end_tt_s: float, step_s: float = 1800.0) -> "BodyGrid":
        lo, hi = min(t_start_tt_s, t_end_tt_s), max(t_start_tt_s, t_end_tt_s)
        t0 = np.floor(lo / step_s) * step_s - 5 * step_s
        n = int(np.ceil((hi - t0) / step_s)) + 6
        sun, moon = _tabulate(float(t0), n, float(step_s))
        return cls(float(t0), float(step_s), sun, moon)

    def at(self, t_tt_s) -> tuple[np.ndarray, np.ndarray]:
        t = np.atleast_1d(np.asarray(t_tt_s, dtype=float))
        sun = np.empty((len(t), 3))
        moon = np.empty((len(t), 3))
        for k, tk in enumerate(t):
            i0, w = lagrange_weights(self.t0_tt_s, self.step_s, len(self.sun_m), float(tk))
            sun[k] = w @ self.sun_m[i0:i0 + 8]
            moon[k] = w @ self.moon_m[i0:i0 + 8]
        return sun, moon
