"""Node crossings and ground-track error (ops.nodes, ops.interpolation).

- Interpolation: Hermite and Lagrange reproduce an analytic Kepler orbit sampled at 60 s.
- Orekit: an Orekit-propagated J2 orbit (Orekit's own numerical propagator, its ephemeris sampled at
  60 s) — our node epochs vs Orekit's NodeDetector events < 1 ms, longitudes < 1e-6 deg.
- Real data: the Sentinel-3A DORIS SP3 (IDS/CNES, 9.1 days at 60 s): one node per half revolution with
  no gaps, 14+ ascending nodes per day, and the node longitudes follow the 27-day / 385-revolution
  repeat grid (DLONG = 360·27/385 deg) within a few km, the way a controlled repeat orbit must.
"""
from __future__ import annotations

import numpy as np
import pytest

from ops import timescales
from ops.geodesy import WGS84_A_M
from ops.interpolation import hermite, hermite_reference, lagrange, lagrange_reference
from ops.nodes import find_nodes, ground_track_error

S3A = "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"


def _kepler(t, a=7.0e6, inc=np.radians(98.0)):
    mu = 3.986004418e14
    n = np.sqrt(mu / a ** 3)
    c, s = np.cos(n * t), np.sin(n * t)
    r = a * np.stack([c, s * np.cos(inc), s * np.sin(inc)], axis=1)
    v = a * n * np.stack([-s, c * np.cos(inc), c * np.sin(inc)], axis=1)
    return r, v


def test_interpolation_against_analytic_kepler_orbit():
    t = np.arange(0.0, 7200.0, 60.0)
    r, v = _kepler(t)
    tq = np.linspace(t[0], t[-1], 3001)
    rq, vq = _kepler(tq)
    rh, vh = hermite(t, r, v, tq, 6)
    rl, vl = lagrange(t, r, tq, 11)
    eh, el = np.abs(rh - rq).max(), np.abs(rl - rq).max()
    print(f"Hermite 6-point: {eh:.2e} m, {np.abs(vh - vq).max():.2e} m/s; Lagrange order 10: {el:.2e} m")
    # 60 s LEO sampling: a degree-11 Hermite or order-10 Lagrange is exact to far below 1 mm (1e-4 m
    # keeps ~1000x margin over the measured 1e-8 m while catching any wrong basis function)
    assert eh < 1e-4 and el < 1e-4
    assert np.abs(vh - vq).max() < 1e-6 and np.abs(vl - vq).max() < 1e-6
    # fast Newton-form path vs the plain Lagrange-basis reference path: same polynomial, round-off only
    rh2, vh2 = hermite_reference(t, r, v, tq, 6)
    rl2, vl2 = lagrange_reference(t, r, tq, 11)
    print(f"fast vs reference: Hermite {np.abs(rh - rh2).max():.1e} m, Lagrange {np.abs(rl - rl2).max():.1e} m")
    assert np.abs(rh - rh2).max() < 1e-6 and np.abs(rl - rl2).max() < 1e-6
    assert np.abs(vh - vh2).max() < 1e-8 and np.abs(vl - vl2).max() < 1e-8
    with pytest.raises(ValueError, match="outside"):
        hermite(t, r, v, np.array([t[-1] + 1.0]))


def test_ground_track_error_conventions():
    # grid lon_k = lon_ref - k*DLONG; a node 0.01 deg east of its grid point is +0.01 deg, +1113 m east
    dlong = 24.0
    rev = np.array([0, 1, 2, 4])
    lon = np.array([10.0, 10.0 - dlong + 0.01, 10.0 - 2 * dlong + 0.03, 10.0 - 4 * dlong - 0.02])
    g = ground_track_error(lon, rev, 10.0, dlong)
    assert np.allclose(g.error_deg, [0.0, 0.01, 0.03, -0.02], atol=1e-12)
    assert np.allclose(g.error_m, np.radians([0.0, 0.01, 0.03, -0.02]) * WGS84_A_M)
    assert np.isnan(g.rel_error_deg[0]) and np.isnan(g.rel_error_deg[3])   # no previous rev / gap
    assert np.allclose(g.rel_error_deg[1:3], [0.01, 0.02], atol=1e-12)
    # wrap through the antimeridian
    g2 = ground_track_error(np.array([-179.99]), np.array([1]), -179.99 + dlong + 360.0, dlong)
    assert abs(g2.error_deg[0]) < 1e-9


@pytest.fixture(scope="module")
def s3a(data_dir):
    from pipeline.ingest.service import read_ephemeris_file

    return read_ephemeris_file(data_dir / S3A)


def test_sentinel3a_every_revolution_and_385_rev_repeat_grid(s3a):
    n = find_nodes(s3a.t_tt_s, s3a.r_gcrf_m, s3a.v_gcrf_mps)
    span_days = (s3a.t_tt_s[-1] - s3a.t_tt_s[0]) / 86400.0
    asc = n.ascending
    # alternating ascending/descending, no missing node
    assert np.all(asc[1:] != asc[:-1])
    t_asc = n.t_tt_s[asc]
    p = np.diff(t_asc)
    print(f"{len(n)} nodes in {span_days:.2f} days; {asc.sum() / span_days:.2f} ascending per day; "
          f"nodal period {p.min():.3f}..{p.max():.3f} s; altitude {n.alt_m.min() / 1e3:.1f}-"
          f"{n.alt_m.max() / 1e3:.1f} km; Newton iterations {n.iterations}")
    # Sentinel-3A: 385 revs in 27 days = 14.26 rev/day, P ~ 6059 s; any gap would double a period
    assert asc.sum() / span_days > 14.0
    assert p.max() - p.min() < 1.0
    assert np.all(np.diff(n.rev[asc]) == 1)
    # repeat grid: DLONG = 360*27/385 deg per rev (westward), reference = the first ascending node
    dlong = 360.0 * 27 / 385
    g = ground_track_error(n.lon_deg[asc], n.rev[asc], n.lon_deg[asc][0], dlong)
    print(f"385-rev grid error: {g.error_m.min():.0f} .. {g.error_m.max():.0f} m; "
          f"relative (mode 1) RMS {np.nanstd(g.rel_error_m):.1f} m")
    # Sentinel-3A's ground track is controlled to within +-1 km of its reference track at the equator,
    # so every node must sit within 1 km of the 385-rev grid (measured: a few hundred m); a DLONG off
    # by 0.001 deg would drift 130 revs x 111 m = 14 km over these 9 days
    assert np.abs(g.error_m).max() < 1000.0
    # Lagrange order 8 on positions alone agrees with Hermite to well under a microsecond / 1e-6 deg
    nl = find_nodes(s3a.t_tt_s, s3a.r_gcrf_m, None, method="lagrange")
    dt, dl = np.abs(nl.t_tt_s - n.t_tt_s).max(), np.abs(nl.lon_deg - n.lon_deg).max()
    print(f"Lagrange vs Hermite: {dt * 1e6:.2f} us, {dl:.2e} deg")
    assert dt < 1e-5 and dl < 1e-7


@pytest.mark.oracle
@pytest.mark.slow
@pytest.mark.xdist_group("orekit")
def test_nodes_against_orekit_node_detector():
    from oracle import orekit

    ok = orekit()
    from org.hipparchus.ode.nonstiff import DormandPrince853Integrator
    from org.orekit.forces.gravity import HolmesFeatherstoneAttractionModel
    from org.orekit.forces.gravity.potential import GravityFieldFactory
    from org.orekit.orbits import CartesianOrbit, OrbitType
    from org.orekit.propagation import SpacecraftState
    from org.orekit.propagation.events import EventsLogger, NodeDetector
    from org.orekit.propagation.events.handlers import ContinueOnEvent
    from org.orekit.propagation.numerical import NumericalPropagator

    from ops.elements import keplerian_to_cartesian

    provider = GravityFieldFactory.getNormalizedProvider(2, 0)
    mu = provider.getMu()
    t0 = float(timescales.utc_to_tt_s(np.array([np.datetime64("2018-12-25T00:00:00")]))[0])
    r0, v0 = keplerian_to_cartesian(6378137.0 + 590e3, 1.2e-3, np.radians(94.0), np.radians(30.0),
                                    np.radians(90.0), np.radians(10.0), mu)
    orbit = CartesianOrbit(ok.PVCoordinates(ok.Vector3D(*map(float, r0)), ok.Vector3D(*map(float, v0))),
                           ok.gcrf, ok.date(t0), mu)
    integ = DormandPrince853Integrator(1e-3, 300.0, 1e-9, 1e-12)
    prop = NumericalPropagator(integ)
    prop.setOrbitType(OrbitType.CARTESIAN)
    prop.setInitialState(SpacecraftState(orbit))
    prop.addForceModel(HolmesFeatherstoneAttractionModel(ok.itrf, provider))
    logger = EventsLogger()
    det = NodeDetector(orbit, ok.itrf).withThreshold(1e-7).withHandler(ContinueOnEvent())
    prop.addEventDetector(logger.monitorDetector(det))
    gen = prop.getEphemerisGenerator()
    prop.propagate(ok.date(t0 + 86400.0))
    eph = gen.getGeneratedEphemeris()
    t = t0 + np.arange(0.0, 86400.0 + 1, 60.0)
    r = np.empty((t.size, 3))
    v = np.empty((t.size, 3))
    for k, tk in enumerate(t):
        pv = eph.propagate(ok.date(float(tk))).getPVCoordinates(ok.gcrf)
        r[k], v[k] = ok.vec(pv.getPosition()), ok.vec(pv.getVelocity())
    ev_t, ev_lon, ev_up = [], [], []
    for e in logger.getLoggedEvents():
        st = e.getState()
        ev_t.append(float(st.getDate().durationFrom(ok.date(0.0))))
        p = ok.vec(st.getPVCoordinates(ok.itrf).getPosition())
        ev_lon.append(np.degrees(np.arctan2(p[1], p[0])))
        ev_up.append(bool(e.isIncreasing()))
    ev_t = np.array(ev_t)
    n = find_nodes(t, r, v)
    inside = (ev_t > t[0]) & (ev_t < t[-1])
    assert inside.sum() == len(n), (inside.sum(), len(n))
    dt = np.abs(n.t_tt_s - ev_t[inside])
    dlon = np.abs(((n.lon_deg - np.array(ev_lon)[inside]) + 180) % 360 - 180)
    assert np.array_equal(n.ascending, np.array(ev_up)[inside])
    print(f"{len(n)} nodes vs Orekit NodeDetector: max |dt| = {dt.max() * 1e6:.3f} us, "
          f"max |dlon| = {dlon.max():.2e} deg")
    # done-when (issue 3): < 1 ms and < 1e-6 deg; the frames agree to ~17 um (2 ns at 7.5 km/s)
    assert dt.max() < 1e-3
    assert dlon.max() < 1e-6
