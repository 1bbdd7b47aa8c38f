"""Reference frames: GCRF, EME2000, ITRF, TEME, with IAU 2006/2000A (ERFA = SOFA) and IERS EOP.

- GCRF ↔ ITRF: the CIO-based transformation of IERS Conventions 2010 ch. 5,
  ``r_ITRF = W(x_p, y_p, s') · R3(ERA) · Q(X+dX, Y+dY, s) · r_GCRF`` (ERFA ``xys06a``, ``c2ixys``, ``era00``,
  ``sp00``, ``pom00``); velocities carry the Earth-rotation term ``-ω × r`` with ω from LOD and the
  precession-nutation rate ``dQ/dt · r`` (central difference of Q over ±60 s; ~0.05 mm/s at LEO).
  X, Y, s are evaluated exactly on an hourly grid and interpolated (4-point Lagrange, error ≪ 1 µas)
  when many epochs are asked for; EOP come from :mod:`ops.eop`, with the IERS 2010 sub-daily variations
  (ocean tides on the pole and UT1, ch. 8 Tables 8.2a/b and 8.3a/b; libration on the pole, ch. 5
  Table 5.1a) added to the daily values (``ops.eop.subdaily_eop``).
- GCRF ↔ EME2000: the constant IAU 2000 frame-bias matrix (ERFA ``bp00`` at J2000, the bias part).
- TEME ↔ ITRF: the SGP4 convention (Vallado et al. 2006, AIAA 2006-6753, eq. C-3): PEF = R3(GMST82)·TEME,
  then polar motion without s'.

Matrices follow ERFA: ``r_B = M_B_A @ r_A``. Names accepted: :data:`FRAMES` and :data:`FRAME_ALIASES`.
"""
from __future__ import annotations

from dataclasses import dataclass

import erfa
import numpy as np

from ops import eop as _eop
from ops import timescales as ts

FRAMES = ("GCRF", "EME2000", "ITRF", "TEME")
FRAME_ALIASES = {
    "ICRF": "GCRF", "GCRS": "GCRF", "J2000": "EME2000", "EME2K": "EME2000",
    "ITRF": "ITRF", "ITRF93": "ITRF", "ITRF97": "ITRF", "ITRF2000": "ITRF", "ITRF2005": "ITRF",
    "ITRF2008": "ITRF", "ITRF2014": "ITRF", "ITRF2020": "ITRF", "IGS05": "ITRF", "IGS08": "ITRF",
    "IGB08": "ITRF", "IGS14": "ITRF", "IGB14": "ITRF", "IGS20": "ITRF", "ITRF-93": "ITRF",
    "ECEF": "ITRF", "EFG": "ITRF", "WGS84": "ITRF", "TEME": "TEME", "TEMEOFDATE": "TEME",
}
OMEGA_EARTH_RAD_S = 7.292115146706979e-5  # IERS Conventions 2010, nominal mean angular velocity
_GRID_STEP_S = 3600.0
_DIRECT_MAX = 48
_XYS_RATE_STEP_S = 60.0  # central difference for dQ/dt: truncation ~ (h·2π/13.7 d)² ≈ 1e-8 relative


def canonical_frame(name: str) -> str:
    """Map a frame name (as files write it) to one of :data:`FRAMES`; ``ValueError`` otherwise."""
    key = name.strip().upper().replace(" ", "").replace("_", "")
    if key in FRAMES:
        return key
    if key in FRAME_ALIASES:
        return FRAME_ALIASES[key]
    raise ValueError(f"unknown reference frame {name!r}; valid: {', '.join(FRAMES)} "
                     f"(aliases: {', '.join(sorted(FRAME_ALIASES))})")


@dataclass(frozen=True)
class EarthOrientation:
    """Components of GCRF → ITRF at N epochs (ERFA conventions)."""

    rc2i: np.ndarray   # (N,3,3) GCRF → CIRS
    rc2i_dot: np.ndarray  # (N,3,3) its time derivative [1/s] (precession-nutation rate, ~1e-11 rad/s)
    era_rad: np.ndarray  # (N,) Earth rotation angle
    rpom: np.ndarray   # (N,3,3) TIRS → ITRF (polar motion)
    omega_rad_s: np.ndarray  # (N,) Earth angular velocity from LOD
    gmst82_rad: np.ndarray  # (N,) for TEME
    xp_rad: np.ndarray
    yp_rad: np.ndarray

    @property
    def gcrf_to_itrf(self) -> np.ndarray:
        return self.rpom @ _r3(self.era_rad) @ self.rc2i


def _r3(angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    m = np.zeros(np.shape(angle) + (3, 3))
    m[..., 0, 0] = c
    m[..., 0, 1] = s
    m[..., 1, 0] = -s
    m[..., 1, 1] = c
    m[..., 2, 2] = 1.0
    return m


def _xys(t_tt_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """IAU 2006/2000A X, Y, s (rad) at TT epochs; exact for few epochs, grid-interpolated for many."""
    if t_tt_s.size <= _DIRECT_MAX:
        return erfa.xys06a(*ts.jd_tt_two_part(t_tt_s))
    t0 = np.floor(t_tt_s.min() / _GRID_STEP_S) * _GRID_STEP_S - 2 * _GRID_STEP_S
    t1 = np.ceil(t_tt_s.max() / _GRID_STEP_S) * _GRID_STEP_S + 2 * _GRID_STEP_S
    grid = np.arange(t0, t1 + 0.5 * _GRID_STEP_S, _GRID_STEP_S)
    xg, yg, sg = erfa.xys06a(*ts.jd_tt_two_part(grid))
    return tuple(_eop._lagrange4_many(grid, (xg, yg, sg), t_tt_s))


def earth_orientation(t_tt_s, eop: _eop.EOPTable | None = None, subdaily: bool = True) -> EarthOrientation:
    """Earth orientation at TT epochs (seconds since J2000.0) with IERS EOP (IERS 2010 ch. 5); ``subdaily``
    adds the ocean-tide (Tables 8.2a/b, 8.3a/b) and polar-motion libration (Table 5.1a) variations of
    :func:`ops.eop.subdaily_eop` to the interpolated daily x_p, y_p, UT1 and LOD."""
    t = np.atleast_1d(np.asarray(t_tt_s, dtype=float))
    table = eop or _eop.load_eop()
    utc = ts.tt_s_to_utc(t)
    mjd_utc = ts.mjd_from_labels(utc)
    e = table.at_mjd_utc(mjd_utc)
    if subdaily:   # IERS 2010 ch. 5/8: ocean-tide and libration variations on top of the daily values
        sd = _eop.subdaily_eop(t)
        e = _eop.EOPValues(e.xp_rad + sd.dxp_rad, e.yp_rad + sd.dyp_rad, e.ut1_minus_utc_s + sd.dut1_s,
                           e.lod_s + sd.dlod_s, e.dx_rad, e.dy_rad)
    h = _XYS_RATE_STEP_S
    x, y, s = _xys(np.concatenate([t, t - h, t + h]))
    n = len(t)
    dx, dy = np.tile(e.dx_rad, 3), np.tile(e.dy_rad, 3)
    q = erfa.c2ixys(x + dx, y + dy, s)
    rc2i = q[:n]
    rc2i_dot = (q[2 * n:] - q[n:2 * n]) / (2 * h)
    # UT1 as seconds since the J2000 label: UTC label seconds + (UT1-UTC)
    utc_s = (mjd_utc - ts.MJD_J2000) * ts.SECONDS_PER_DAY
    ut1_days = (utc_s + e.ut1_minus_utc_s) / ts.SECONDS_PER_DAY
    era = erfa.era00(np.full_like(ut1_days, 2451545.0), ut1_days)
    d1, d2 = ts.jd_tt_two_part(t)
    sp = erfa.sp00(d1, d2)
    rpom = erfa.pom00(e.xp_rad, e.yp_rad, sp)
    gmst82 = erfa.gmst82(np.full_like(ut1_days, 2451545.0), ut1_days)
    omega = OMEGA_EARTH_RAD_S * (1.0 - e.lod_s / ts.SECONDS_PER_DAY)
    return EarthOrientation(rc2i, rc2i_dot, era, rpom, omega, gmst82, e.xp_rad, e.yp_rad)


def gcrf_to_itrf_matrix(t_tt_s, eop: _eop.EOPTable | None = None) -> np.ndarray:
    """(N,3,3) rotation with ``r_ITRF = M @ r_GCRF``."""
    return earth_orientation(t_tt_s, eop).gcrf_to_itrf


def eme2000_from_gcrf_matrix() -> np.ndarray:
    """Constant frame bias B with ``r_EME2000 = B @ r_GCRF`` (IAU 2000, ERFA ``bp00`` bias part)."""
    rb, _, _ = erfa.bp00(2451545.0, 0.0)
    return np.asarray(rb)


def _mv(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...ij,...j->...i", m, v)


def _mtv(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...ji,...j->...i", m, v)


def _omega_cross(omega: np.ndarray, r: np.ndarray) -> np.ndarray:
    out = np.zeros_like(r)
    out[..., 0] = -omega * r[..., 1]
    out[..., 1] = omega * r[..., 0]
    return out


def _to_gcrf(frame, r, v, eo_fn):
    if frame == "GCRF":
        return r, v
    if frame == "EME2000":
        b = eme2000_from_gcrf_matrix()
        return _mtv(b, r), _mtv(b, v)
    eo = eo_fn()
    if frame == "TEME":
        r_itrf, v_itrf = _teme_to_itrf(eo, r, v)
    else:
        r_itrf, v_itrf = r, v
    r_tirs, v_tirs = _mtv(eo.rpom, r_itrf), _mtv(eo.rpom, v_itrf)
    r3 = _r3(eo.era_rad)
    r_cirs = _mtv(r3, r_tirs)
    v_cirs = _mtv(r3, v_tirs + _omega_cross(eo.omega_rad_s, r_tirs))
    return _mtv(eo.rc2i, r_cirs), _mtv(eo.rc2i, v_cirs) + _mtv(eo.rc2i_dot, r_cirs)


def _from_gcrf(frame, r, v, eo_fn):
    if frame == "GCRF":
        return r, v
    if frame == "EME2000":
        b = eme2000_from_gcrf_matrix()
        return _mv(b, r), _mv(b, v)
    eo = eo_fn()
    r3 = _r3(eo.era_rad)
    r_tirs = _mv(r3, _mv(eo.rc2i, r))
    v_cirs = _mv(eo.rc2i, v) + _mv(eo.rc2i_dot, r)
    v_tirs = _mv(r3, v_cirs) - _omega_cross(eo.omega_rad_s, r_tirs)
    r_itrf, v_itrf = _mv(eo.rpom, r_tirs), _mv(eo.rpom, v_tirs)
    if frame == "TEME":
        return _itrf_to_teme(eo, r_itrf, v_itrf)
    return r_itrf, v_itrf


def _polar_motion_teme(eo: EarthOrientation) -> np.ndarray:
    return erfa.pom00(eo.xp_rad, eo.yp_rad, np.zeros_like(eo.xp_rad))


def _itrf_to_teme(eo, r_itrf, v_itrf):
    w = _polar_motion_teme(eo)
    r_pef, v_pef = _mtv(w, r_itrf), _mtv(w, v_itrf)
    g = _r3(eo.gmst82_rad)
    return _mtv(g, r_pef), _mtv(g, v_pef + _omega_cross(eo.omega_rad_s, r_pef))


def _teme_to_itrf(eo, r_teme, v_teme):
    g = _r3(eo.gmst82_rad)
    r_pef = _mv(g, r_teme)
    v_pef = _mv(g, v_teme) - _omega_cross(eo.omega_rad_s, r_pef)
    w = _polar_motion_teme(eo)
    return _mv(w, r_pef), _mv(w, v_pef)


def transform_state(t_tt_s, r_m, v_mps, from_frame: str, to_frame: str,
                    eop: _eop.EOPTable | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Transform (N,3) positions [m] and velocities [m/s] between named frames at TT epochs."""
    src, dst = canonical_frame(from_frame), canonical_frame(to_frame)
    t = np.atleast_1d(np.asarray(t_tt_s, dtype=float))
    r = np.atleast_2d(np.asarray(r_m, dtype=float))
    v = np.atleast_2d(np.asarray(v_mps, dtype=float))
    if src == dst:
        return r.copy(), v.copy()
    cache: dict[str, EarthOrientation] = {}

    def eo_fn():
        if "eo" not in cache:
            cache["eo"] = earth_orientation(t, eop)
        return cache["eo"]

    rg, vg = _to_gcrf(src, r, v, eo_fn)
    return _from_gcrf(dst, rg, vg, eo_fn)


def transform_position(t_tt_s, r_m, from_frame: str, to_frame: str,
                       eop: _eop.EOPTable | None = None) -> np.ndarray:
    """Positions only (velocity terms dropped)."""
    r = np.atleast_2d(np.asarray(r_m, dtype=float))
    return transform_state(t_tt_s, r, np.zeros_like(r), from_frame, to_frame, eop)[0]
