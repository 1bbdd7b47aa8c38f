"""Two-body states written from first principles in the tests (independent of ops/): realistic
orbit geometry for frame, attitude and target tests."""
from __future__ import annotations

import numpy as np

MU = 3.986004418e14  # m^3/s^2, WGS84 / EGM2008 GM


def kepler_states(t, a_m=6968137.0, e=0.0012, inc_deg=94.0, raan_deg=30.0, argp_deg=90.0):
    """Two-body states (GCRF) — only a source of realistic geometry for the frame test."""
    n = np.sqrt(MU / a_m**3)
    m = n * (t - t[0])
    ea = m.copy()
    for _ in range(10):
        ea -= (ea - e * np.sin(ea) - m) / (1 - e * np.cos(ea))
    nu = 2 * np.arctan2(np.sqrt(1 + e) * np.sin(ea / 2), np.sqrt(1 - e) * np.cos(ea / 2))
    p = a_m * (1 - e * e)
    rr = p / (1 + e * np.cos(nu))
    rp = np.stack([rr * np.cos(nu), rr * np.sin(nu), 0 * nu], 1)
    vp = np.stack([-np.sqrt(MU / p) * np.sin(nu), np.sqrt(MU / p) * (e + np.cos(nu)), 0 * nu], 1)
    o, i, w = np.deg2rad([raan_deg, inc_deg, argp_deg])
    rot = np.array([[np.cos(o) * np.cos(w) - np.sin(o) * np.sin(w) * np.cos(i),
                     -np.cos(o) * np.sin(w) - np.sin(o) * np.cos(w) * np.cos(i), np.sin(o) * np.sin(i)],
                    [np.sin(o) * np.cos(w) + np.cos(o) * np.sin(w) * np.cos(i),
                     -np.sin(o) * np.sin(w) + np.cos(o) * np.cos(w) * np.cos(i), -np.cos(o) * np.sin(i)],
                    [np.sin(w) * np.sin(i), np.cos(w) * np.sin(i), np.cos(i)]])
    return rp @ rot.T, vp @ rot.T
