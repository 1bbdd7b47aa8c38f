"""WGS84 geodesy: geodetic ↔ Earth-fixed Cartesian, ellipsoid normals, equatorial distances.

Constants: NGA.STND.0036 (WGS84): a = 6378137 m, 1/f = 298.257223563. Conversions use ERFA
``gd2gc`` (closed form) and ``gc2gd`` (Fukushima 2006 method, exact to well under 0.1 mm for any
point above the Earth's centre region). Angles in radians unless the name says ``_deg``.
"""
from __future__ import annotations

import erfa
import numpy as np

WGS84_A_M = 6378137.0
WGS84_INV_F = 298.257223563
WGS84_F = 1.0 / WGS84_INV_F
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
WGS84_B_M = WGS84_A_M * (1.0 - WGS84_F)
WGS84_GM_M3PS2 = 3.986004418e14
_ERFA_WGS84 = 1


def geodetic_to_ecef(lat_rad, lon_rad, h_m) -> np.ndarray:
    """Geodetic latitude, longitude (rad), ellipsoidal height (m) → (N,3) Earth-fixed metres."""
    return erfa.gd2gc(_ERFA_WGS84, np.asarray(lon_rad, float), np.asarray(lat_rad, float),
                      np.asarray(h_m, float))


def ecef_to_geodetic(xyz_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(N,3) Earth-fixed metres → geodetic latitude (rad), longitude (rad, [-π, π)), height (m)."""
    lon, lat, h = erfa.gc2gd(_ERFA_WGS84, np.asarray(xyz_m, float))
    lon = (np.asarray(lon) + np.pi) % (2 * np.pi) - np.pi
    return np.asarray(lat), lon, np.asarray(h)


def geodetic_normal(lat_rad, lon_rad) -> np.ndarray:
    """Unit outward ellipsoid normal (N,3) in the Earth-fixed frame at a geodetic latitude/longitude."""
    cl, sl = np.cos(lat_rad), np.sin(lat_rad)
    return np.stack([cl * np.cos(lon_rad), cl * np.sin(lon_rad), sl], axis=-1)


def wrap_lon_deg(lon_deg) -> np.ndarray:
    """Longitude to [-180, 180) degrees, east positive."""
    return (np.asarray(lon_deg, float) + 180.0) % 360.0 - 180.0


def equatorial_arc_m(dlon_deg) -> np.ndarray:
    """Distance along the WGS84 equator (m) for a longitude difference (deg)."""
    return np.deg2rad(np.asarray(dlon_deg, float)) * WGS84_A_M
