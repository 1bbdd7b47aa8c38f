"""GLAS roll (ops/roll.py) against an independent geometric computation written here from first principles.

Independent path: for each epoch the boresight is parametrized by β (DESIGN.md: b = cos β · n − sin β · Y_o,
with n the geodetic nadir found here by Bowring's iteration, not ERFA), the ray ρ + d·b is intersected with
the ellipsoid-plus-topography surface by a secant iteration on the geodetic height, the intersection's
signed cross-track distance to the reference track (a scipy CubicSpline of the track in time, closest point
by Newton) is computed, and β is found by bisection where that distance is zero. No interpolation-by-pointer,
no moving window, no atan2 of c*.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from ops import timescales as ts
from ops.roll import ARCSEC_PER_RAD, STATUS_NO_TRACK, STATUS_OK, roll_profile
from ops.scenarios import glas_scenario

A = 6378137.0
F = 1 / 298.257223563
E2 = F * (2 - F)


def topo_m(lat_deg, lon_deg):
    """Smooth ice-sheet-like topography: 3 km domes over both polar caps plus a gentle ±400 m wave."""
    lat, lon = np.deg2rad(lat_deg), np.deg2rad(lon_deg)
    return (3000.0 * np.exp(-((np.abs(lat_deg) - 80.0) / 9.0) ** 2)
            + 400.0 * np.cos(lat) * np.sin(3 * lon) * np.cos(2 * lat))


def geodetic_bowring(p):
    """Geodetic lat, lon (rad), h (m) by fixed-point iteration on the latitude (Bowring 1976 form)."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    r_xy = np.hypot(x, y)
    lat = np.arctan2(z, r_xy * (1 - E2))
    for _ in range(6):
        nrad = A / np.sqrt(1 - E2 * np.sin(lat) ** 2)
        h = r_xy / np.cos(lat) - nrad
        lat = np.arctan2(z, r_xy * (1 - E2 * nrad / (nrad + h)))
    nrad = A / np.sqrt(1 - E2 * np.sin(lat) ** 2)
    h = r_xy / np.cos(lat) - nrad
    return lat, np.arctan2(y, x), h


def surface_height_residual(p):
    lat, lon, h = geodetic_bowring(p)
    return h - topo_m(np.rad2deg(lat), np.rad2deg(lon))


def ellipsoid_height_residual(p):
    return geodetic_bowring(p)[2]


def independent_roll(rho, vel, t_epoch, track_t, track_xyz, surface=surface_height_residual):
    """β (rad) per epoch, by the ray-surface intersection and bisection described in the module docstring
    (``surface``: the height residual whose zero is the surface hit; the WGS84 ellipsoid for a KML track)."""
    lat, lon, _ = geodetic_bowring(rho)
    n = -np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=1)
    vh = vel - np.sum(vel * n, axis=1)[:, None] * n           # horizontal part of the inertial velocity
    xo = vh / np.linalg.norm(vh, axis=1)[:, None]
    yo = np.cross(n, xo)
    spline = CubicSpline(track_t, track_xyz, axis=0)
    dspline = spline.derivative()

    def cross_track(beta):
        b = np.cos(beta)[:, None] * n - np.sin(beta)[:, None] * yo
        d0 = np.full(beta.size, 5.0e5)
        d1 = d0 + 1.0e5
        f0 = surface(rho + d0[:, None] * b)
        f1 = surface(rho + d1[:, None] * b)
        for _ in range(12):                                   # secant on the height along the ray
            d2 = d1 - f1 * (d1 - d0) / np.where(f1 != f0, f1 - f0, 1.0)
            d0, f0 = d1, f1
            d1 = d2
            f1 = surface(rho + d1[:, None] * b)
        p = rho + d1[:, None] * b
        # start at the track time of the epoch (the two orbits fly abeam within a second: a global nearest
        # neighbour would jump to where ascending and descending passes of other revs cross)
        s = t_epoch.astype(float).copy()
        for _ in range(6):                                    # closest point on the spline: Newton
            g, dg = spline(s), dspline(s)
            ddg = dspline.derivative()(s)
            num = np.sum((g - p) * dg, axis=1)
            den = np.sum(dg * dg, axis=1) + np.sum((g - p) * ddg, axis=1)
            s = s - num / den
        g, dg = spline(s), dspline(s)
        up = np.cross(dg, g)                                  # any side-normal, same side for all β
        return np.sum((p - g) * up, axis=1) / np.linalg.norm(up, axis=1)

    lo = np.full(rho.shape[0], -np.deg2rad(0.6))
    hi = np.full(rho.shape[0], np.deg2rad(0.6))
    flo = cross_track(lo)
    for _ in range(48):
        mid = 0.5 * (lo + hi)
        fm = cross_track(mid)
        same = np.sign(fm) == np.sign(flo)
        lo, flo = np.where(same, mid, lo), np.where(same, fm, flo)
        hi = np.where(same, hi, mid)
    return 0.5 * (lo + hi)


@pytest.fixture(scope="module")
def scenario():
    t0, _ = ts.utc_day_bounds_tt_s("2025-10-01")
    return glas_scenario(t0, 86400.0, 1.0, topography=topo_m)


def test_roll_matches_independent_ray_intersection_full_day(scenario):
    sc = scenario
    rp = roll_profile(sc.t_tt_s, sc.r_cur_gcrf_m, sc.v_cur_gcrf_mps, sc.track_itrf_m,
                      gcrf_to_itrf=sc.gcrf_to_itrf)
    assert np.all(rp.status == STATUS_OK)
    r = rp.roll_arcsec
    zc = np.flatnonzero(np.sign(r[1:]) != np.sign(r[:-1]))
    assert zc.size >= 20, "the scenario crosses the reference track ~2x per rev"
    # a sample over the whole day plus every second within ±30 s of every crossover
    pick = set(range(0, sc.t_tt_s.size, 97))
    for z in zc:
        pick.update(range(max(z - 30, 0), min(z + 31, sc.t_tt_s.size)))
    k = np.array(sorted(pick))
    rho = np.einsum("nij,nj->ni", sc.gcrf_to_itrf[k], sc.r_cur_gcrf_m[k])
    vel = np.einsum("nij,nj->ni", sc.gcrf_to_itrf[k], sc.v_cur_gcrf_mps[k])
    tt = sc.t_tt_s - sc.t_tt_s[0]
    beta = independent_roll(rho, vel, tt[k], tt, sc.track_itrf_m) * ARCSEC_PER_RAD
    d = r[k] - beta
    near = np.isin(k, np.concatenate([np.arange(z - 30, z + 31) for z in zc]))
    print(f"\nroll vs independent ray/ellipsoid+topography intersection: {k.size} epochs, "
          f"max |diff| {np.max(np.abs(d)):.2e} arcsec (crossover windows {np.max(np.abs(d[near])):.2e}), "
          f"roll range {np.nanmin(r):.1f}..{np.nanmax(r):.1f} arcsec, {zc.size} crossovers, "
          f"target h up to {np.nanmax(rp.target_h_m):.0f} m, propagation {sc.force}")
    # issue 4 acceptance was 0.05 arcsec (0.15 m on the ground from 590 km); measured 4.44e-7 arcsec
    # everywhere incl. the crossovers (two intersection solvers converged to float64): limit 1e-6 arcsec
    assert np.max(np.abs(d)) < 1e-6
    # the topography matters: ignoring it would shift the roll by far more than the tolerance
    assert np.nanmax(rp.target_h_m) > 2500.0


def test_sign_rule_positive_roll_tilts_toward_minus_y(scenario):
    sc = scenario
    k = np.arange(0, sc.t_tt_s.size, 600)
    rp = roll_profile(sc.t_tt_s[k], sc.r_cur_gcrf_m[k], sc.v_cur_gcrf_mps[k], sc.track_itrf_m,
                      gcrf_to_itrf=sc.gcrf_to_itrf[k])
    rho = np.einsum("nij,nj->ni", sc.gcrf_to_itrf[k], sc.r_cur_gcrf_m[k])
    vel = np.einsum("nij,nj->ni", sc.gcrf_to_itrf[k], sc.v_cur_gcrf_mps[k])
    lat, lon, _ = geodetic_bowring(rho)
    n = -np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=1)
    vh = np.cross(np.cross(n, vel), n)                        # memo eq. 1
    H = np.cross(n, vh)                                       # memo eq. 5
    product = -np.sum((rp.target_itrf_m - rho) * H, axis=1)   # memo eq. 6
    ok = np.abs(rp.roll_arcsec) > 1.0
    assert np.all(np.sign(product[ok]) == np.sign(rp.roll_arcsec[ok]))   # memo eq. 7


def test_epochs_beyond_the_track_are_flagged_not_extrapolated(scenario):
    sc = scenario
    part = slice(20000, 30000)
    rp = roll_profile(sc.t_tt_s[19000:31000], sc.r_cur_gcrf_m[19000:31000], sc.v_cur_gcrf_mps[19000:31000],
                      sc.track_itrf_m[part], gcrf_to_itrf=sc.gcrf_to_itrf[19000:31000])
    st = rp.status
    # before the track starts the satellite is behind its first point, after its end past its last:
    # no_track, or roll_limit when re-acquisition finds only a far rev of the track; never a roll.
    # (Re-acquisition may later lock onto another rev where revs converge near the poles within the
    # 5 deg limit — a track must cover the epochs; that case is not asserted.)
    assert np.all(st[:995] != STATUS_OK) and np.any(st[:995] == STATUS_NO_TRACK)
    assert np.all(st[11000:11100] == STATUS_NO_TRACK)
    assert np.all(st[1005:10995] == STATUS_OK)
    assert np.all(np.isnan(rp.roll_arcsec[st != STATUS_OK]))


def test_time_tags_keep_the_window_on_the_pass_being_flown(scenario):
    """ops.roll.roll_profile with ``track_epoch_tt_s``: the window is (re-)acquired only among points
    tagged within 1500 s of the epoch. Seen on the demo backfill's 2025-10-22 at 86° latitude: the pass
    flown a day later was 0.01 km nearer than the right one and the first 7 minutes pointed 5° off.
    Here the decoy is the satellite's own nadir track tagged one day later (nearer than any reference
    point): untagged, the acquisition takes it (roll ~0); tagged, the profile is the reference-only
    profile to 1e-6 arcsec (the same arithmetic on the same points)."""
    from ops.geodesy import ecef_to_geodetic, geodetic_to_ecef

    sc = scenario
    k = slice(0, 3000)
    t, r, v, m = sc.t_tt_s[k], sc.r_cur_gcrf_m[k], sc.v_cur_gcrf_mps[k], sc.gcrf_to_itrf[k]
    true_xyz, true_t = sc.track_itrf_m[:3200], sc.t_tt_s[:3200]
    lat, lon, _ = ecef_to_geodetic(np.einsum("nij,nj->ni", sc.gcrf_to_itrf[:3200], sc.r_cur_gcrf_m[:3200]))
    decoy = geodetic_to_ecef(lat, lon, np.zeros_like(lat))
    xyz = np.concatenate([true_xyz, decoy])
    tags = np.concatenate([true_t, true_t + 86400.0])
    ref = roll_profile(t, r, v, true_xyz, gcrf_to_itrf=m)
    fooled = roll_profile(t, r, v, xyz, gcrf_to_itrf=m)
    held = roll_profile(t, r, v, xyz, gcrf_to_itrf=m, track_epoch_tt_s=tags)
    assert np.all(ref.status == STATUS_OK) and np.nanmax(np.abs(ref.roll_arcsec)) > 50.0
    assert np.nanmax(np.abs(fooled.roll_arcsec)) < 1.0          # the hazard: it points at the decoy
    assert np.all(held.status == STATUS_OK)
    assert np.max(np.abs(held.roll_arcsec - ref.roll_arcsec)) < 1e-6


def test_topography_grid_reader_and_interpolation(tmp_path):
    from pipeline.ingest.base import IngestError
    from pipeline.topography import parse_esri_ascii, read_topography
    from ops.topography import apply_topography

    # a bilinear function h = 100 + 20 lat + 3 lon is reproduced exactly by bilinear interpolation
    lats = np.arange(60.0, 90.1, 1.0)           # cell centres, south to north
    lons = np.arange(-180.0, 180.0, 2.0)
    rows = [" ".join(f"{100 + 20 * la + 3 * lo:.3f}" for lo in lons) for la in lats[::-1]]
    text = (f"ncols {lons.size}\nnrows {lats.size}\nxllcenter -180\nyllcenter 60\ncellsize 1\n"
            .replace("cellsize 1", "dx 2\ndy 1") + "NODATA_value -9999\n" + "\n".join(rows) + "\n")
    f = tmp_path / "g.asc"
    f.write_text(text)
    g = read_topography(f)
    assert g.global_lon
    q_lat = np.array([60.0, 70.25, 89.5, 75.0])
    q_lon = np.array([-180.0, 10.5, 176.9, 170.0])    # 170.0 -> inside; 176.9 wraps to -180 cell
    h = g.height_m(q_lat, q_lon)
    expect = 100 + 20 * q_lat + 3 * q_lon
    # exact inside the grid (1 mm: the 3-decimal text); across the 178..-180 wrap the linear-in-lon
    # function jumps, so only the non-wrapping points are compared exactly
    assert np.allclose(h[[0, 1, 3]], expect[[0, 1, 3]], atol=1e-3)
    assert np.isnan(g.height_m(np.array([59.0]), np.array([0.0])))[0]      # south of the grid
    hh, xyz = apply_topography(np.array([50.0, 70.25]), np.array([0.0, 10.5]), np.array([5.0, 0.0]), g)
    assert hh[0] == 5.0 and abs(hh[1] - (100 + 20 * 70.25 + 3 * 10.5)) < 1e-3 and xyz.shape == (2, 3)
    bad = text.replace(rows[3], rows[3] + " 1.0")
    with pytest.raises(IngestError) as ei:
        parse_esri_ascii(bad, "bad.asc")
    assert ei.value.line == 11 and "values" in ei.value.reason
    with pytest.raises(IngestError, match="ncols"):
        parse_esri_ascii("nrows 3\n", "x.asc")


def test_roll_is_about_the_attitude_orbit_frame_x_axis(scenario):
    """The roll plane of ops.roll is the orbit frame the attitude part builds (ops.attitude: X_o, Y_o, Z_o
    from GCRF r, v and the geodetic nadir): the same axes to rounding, and the boresight
    cos β · Z_o − sin β · Y_o of that frame with our β points at our target g* (DESIGN.md sign rule)."""
    from ops.attitude import orbit_frame_dcm
    from ops.roll import roll_geometry

    sc = scenario
    k = np.arange(0, sc.t_tt_s.size, 300)
    m = sc.gcrf_to_itrf[k]
    geo = roll_geometry(sc.t_tt_s[k], sc.r_cur_gcrf_m[k], sc.v_cur_gcrf_mps[k], m)
    dcm = orbit_frame_dcm(sc.t_tt_s[k], sc.r_cur_gcrf_m[k], sc.v_cur_gcrf_mps[k], m)   # rows in GCRF
    to_itrf = lambda a: np.einsum("nij,nj->ni", m, a)                                   # noqa: E731
    for row, ours in ((0, geo.x_o), (1, geo.y_o), (2, geo.n)):
        assert np.max(np.abs(to_itrf(dcm[:, row]) - ours)) < 1e-12
    rp = roll_profile(sc.t_tt_s[k], sc.r_cur_gcrf_m[k], sc.v_cur_gcrf_mps[k], sc.track_itrf_m, gcrf_to_itrf=m)
    b = np.deg2rad(rp.roll_arcsec / 3600.0)
    bore = to_itrf(np.cos(b)[:, None] * dcm[:, 2] - np.sin(b)[:, None] * dcm[:, 1])
    c = rp.target_itrf_m - geo.rho_m
    miss = np.linalg.norm(np.cross(bore, c / np.linalg.norm(c, axis=1)[:, None]), axis=1)
    # angle between the boresight and the target direction: 1e-9 rad = 0.2 marcsec (rounding)
    assert np.max(miss) < 1e-9


def test_real_kml_track_rolls_up_to_its_last_vertex(data_dir, tmp_path, capsys):
    """Issue 17: ``rgtops roll profile`` on the real ICESat-2 RGT 0001 KML (cycle 33, 5656 vertices one
    second apart, time tags every 60th, the last tag 15 s before the final vertex) with an orbit 480 km up
    and 800 m west of it, at 1 s. Every epoch whose roll plane meets the track between its first and
    last vertex — decided here from a sign change of (g − ρ)·V̂_h between consecutive vertices — must carry a roll, and
    that roll must match the independent ray/ellipsoid intersection of :func:`independent_roll` within
    0.05 arcsec (0.12 m across track from 480 km), including the last 20 s before the final vertex."""
    import csv
    import io

    from pipeline.cli import main
    from pipeline.cli.cmd_roll import read_reference_files
    from pipeline.stages.roll_profile import track_points
    from products.ccsds.oem import write_oem

    kml = data_dir / "reftrack" / "IS2_RGT_0001_cycle33_12-Sep-2026.kml"
    xyz, lat, lon, h, et = track_points(read_reference_files([str(kml)]))
    tagged = np.flatnonzero(np.isfinite(et))
    assert xyz.shape[0] == 5656 and tagged[-1] == 5640 and np.all(h == 0.0)
    tv = et[0] + np.arange(xyz.shape[0], dtype=float)        # one vertex a second: the tags say so
    assert np.allclose(tv[tagged], et[tagged], atol=1e-6)
    la, lo = np.deg2rad(lat), np.deg2rad(lon)
    up = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], axis=1)
    east = np.stack([-np.sin(lo), np.cos(lo), np.zeros_like(lo)], axis=1)
    r_itrf = xyz + 480e3 * up - 800.0 * east
    v_itrf = CubicSpline(tv, r_itrf, axis=0).derivative()(tv)
    from ops import frames
    r_g, v_g = frames.transform_state(tv, r_itrf, v_itrf, "ITRF", "GCRF")
    write_oem(tmp_path / "west.oem", "SAT", "X", "GCRF", tv, r_g, v_g, creation_date="2026-09-12T00:00:00")
    assert main(["roll", "profile", "--ephemeris", str(tmp_path / "west.oem"), "--reference", str(kml),
                 "--step-s", "1", "--format", "csv"]) == 0
    rows = list(csv.reader(io.StringIO(capsys.readouterr().out)))[1:]
    assert len(rows) == tv.size
    roll = np.array([float(r[1]) if r[1] else np.nan for r in rows])
    # independent: inertial velocity in Earth-fixed axes = v_ITRF + ω × r (nominal ω; LOD and the
    # precession-nutation rate change its direction by < 1e-8 rad, nothing at 0.05 arcsec)
    vel = v_itrf + np.cross([0.0, 0.0, 7.292115e-5], r_itrf)
    blat, blon, _ = geodetic_bowring(r_itrf)
    n = -np.stack([np.cos(blat) * np.cos(blon), np.cos(blat) * np.sin(blon), np.sin(blat)], axis=1)
    vh = vel - np.sum(vel * n, axis=1)[:, None] * n
    xh = vh / np.linalg.norm(vh, axis=1)[:, None]
    # pointer (g − ρ)·V̂_h of the vertices within ±10 of each epoch's (the track is a whole rev: only the
    # local part can meet the roll plane); the plane crosses the track where it changes sign
    idx = np.clip(np.arange(tv.size)[:, None] + np.arange(-10, 11)[None, :], 0, tv.size - 1)
    ptr = np.einsum("nkj,nj->nk", xyz[idx] - r_itrf[:, None, :], xh)
    crosses = np.any((ptr[:, :-1] <= 0.0) & (ptr[:, 1:] > 0.0) & (idx[:, 1:] > idx[:, :-1]), axis=1)
    assert crosses.sum() >= tv.size - 2
    # the independent roll at every 7th epoch and every epoch of the first and last 30 s (test time)
    pick = np.zeros(tv.size, bool)
    pick[::7] = pick[:30] = pick[-30:] = True
    k = np.flatnonzero(crosses & pick)
    beta = np.full(tv.size, np.nan)
    beta[k] = independent_roll(r_itrf[k], vel[k], tv[k] - tv[0], tv - tv[0], xyz,
                               ellipsoid_height_residual) * ARCSEC_PER_RAD
    d = roll[k] - beta[k]
    end = k[tv[k] >= tv[-1] - 20.0]
    print(f"\nRGT 0001 KML, orbit 800 m west: {np.isfinite(roll).sum()}/{roll.size} epochs with roll, "
          f"{crosses.sum()} whose roll plane crosses the track ({k.size} compared); roll {np.nanmin(roll):.1f}..{np.nanmax(roll):.1f}"
          f" arcsec; vs ray/ellipsoid max |diff| {np.max(np.abs(d)):.2e} arcsec, last 20 s "
          f"{np.max(np.abs(roll[end] - beta[end])):.2e} arcsec ({end.size} epochs, last roll at "
          f"{rows[k[-1]][0]} = {roll[k[-1]]:.3f} arcsec)")
    assert np.all(np.isfinite(roll[crosses]))        # a roll at every epoch the plane crosses the track
    assert np.all(np.isnan(roll[~crosses]))          # and none where it does not (no extrapolation)
    assert end.size >= 19
    assert np.max(np.abs(d)) < 0.05                  # issue acceptance
    # measured 1.3e-6 arcsec (3 µm across track): the product's chord-length Lagrange cubic and the
    # test's time-parametrized CubicSpline through the same 7 km-spaced vertices differ by that much
    assert np.max(np.abs(d)) < 3e-6


def test_track_window_keeps_the_untagged_vertices_at_both_ends(data_dir):
    """The day's time window on a tagged track (stage roll_profile, CLI roll profile) keeps the untagged
    vertices before the first tag and after the last tag of the same track (consecutive point_index): with
    the RGT 0001 KML's first tag removed (vertices 0-59 untagged) and a window covering the whole pass,
    every one of the 5656 vertices stays; a window ending 10 min into the pass keeps the untagged vertices
    up to the next tag beyond it."""
    import pyarrow as pa

    from pipeline.cli.cmd_roll import read_reference_files
    from pipeline.stages.roll_profile import TRACK_MARGIN_S, track_points

    ref = read_reference_files([str(data_dir / "reftrack" / "IS2_RGT_0001_cycle33_12-Sep-2026.kml")])
    xyz, _lat, _lon, _h, et = track_points(ref)
    assert xyz.shape[0] == 5656
    t_first, t_last = et[0], et[5640]
    col = ref.column("epoch_tt_s").to_numpy(zero_copy_only=False).astype(float)
    col = np.where(np.isclose(col, t_first), np.nan, col)          # vertex 0 loses its tag
    ref2 = ref.set_column(ref.schema.get_field_index("epoch_tt_s"), "epoch_tt_s", pa.array(col))
    xyz2, *_ , et2 = track_points(ref2, (t_first, t_last + 15.0))
    assert xyz2.shape[0] == 5656 and np.array_equal(xyz2, xyz)
    assert np.all(np.isnan(et2[:60])) and np.all(np.isnan(et2[5641:]))
    # a window whose margin ends between two tags (vertices 600 and 660): the untagged run after vertex 600,
    # not the next tag; and a point_index gap (a row read_track filtered out) ends the run too
    xyz3, *_, et3 = track_points(ref, (t_first - TRACK_MARGIN_S, t_first + 600.0 - TRACK_MARGIN_S + 30.0))
    assert xyz3.shape[0] == 660 and np.isnan(et3[-1]) and et3[-60] == et[600]
    xyz4, *_ = track_points(ref.filter(pa.array(np.arange(ref.num_rows) != 630)),
                            (t_first - TRACK_MARGIN_S, t_first + 600.0 - TRACK_MARGIN_S + 30.0))
    assert xyz4.shape[0] == 630
