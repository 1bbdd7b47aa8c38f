"""Solar radiation pressure: cannonball model with a conical Earth shadow (umbra and penumbra).

Acceleration (Montenbruck & Gill, *Satellite Orbits*, sect. 3.4, eq. 3.75 for a sphere)::

    a = ν · P☉ · (AU / |s − r|)² · C_R · (A/m) · (r − s) / |r − s|

with r the satellite and s the Sun position (GCRF, m), P☉ = 4.56e-6 N/m² the solar radiation pressure
at AU = 1.495978707e11 m (IAU 2012), C_R the radiation-pressure coefficient (1 = pure absorber,
≈ 1.2-1.5 for real spacecraft; estimated by the orbit fit as a scale on the configured value), A [m²]
and m [kg] the cross-section and mass. The pressure scales with the inverse square of the actual
satellite-Sun distance (the 3.3 % annual variation).

Shadow factor ν (M&G sect. 3.4.2, eqs. 3.79-3.87, "conical" model): the apparent angular radii of the
Sun a = asin(R☉/|s − r|) and of the Earth b = asin(R⊕/|r|), and their angular separation
c = acos(−r·(s − r)/(|r| |s − r|)), seen from the satellite:

- c ≥ a + b: full sunlight, ν = 1;
- c < b − a: umbra, ν = 0;
- c < a − b: annular (not possible for an Earth satellite), ν = 1 − b²/a²;
- otherwise penumbra: x = (c² + a² − b²)/(2c), y = √(a² − x²),
  A = a² acos(x/a) + b² acos((c − x)/b) − c y, ν = 1 − A/(π a²).

R☉ = 6.957e8 m (IAU 2015 nominal, Orekit's ``Constants.SUN_RADIUS``), R⊕ = 6378137 m (WGS84 equatorial
radius, a spherical occulting Earth). Orekit's ``SolarRadiationPressure`` with
``IsotropicRadiationSingleCoefficient`` is the reference in tests/test_srp_tides_orekit.py.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["P_SUN_NPM2", "AU_M", "R_SUN_M", "R_EARTH_SHADOW_M", "shadow_factor", "srp_accel",
           "srp_coefficient", "srp_acceleration"]

P_SUN_NPM2 = 4.56e-6          # solar radiation pressure at 1 AU [N/m²] (M&G eq. 3.69)
AU_M = 1.495978707e11         # astronomical unit [m] (IAU 2012 B2)
R_SUN_M = 6.957e8             # nominal solar radius [m] (IAU 2015 B3)
R_EARTH_SHADOW_M = 6378137.0  # occulting Earth radius [m] (WGS84 equatorial)


@njit(cache=True)
def shadow_factor(rx, ry, rz, sx, sy, sz, r_sun_m, r_occ_m):
    """Conical shadow factor ν ∈ [0, 1] (M&G eqs. 3.79-3.87) for a satellite at r and the Sun at s
    (same geocentric frame, m)."""
    dx = sx - rx
    dy = sy - ry
    dz = sz - rz
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    rn = math.sqrt(rx * rx + ry * ry + rz * rz)
    a = math.asin(min(1.0, r_sun_m / d))
    b = math.asin(min(1.0, r_occ_m / rn))
    cc = -(rx * dx + ry * dy + rz * dz) / (rn * d)
    cc = max(-1.0, min(1.0, cc))
    c = math.acos(cc)
    if c >= a + b:
        return 1.0
    if c < b - a:
        return 0.0
    if c < a - b:
        return 1.0 - (b * b) / (a * a)
    x = (c * c + a * a - b * b) / (2.0 * c)
    y = math.sqrt(max(a * a - x * x, 0.0))
    area = a * a * math.acos(max(-1.0, min(1.0, x / a))) + b * b * math.acos(max(-1.0, min(1.0, (c - x) / b))) - c * y
    nu = 1.0 - area / (math.pi * a * a)
    return max(0.0, min(1.0, nu))


@njit(cache=True)
def srp_accel(rx, ry, rz, sx, sy, sz, k_m3ps2, a):
    """Add the cannonball SRP acceleration [m/s²] to ``a`` (3,); k = P☉·AU²·C_R·A/m [m³/s²]
    (see :func:`srp_coefficient`). Satellite r and Sun s in GCRF, m."""
    if k_m3ps2 == 0.0:
        return
    nu = shadow_factor(rx, ry, rz, sx, sy, sz, R_SUN_M, R_EARTH_SHADOW_M)
    if nu <= 0.0:
        return
    ux = rx - sx
    uy = ry - sy
    uz = rz - sz
    d2 = ux * ux + uy * uy + uz * uz
    d = math.sqrt(d2)
    f = nu * k_m3ps2 / d2 / d
    a[0] += f * ux
    a[1] += f * uy
    a[2] += f * uz


def srp_coefficient(cr: float, area_m2: float, mass_kg: float) -> float:
    """k = P☉ · AU² · C_R · A/m [m³/s²] (so that |a| = ν k / |s − r|²)."""
    return float(P_SUN_NPM2 * AU_M * AU_M * cr * area_m2 / mass_kg)


def srp_acceleration(r_gcrf_m, sun_gcrf_m, cr: float, area_m2: float, mass_kg: float) -> np.ndarray:
    """Vectorized SRP acceleration (N,3) [m/s²] and nothing else (for tests and tools)."""
    r = np.atleast_2d(np.asarray(r_gcrf_m, float))
    s = np.broadcast_to(np.atleast_2d(np.asarray(sun_gcrf_m, float)), r.shape)
    k = srp_coefficient(cr, area_m2, mass_kg)
    out = np.zeros_like(r)
    for i in range(len(r)):
        srp_accel(r[i, 0], r[i, 1], r[i, 2], s[i, 0], s[i, 1], s[i, 2], k, out[i])
    return out
