"""The GCRF → orbit-frame quaternion against Orekit (issue 5 acceptance: < 0.01 arcsec).

The reference is built in this test from Orekit pieces only: Orekit's GCRF → ITRF transformation
(IERS 2010, with the sub-daily tidal EOP terms), Orekit's WGS84 ``OneAxisEllipsoid`` for the geodetic
point and its ``getNadir()`` (the geodetic-nadir adaptation of a local orbital frame), the horizontal
velocity from the GCRF velocity, and Hipparchus' ``Rotation(matrix)`` for the quaternion (scalar first,
which DESIGN.md says gives the same numbers as our scalar-last ``q_O_GCRF``).
"""
from __future__ import annotations

import numpy as np
import pytest

from ops import attitude as A
from ops import timescales as ts
from kepler import kepler_states

MU = 3.986004418e14


@pytest.mark.xdist_group("orekit")
def test_orbit_frame_quaternion_vs_orekit():
    from oracle import orekit

    ok = orekit()
    from org.hipparchus.geometry.euclidean.threed import Rotation
    from org.orekit.bodies import OneAxisEllipsoid
    from org.orekit.utils import Constants

    earth = OneAxisEllipsoid(Constants.WGS84_EARTH_EQUATORIAL_RADIUS, Constants.WGS84_EARTH_FLATTENING, ok.itrf)
    t0 = float(ts.utc_to_tt_s(np.array([np.datetime64("2025-10-01T00:00:00", "ns")]))[0])
    t = t0 + np.arange(0.0, 86400.0, 86400.0 / 240)
    r, v = kepler_states(t)
    ours = A.quat_orbit_from_gcrf(t, r, v)
    # also the gridded Earth-orientation path used for many epochs: evaluate on a dense set containing t
    dense_t = np.sort(np.concatenate([t, t0 + np.arange(0.5, 86400.0, 97.3)]))
    dr, dv = kepler_states(dense_t)
    dense_q = A.quat_orbit_from_gcrf(dense_t, dr, dv)
    idx = np.searchsorted(dense_t, t)
    ref = np.empty_like(ours)
    for k, tk in enumerate(t):
        date = ok.date(tk)
        g2i = ok.gcrf.getTransformTo(ok.itrf, date)
        p_itrf = g2i.transformPosition(ok.Vector3D(*map(float, r[k])))
        gp = earth.transform(p_itrf, ok.itrf, date)
        n_gcrf = ok.vec(g2i.getInverse().transformVector(gp.getNadir()))
        vh = v[k] - np.dot(v[k], n_gcrf) * n_gcrf
        x = vh / np.linalg.norm(vh)
        y = np.cross(n_gcrf, x)
        rot = Rotation([x.tolist(), y.tolist(), n_gcrf.tolist()], 1e-13)
        ref[k] = [rot.getQ1(), rot.getQ2(), rot.getQ3(), rot.getQ0()]
    err = np.degrees(A.quat_angle_rad(ours, ref)) * 3600
    err_dense = np.degrees(A.quat_angle_rad(dense_q[idx], ref)) * 3600
    same_numbers = np.abs(np.abs(np.sum(ours * ref, axis=1)) - 1).max()
    print(f"\nq_O_GCRF vs Orekit (geodetic nadir, IERS 2010 ITRF): max {err.max():.2e} arcsec "
          f"(direct), {err_dense.max():.2e} arcsec (gridded EOP path, {dense_t.size} epochs); "
          f"|q·q_ref| - 1 max {same_numbers:.1e}")
    # issue 5 acceptance was 0.01 arcsec; measured 2.16e-6 arcsec on both paths: limit 5e-6 (~2x)
    assert err.max() < 5e-6
    assert err_dense.max() < 5e-6
    assert same_numbers < 1e-12  # the same quaternion numbers (Orekit scalar first)
