"""The GLAS memo's roll scenario as a reproducible case (seed 002, "Orbit and Ground Track Used for
Simulation"): a reference orbit, and a current orbit whose ground track is offset 1 km west at the
equator (RAAN lowered by 1 km / a_WGS84) with an inclination 0.03° lower; both propagated over the same
span; the reference ground track is the reference orbit's sub-satellite points (geodetic latitude and
longitude, height zeroed — or set from a topography function, memo's note), the roll profile is the
current orbit's roll toward it.

Orbit: the demo mission's ([orbit] of pipeline/missions/demo.toml: 590 km, i = 94°, e = 0.0012,
ω = 90°; GLAS flew ~600 km at 94°). Propagation: ``ops.propagator`` with a 20×20 EGM2008 field when
that module is present; otherwise (and when ``force="j2"``) a numerical two-body + J2 integration
(DOP853, rtol 1e-12, Vallado eq. 8-30 with the pole along GCRF z). The memo used a 50×50 field; the
roll profile's character (a ~±700 arcsec, once-per-rev signal with a slow drift and crossovers) does not
depend on the field's degree.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ops import elements as el
from ops import frames
from ops.geodesy import WGS84_A_M, ecef_to_geodetic, geodetic_to_ecef


@dataclass(frozen=True)
class RollScenario:
    t_tt_s: np.ndarray               # (N,) TT seconds since J2000
    r_ref_gcrf_m: np.ndarray         # reference orbit, GCRF
    v_ref_gcrf_mps: np.ndarray
    r_cur_gcrf_m: np.ndarray         # current orbit, GCRF
    v_cur_gcrf_mps: np.ndarray
    track_itrf_m: np.ndarray         # reference ground track (N,3) ITRF, at the reference epochs
    track_lat_deg: np.ndarray
    track_lon_deg: np.ndarray
    track_h_m: np.ndarray
    track_arglat_rad: np.ndarray     # reference orbit's osculating true argument of latitude (unwrapped)
    cur_arglat_rad: np.ndarray       # current orbit's (unwrapped)
    gcrf_to_itrf: np.ndarray         # (N,3,3)
    force: str


def _propagate_j2(t0_tt_s, states, t_out):
    from scipy.integrate import solve_ivp

    f = el._j2_rhs(el.MU_EARTH_M3PS2, el.J2_EARTH, el.RE_EARTH_M)
    y0 = np.concatenate([np.concatenate(s) for s in states])
    sol = solve_ivp(f, (0.0, float(t_out[-1] - t0_tt_s)), y0, method="DOP853", rtol=1e-12, atol=1e-6,
                    dense_output=True)
    y = sol.sol(t_out - t0_tt_s).T.reshape(t_out.size, -1, 6)
    return [(y[:, k, :3], y[:, k, 3:]) for k in range(len(states))]


def _propagate_field(t0_tt_s, states, t_out):
    from ops.propagator import ForceModel, Spacecraft, propagate  # noqa: F401  (optional module)

    fm = ForceModel.from_dict({"gravity": {"model": "field", "file": "EGM2008_120.gfc", "degree": 20,
                                           "order": 20}, "drag": {"model": "none"}, "third_body": []})
    out = []
    for r0, v0 in states:
        res = propagate(t0_tt_s, r0, v0, t_out, fm, Spacecraft(970.0, 4.0, 2.2))
        out.append((np.asarray(res.r_m), np.asarray(res.v_mps)))
    return out


def glas_scenario(t0_tt_s: float, duration_s: float = 86400.0, step_s: float = 1.0, *,
                  altitude_m: float = 590e3, inclination_deg: float = 94.0, eccentricity: float = 0.0012,
                  argp_deg: float = 90.0, raan_deg: float = 0.0, offset_west_m: float = 1000.0,
                  dinc_deg: float = -0.03, force: str = "auto", topography=None) -> RollScenario:
    """Build the memo's case. ``topography``: optional callable (lat_deg, lon_deg) → height (m) for
    the reference track points (memo's topography note); default: on the ellipsoid (h = 0)."""
    a = WGS84_A_M + altitude_m
    i = np.deg2rad(inclination_deg)
    raan = np.deg2rad(raan_deg)
    w = np.deg2rad(argp_deg)
    nu0 = -w  # start at the ascending node (u = 0)
    ref = el.keplerian_to_cartesian(a, eccentricity, i, raan, w, nu0)
    cur = el.keplerian_to_cartesian(a, eccentricity, i + np.deg2rad(dinc_deg),
                                    raan - offset_west_m / WGS84_A_M, w, nu0)
    t = t0_tt_s + np.arange(0.0, duration_s + 0.5 * step_s, step_s)
    used = force
    if force in ("auto", "field"):
        try:
            (rr, vr), (rc, vc) = _propagate_field(t0_tt_s, [ref, cur], t)
            used = "field20x20"
        except ImportError:
            if force == "field":
                raise
            used = "j2"
    if used == "j2":
        (rr, vr), (rc, vc) = _propagate_j2(t0_tt_s, [ref, cur], t)
    m = frames.gcrf_to_itrf_matrix(t)
    r_itrf = np.einsum("nij,nj->ni", m, rr)
    lat, lon, _ = ecef_to_geodetic(r_itrf)
    lat_deg, lon_deg = np.rad2deg(lat), np.rad2deg(lon)
    h = np.zeros_like(lat) if topography is None else np.asarray(topography(lat_deg, lon_deg), float)
    track = geodetic_to_ecef(lat, lon, h)
    u_ref = np.unwrap(el.cartesian_to_nonsingular(rr, vr).u_rad)
    u_cur = np.unwrap(el.cartesian_to_nonsingular(rc, vc).u_rad)
    return RollScenario(t, rr, vr, rc, vc, track, lat_deg, lon_deg, h, u_ref, u_cur, m, used)
