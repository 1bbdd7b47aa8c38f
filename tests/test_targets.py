"""Pointing: every quaternion of a day puts the boresight on its ground point within 1 m (issue 5).

- Nominal mode: the roll comes from the roll profile (ops.roll, the GLAS roll algorithm, another
  engineer's code) toward a reference track 1 km off the flown orbit with a varying height; the
  target of each epoch is the profile's g*.
- Target mode: targets of opportunity; every ``target`` row must hit its target.

The check rotates the configured body boresight ([pointing] boresight_body) by the quaternion
(M(q)ᵀ b, DESIGN.md) and intersects that ray with the WGS84 ellipsoid raised to the target's height,
written here: a start on the scaled ellipsoid (semi-axes a+h, b+h) and Newton steps on the geodetic
height computed by ERFA ``gc2gd`` (SOFA), independent of ops.geodesy's use of it only in name.

The GCRF→ITRF rotation of the truth is astropy's (GCRS→ITRS of the three basis vectors, astropy's own
IAU 2006/2000A chain with the finals2000A.all EOP of astropy-iers-data), not ops.frames: every
quaternion is checked with the product's matrices (the quaternion against its own roll-profile target)
and every 30th (nominal day; every one in target mode) with astropy's. The two rotations differ by
1.4 cm at the satellite (astropy has no sub-daily tidal EOP terms; README frames row), so the astropy
misses are 12-18 mm (measured), limit 3 cm.
"""
from __future__ import annotations

import erfa
import numpy as np
import pytest

from ops import attitude as A
from ops import targets as T
from ops import timescales as ts
from pipeline.config import load_mission
from kepler import kepler_states

CFG = load_mission()
ATT = CFG["attitude"]
BORE = np.asarray(CFG["pointing"]["boresight_body"], float)
MU = 3.986004418e14
WGS_A, WGS_F = 6378137.0, 1 / 298.257223563
T0 = float(ts.utc_to_tt_s(np.array([np.datetime64("2025-10-01T00:00:00", "ns")]))[0])


def intersect(rho_itrf, u_itrf, h_m):
    """Ray ρ + s u (ITRF) meeting geodetic height h (WGS84): first root, metres."""
    a, b = WGS_A + h_m, WGS_A * (1 - WGS_F) + h_m
    d = np.stack([1 / a, 1 / a, 1 / b], axis=-1)
    p, q = rho_itrf * d, u_itrf * d
    qa, qb, qc = np.sum(q * q, -1), 2 * np.sum(p * q, -1), np.sum(p * p, -1) - 1
    s = (-qb - np.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa)
    for _ in range(4):
        x = rho_itrf + s[:, None] * u_itrf
        lon, lat, hh = erfa.gc2gd(1, x)
        up = np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], -1)
        s = s - (hh - h_m) / np.sum(u_itrf * up, -1)
    return rho_itrf + s[:, None] * u_itrf


def gcrf_to_itrf_astropy(t_tt_s) -> np.ndarray:
    """(N,3,3) M with r_ITRS = M r_GCRS from astropy (independent of ops.frames; no sub-daily EOP)."""
    from pathlib import Path

    import astropy.units as u
    import astropy_iers_data
    from astropy.coordinates import GCRS, ITRS, CartesianRepresentation
    from astropy.time import Time
    from astropy.utils import iers

    iers.conf.auto_download = False
    iers.earth_orientation_table.set(iers.IERS_A.open(str(Path(astropy_iers_data.__file__).parent / "data"
                                                          / "finals2000A.all")))
    t = np.asarray(t_tt_s, float)
    at = Time(np.full(t.size, 2451545.0), t / 86400.0, format="jd", scale="tt")
    m = np.empty((t.size, 3, 3))
    for j in range(3):
        e = np.zeros((3, t.size))
        e[j] = 1.0
        c = GCRS(CartesianRepresentation(e * u.m), obstime=at).transform_to(ITRS(obstime=at))
        m[:, :, j] = c.cartesian.xyz.to_value(u.m).T
    return m


def _hits(t, r, q, target_itrf, h_m, g=None):
    g = A.gcrf_to_itrf_matrices(t) if g is None else g
    bore_gcrf = A.boresight_gcrf(q, BORE)
    rho = np.einsum("nij,nj->ni", g, r)
    u = np.einsum("nij,nj->ni", g, bore_gcrf)
    return np.linalg.norm(intersect(rho, u, h_m) - target_itrf, axis=1)


@pytest.mark.slow
def test_nominal_day_boresight_hits_roll_profile_target():
    from ops import roll as roll_mod
    t = T0 + np.arange(0.0, 86400.0, ATT["step_s"])
    r, v = kepler_states(t)
    # reference track: the sub-satellite points of an orbit whose node is 0.01 deg (~1.1 km) west,
    # with heights varying over +-2 km (the roll profile's targets carry them)
    rr, _ = kepler_states(t, raan_deg=30.0 - 0.01)
    g = A.gcrf_to_itrf_matrices(t)
    ri = np.einsum("nij,nj->ni", g, rr)
    lon, lat, _ = erfa.gc2gd(1, ri)
    hgt = 2000.0 * np.sin(2 * np.pi * (t - T0) / 7000.0)
    track = erfa.gd2gc(1, lon, lat, hgt)
    prof = roll_mod.roll_profile(t, r, v, track, roll_limit_deg=CFG["pointing"]["roll_limit_deg"])
    ok = prof.status == 0
    assert ok.mean() > 0.99
    roll = np.deg2rad(prof.roll_arcsec / 3600.0)
    tab = A.compute_attitude(t, r, v, roll, threshold_deg=ATT["yaw_beta_threshold_deg"],
                             hysteresis_deg=ATT["hysteresis_deg"], min_dwell_s=ATT["min_dwell_s"],
                             max_slew_rate_degps=ATT["max_slew_rate_degps"])
    assert np.array_equal(tab.mode == "nominal", ok)
    miss = _hits(t[ok], r[ok], tab.q[ok], prof.target_itrf_m[ok], prof.target_h_m[ok])
    print(f"\nnominal day, {ok.sum()} quaternions: boresight vs roll-profile target max {miss.max():.2e} m, "
          f"roll {np.abs(prof.roll_arcsec[ok]).max():.1f} arcsec max, beta' {tab.beta_prime_deg.min():.1f}.."
          f"{tab.beta_prime_deg.max():.1f} deg, regimes {sorted(set(tab.regime))}")
    assert miss.max() < 1.0  # issue 5 acceptance: within 1 m
    k = np.flatnonzero(ok)[::30]
    miss_ap = _hits(t[k], r[k], tab.q[k], prof.target_itrf_m[k], prof.target_h_m[k], gcrf_to_itrf_astropy(t[k]))
    print(f"  with astropy's GCRS->ITRS at {k.size} epochs: max {miss_ap.max() * 1e3:.1f} mm")
    assert miss_ap.max() < 0.03


def _target_near_track(t, r, k, cross_km, h_m, name="T1"):
    """A target cross_km to the side of the sub-satellite point at sample k."""
    g = A.gcrf_to_itrf_matrices(t[k:k + 1])[0]
    m_o = A.orbit_frame_dcm(t[k:k + 1], r[k:k + 1], np.gradient(r, t, axis=0)[k:k + 1])[0]
    ri = g @ r[k]
    lon, lat, _ = erfa.gc2gd(1, ri)
    p0 = erfa.gd2gc(1, lon, lat, 0.0)
    side = g @ m_o[1]
    lon2, lat2, _ = erfa.gc2gd(1, p0 + cross_km * 1e3 * side)
    return T.Target(name, float(np.degrees(lat2)), float(np.degrees(lon2)), h_m, t[0], t[-1])


def test_target_mode_quaternions_hit_the_target_and_respect_rates():
    t = T0 + np.arange(0.0, 6000.0, 1.0)
    r, v = kepler_states(t)
    tg = _target_near_track(t, r, 2500, 25.0, 1500.0)         # ~2.4 deg of roll: accepted
    far = _target_near_track(t, r, 4000, 200.0, 0.0, "FAR")   # ~18 deg: refused
    tab = A.compute_attitude(t, r, v, np.zeros(t.size), max_slew_rate_degps=ATT["max_slew_rate_degps"],
                             targets=[tg, far], roll_limit_deg=CFG["pointing"]["roll_limit_deg"],
                             track_s=ATT["target_track_s"], max_track_rate_degps=ATT["max_track_rate_degps"])
    acc = [p for p in tab.passes if p.accepted]
    ref = [p for p in tab.passes if not p.accepted]
    assert [p.name for p in acc] == ["T1"]
    assert any(p.name == "FAR" and "roll limit" in p.reason for p in ref)
    sel = tab.mode == "target"
    assert sel.sum() == pytest.approx(ATT["target_track_s"] + 1, abs=1)
    assert abs(t[sel].mean() - acc[0].tca_tt_s) < 1.0
    miss = _hits(t[sel], r[sel], tab.q[sel], tg.itrf_m[None, :], np.full(sel.sum(), tg.h_m))
    miss_ap = _hits(t[sel], r[sel], tab.q[sel], tg.itrf_m[None, :], np.full(sel.sum(), tg.h_m),
                    gcrf_to_itrf_astropy(t[sel]))
    print(f"target mode with astropy's GCRS->ITRS: max miss {miss_ap.max() * 1e3:.1f} mm")
    assert miss_ap.max() < 0.03      # 1.4 cm frame difference (module docstring), limit 2x
    nominal = A.command_quaternions(t, r, v, np.zeros(t.size), np.deg2rad(tab.yaw_deg))
    inertial = np.degrees(A.quat_angle_rad(tab.q[1:], tab.q[:-1]))  # deg per 1 s step
    rel = np.abs(np.diff(np.degrees(A.quat_angle_rad(tab.q, nominal))))  # departure from nominal, deg/s
    slew = (tab.mode[1:] == "slew") | (tab.mode[:-1] == "slew")
    print(f"\ntarget T1: roll {acc[0].roll_at_tca_deg:.3f} deg at TCA, pitch up to {acc[0].max_abs_pitch_deg:.3f} deg, "
          f"boresight miss max {miss.max():.2e} m over {sel.sum()} epochs; slews {acc[0].slew_in_s:.0f} s in, "
          f"{acc[0].slew_out_s:.0f} s out, max slew rate {rel[slew].max():.3f} deg/s (vs nominal), inertial "
          f"{inertial.max():.3f} deg/s; tracking {acc[0].max_track_rate_degps:.3f} deg/s; "
          f"refused: {[(p.name, p.reason) for p in ref]}")
    assert miss.max() < 1.0  # issue 5 acceptance
    assert rel[slew].max() <= ATT["max_slew_rate_degps"] + 1e-9  # slews at the configured maximum rate
    assert inertial.max() <= ATT["max_track_rate_degps"] + 1e-9
    # outside the pointing window the attitude is the nominal one
    out = tab.mode == "nominal"
    assert np.max(A.quat_angle_rad(tab.q[out], nominal[out])) < 1e-12


def test_refusals_carry_reasons():
    t = T0 + np.arange(0.0, 6000.0, 1.0)
    r, v = kepler_states(t)
    late = _target_near_track(t, r, 2500, 10.0, 0.0, "LATE")
    late = T.Target("LATE", late.lat_deg, late.lon_deg, 0.0, t[-1] - 10.0, t[-1])
    fast = _target_near_track(t, r, 3000, 10.0, 0.0, "FAST")
    tab = A.compute_attitude(t, r, v, np.zeros(t.size), targets=[late, fast], roll_limit_deg=5.0,
                             track_s=20.0, max_track_rate_degps=0.3)
    reasons = {p.name: p.reason for p in tab.passes}
    assert "outside the requested window" in reasons["LATE"]
    assert "tracking needs" in reasons["FAST"]
    assert not (tab.mode == "target").any()


# ------------------------------------------------------------------------------- request file parser
HEADER = "name,lat_deg,lon_deg,h_m,earliest_utc,latest_utc\n"


def test_request_file_parses_with_comments_and_wraps_longitude():
    from pipeline.ingest.targets import detect, parse_targets

    text = ("# targets of opportunity\n\n" + HEADER +
            "Summit,72.5796,321.5408,3216.0,2025-10-01T00:00:00Z,2025-10-02T00:00:00Z\n"
            "# a comment between rows\n"
            "Vostok,-78.4645,106.8339,3488,2025-10-01T06:00:00Z,2025-10-01T18:00:00Z\n")
    assert detect(text.encode(), "x.csv")
    tg, tab = parse_targets(text.encode(), "req.csv")
    assert [t.name for t in tg] == ["Summit", "Vostok"]
    assert tg[0].lon_deg == pytest.approx(321.5408 - 360.0, abs=1e-12)
    assert tab.column("source_line").to_pylist() == [4, 6]
    # the window is converted through UTC -> TT (69.184 s in 2025)
    assert tg[1].earliest_tt_s == pytest.approx(
        float(ts.utc_to_tt_s(np.array([np.datetime64("2025-10-01T06:00:00", "ns")]))[0]), abs=1e-6)


@pytest.mark.parametrize("body,line,msg", [
    ("name,lat,lon\n", 1, "header must be exactly"),
    (HEADER + "A,1,2,3,2025-10-01T00:00:00Z\n", 2, "5 fields, expected 6"),
    (HEADER + "A B,1,2,3,2025-10-01T00:00:00Z,2025-10-02T00:00:00Z\n", 2, "name 'A B'"),
    (HEADER + "A,x,2,3,2025-10-01T00:00:00Z,2025-10-02T00:00:00Z\n", 2, "lat_deg 'x' is not a number"),
    (HEADER + "A,1,2,nan,2025-10-01T00:00:00Z,2025-10-02T00:00:00Z\n", 2, "not finite"),
    (HEADER + "A,1,2,9999,2025-10-01T00:00:00Z,2025-10-02T00:00:00Z\n", 2, "h_m 9999.0 outside"),
    (HEADER + "A,1,2,3,2025-10-01T00:00:00,2025-10-02T00:00:00Z\n", 2, "must be ISO 8601 UTC ending in Z"),
    (HEADER + "A,1,2,3,2025-10-02T00:00:00Z,2025-10-01T00:00:00Z\n", 2, "latest_utc is before earliest_utc"),
    (HEADER + "A,1,2,3,2025-10-01T00:00:00Z,2025-10-02T00:00:00Z\nA,1,2,3,2025-10-01T00:00:00Z,2025-10-02T00:00:00Z\n",
     3, "already used on line 2"),
    ("# only a comment\n", 0, "no header line"),
])
def test_request_file_errors_name_file_and_line(body, line, msg):
    from pipeline.ingest.base import IngestError
    from pipeline.ingest.targets import parse_targets

    with pytest.raises(IngestError, match=msg) as exc:
        parse_targets(body.encode(), "req.csv")
    assert exc.value.file == "req.csv" and exc.value.line == line
