"""Atmospheric density models and the drag acceleration.

- Harris-Priester (Montenbruck & Gill 2000, *Satellite Orbits*, sect. 3.5.2 and Table 3.8, mean solar
  activity, 100-1000 km): ρ = ρ_min(h) + (ρ_max(h) - ρ_min(h)) cos^n(ψ/2), ρ_min/ρ_max interpolated
  exponentially between table heights (eq. 3.102), ψ the angle between the satellite and the apex of
  the diurnal bulge (Sun right ascension + 30° lag, Sun declination; eq. 3.104), evaluated in the
  Earth-fixed frame with the geodetic (WGS84) height; n = 2 low inclination, 6 polar orbits.
  Above 1000 km the density is 0, below 100 km an error.
- TMLA exponential fits (seed 000, "The Atmospheric Density Approximation", eqs. 12-13, fits to the
  H-P density between 300 and 400 km): F10.7 = 80: ρ = 5.761091 exp(-0.0216952 H) kg/km³,
  F10.7 = 240: ρ = 4.142531 exp(-0.01566959 H) kg/km³, H = height [km] (here the geodetic height).
- constant density.
- NRLMSISE-00 through ``pymsis`` (``version=0``), fed with the previous-day F10.7, the 81-day centred
  F10.7A and the daily Ap (plus the 3-hour ap history when given: ``aps`` vector, geomagnetic_activity=-1).
- Drag (M&G eq. 3.97): a = -½ ρ (Cd A / m) |v_rel| v_rel · drag_scale with the atmosphere co-rotating
  with the Earth, v_rel = v - ω⊕ × r.

Densities in kg/m³, heights in m, positions in m (Earth-fixed ITRF where stated).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# Montenbruck & Gill (2000) Table 3.8: height [km], ρ_min, ρ_max [g/km³] (mean solar activity)
HP_TABLE = np.array([
    [100.0, 497400.0, 497400.0], [120.0, 24900.0, 24900.0], [130.0, 8377.0, 8710.0],
    [140.0, 3899.0, 4059.0], [150.0, 2122.0, 2215.0], [160.0, 1263.0, 1344.0],
    [170.0, 800.8, 875.8], [180.0, 528.3, 601.0], [190.0, 361.7, 429.7],
    [200.0, 255.7, 316.2], [210.0, 183.9, 239.6], [220.0, 134.1, 185.3],
    [230.0, 99.49, 145.5], [240.0, 74.88, 115.7], [250.0, 57.09, 93.08],
    [260.0, 44.03, 75.55], [270.0, 34.30, 61.82], [280.0, 26.97, 50.95],
    [290.0, 21.39, 42.26], [300.0, 17.08, 35.26], [320.0, 10.99, 25.11],
    [340.0, 7.214, 18.19], [360.0, 4.824, 13.37], [380.0, 3.274, 9.955],
    [400.0, 2.249, 7.492], [420.0, 1.558, 5.684], [440.0, 1.091, 4.355],
    [460.0, 0.7701, 3.362], [480.0, 0.5474, 2.612], [500.0, 0.3916, 2.042],
    [520.0, 0.2819, 1.605], [540.0, 0.2042, 1.267], [560.0, 0.1488, 1.005],
    [580.0, 0.1092, 0.7997], [600.0, 0.08070, 0.6390], [620.0, 0.06012, 0.5123],
    [640.0, 0.04519, 0.4121], [660.0, 0.03430, 0.3325], [680.0, 0.02632, 0.2691],
    [700.0, 0.02043, 0.2185], [720.0, 0.01607, 0.1779], [740.0, 0.01281, 0.1452],
    [760.0, 0.01036, 0.1190], [780.0, 0.008496, 0.09776], [800.0, 0.007069, 0.08059],
    [840.0, 0.004680, 0.05741], [880.0, 0.003200, 0.04210], [920.0, 0.002210, 0.03130],
    [960.0, 0.001560, 0.02360], [1000.0, 0.001150, 0.01810],
])
HP_H_M = HP_TABLE[:, 0] * 1e3
HP_RHO_MIN = HP_TABLE[:, 1] * 1e-12   # g/km³ → kg/m³
HP_RHO_MAX = HP_TABLE[:, 2] * 1e-12
HP_LAG_RAD = math.radians(30.0)
# (N, 5): h [m], ρ_min, ρ_max [kg/m³], 1/H_min, 1/H_max [1/m] of each interval (M&G eq. 3.102)
HP_TAB = np.zeros((len(HP_H_M), 5))
HP_TAB[:, 0], HP_TAB[:, 1], HP_TAB[:, 2] = HP_H_M, HP_RHO_MIN, HP_RHO_MAX
HP_TAB[:-1, 3] = np.log(HP_RHO_MIN[:-1] / HP_RHO_MIN[1:]) / np.diff(HP_H_M)
HP_TAB[:-1, 4] = np.log(HP_RHO_MAX[:-1] / HP_RHO_MAX[1:]) / np.diff(HP_H_M)

TMLA_FITS = {80: (5.761091, 0.0216952), 240: (4.142531, 0.01566959)}  # seed 000 eqs. 12, 13

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563

DRAG_NONE, DRAG_HP, DRAG_TMLA, DRAG_CONST, DRAG_MSIS = 0, 1, 2, 3, 4


@njit(cache=True)
def geodetic_height_m(x, y, z):
    """WGS84 geodetic height [m] and latitude [rad] of an Earth-fixed point (Bowring iteration, 3 passes)."""
    a = WGS84_A_M
    f = WGS84_F
    e2 = f * (2.0 - f)
    p = math.sqrt(x * x + y * y)
    lat = math.atan2(z, p * (1.0 - e2))
    h = 0.0
    for _ in range(4):
        sl = math.sin(lat)
        nrad = a / math.sqrt(1.0 - e2 * sl * sl)
        h = p / math.cos(lat) - nrad if abs(lat) < 1.3 else z / sl - nrad * (1.0 - e2)
        lat = math.atan2(z, p * (1.0 - e2 * nrad / (nrad + h)))
    return h, lat


@njit(cache=True)
def hp_density(x, y, z, sx, sy, sz, n_exp, tab, height_mode=0):
    """Harris-Priester density [kg/m³] at Earth-fixed (x,y,z) [m] with the Sun at (sx,sy,sz) in the same
    frame (M&G eqs. 3.102-3.104); ``tab`` = :data:`HP_TAB`. ``height_mode`` 0: geodetic height (M&G);
    1: r minus the ellipsoid radius along the geocentric direction (Orekit's HarrisPriester), for
    like-with-like comparisons only."""
    if height_mode == 1:
        e2 = WGS84_F * (2.0 - WGS84_F)
        rr = math.sqrt(x * x + y * y + z * z)
        sl = z / rr
        h = rr - WGS84_A_M * math.sqrt((1.0 - e2) / (1.0 - (1.0 - sl * sl) * e2))
    else:
        h, _lat = geodetic_height_m(x, y, z)
    nt = tab.shape[0]
    if h >= tab[nt - 1, 0]:
        return 0.0
    if h < tab[0, 0]:
        return np.nan
    i = 0
    while tab[i + 1, 0] <= h:
        i += 1
    dh = tab[i, 0] - h
    dmin = tab[i, 1] * math.exp(dh * tab[i, 3])
    dmax = tab[i, 2] * math.exp(dh * tab[i, 4])
    cl = math.cos(HP_LAG_RAD)
    sl = math.sin(HP_LAG_RAD)
    bx = sx * cl - sy * sl
    by = sx * sl + sy * cl
    bz = sz
    bn = math.sqrt(bx * bx + by * by + bz * bz)
    rn = math.sqrt(x * x + y * y + z * z)
    cpsi = (bx * x + by * y + bz * z) / (bn * rn)
    c2 = 0.5 * (1.0 + cpsi)
    cosn = c2 ** (0.5 * n_exp) if c2 > 0.0 else 0.0
    return dmin + (dmax - dmin) * cosn


def harris_priester_density(r_itrf_m, sun_itrf_m, n: float = 6.0, height: str = "geodetic") -> np.ndarray:
    """Vectorized Harris-Priester density [kg/m³]; (N,3) Earth-fixed satellite and Sun positions [m].
    ``height``: "geodetic" (default) or "geocentric_ellipsoid" (Orekit's definition)."""
    mode = {"geodetic": 0, "geocentric_ellipsoid": 1}[height]
    r = np.atleast_2d(r_itrf_m)
    s = np.broadcast_to(np.atleast_2d(sun_itrf_m), r.shape)
    return np.array([hp_density(*r[k], *s[k], float(n), HP_TAB, mode) for k in range(len(r))])


@njit(cache=True)
def tmla_density(x, y, z, coef, rate_per_km):
    """TMLA exponential density [kg/m³] (seed 000 eqs. 12-13) at an Earth-fixed point [m]."""
    h, _lat = geodetic_height_m(x, y, z)
    return coef * math.exp(-rate_per_km * h * 1e-3) * 1e-9   # kg/km³ → kg/m³


def tmla_exponential_density(h_m, f107_sfu: float) -> np.ndarray:
    """TMLA fit (seed 000 eq. 12 for F10.7 = 80, eq. 13 for 240) at geodetic heights [m] → kg/m³."""
    key = int(round(f107_sfu))
    if key not in TMLA_FITS:
        raise ValueError(f"TMLA exponential density has fits for F10.7 = 80 and 240 only, not {f107_sfu}")
    a, b = TMLA_FITS[key]
    return a * np.exp(-b * np.asarray(h_m, dtype=float) * 1e-3) * 1e-9


def nrlmsise00_density(t_tt_s, r_itrf_m, f107_prev_sfu, f107a_sfu, ap) -> np.ndarray:
    """NRLMSISE-00 total mass density [kg/m³] through pymsis (version 0) at Earth-fixed points.

    ``ap``: daily Ap (scalar/array) or an (N,7) array of the MSIS ap history (daily, 3-h now, -3 h, -6 h,
    -9 h, mean 12-33 h, mean 36-57 h) which switches on the 3-hour ap mode."""
    import pymsis

    from ops import geodesy, timescales as ts

    r = np.atleast_2d(np.asarray(r_itrf_m, dtype=float))
    t = np.atleast_1d(np.asarray(t_tt_s, dtype=float))
    lat, lon, h = geodesy.ecef_to_geodetic(r)
    dates = ts.tt_s_to_utc(t).astype("datetime64[ns]")
    nn = len(r)
    f107 = np.broadcast_to(np.asarray(f107_prev_sfu, dtype=float), (nn,))
    f107a = np.broadcast_to(np.asarray(f107a_sfu, dtype=float), (nn,))
    ap_arr = np.asarray(ap, dtype=float)
    if ap_arr.ndim == 2 or (ap_arr.ndim == 1 and ap_arr.shape[-1] == 7 and nn != 7):
        aps = np.broadcast_to(ap_arr, (nn, 7))
        opts = dict(geomagnetic_activity=-1)
    else:
        aps = np.zeros((nn, 7))
        aps[:, 0] = np.broadcast_to(ap_arr, (nn,))
        opts = {}
    out = pymsis.calculate(dates, np.degrees(lon), np.degrees(lat), h / 1e3, f107, f107a, aps,
                           version=0, **opts)
    return np.asarray(out)[..., 0].reshape(nn)


@njit(cache=True)
def drag_accel(rho, vx, vy, vz, bc_m2pkg, out):
    """a = -½ ρ (Cd A/m) |v_rel| v_rel (M&G eq. 3.97), v_rel in m/s, added into ``out``."""
    vn = math.sqrt(vx * vx + vy * vy + vz * vz)
    k = -0.5 * rho * bc_m2pkg * vn
    out[0] += k * vx
    out[1] += k * vy
    out[2] += k * vz
