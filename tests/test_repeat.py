"""Repeat-orbit design (ops/repeat.py) against TMLA Table 5 and eq. 4 (seed_tables.md) and real
Sentinel-3A orbit data."""
import math

import numpy as np
import pytest

from ops import repeat as rp


@pytest.fixture(scope="module")
def candidates_56():
    return rp.design_repeat(6000.0, 400.0, (300e3, 400e3), (50, 200))


@pytest.fixture(scope="module")
def candidates_58():
    return rp.design_repeat(6000.0, 200.0, (300e3, 400e3), (50, 200))


def _find(cands, revs, direction, days=None):
    out = [c for c in cands if c.revs == revs and c.direction == direction and (days is None or c.days == days)]
    assert len(out) == 1, out
    return out[0]


def test_table5_dlong_rows(candidates_56, candidates_58):
    # TMLA Table 5 (seed_tables.md): runs 6-9 (5.6 km), runs 3-5 (5.8 km), runs 1-2 (5.8 km, R = 142);
    # the DLONG column is printed to 1e-7 deg, so agreement within half a unit of the last digit.
    rows = [(candidates_56, 78, "westward", 23.0775680), (candidates_58, 78, "eastward", 23.0762551),
            (candidates_58, 142, "eastward", 22.8165345)]
    for cands, revs, direction, dl in rows:
        c = _find(cands, revs, direction)
        print(f"R={revs} {direction} k={c.days}: DLONG {c.dlong_deg:.9f} vs Table 5 {dl:.7f} "
              f"(diff {c.dlong_deg - dl:+.2e} deg), mean SMA {c.mean_sma_m / 1e3:.3f} km")
        assert abs(c.dlong_deg - dl) < 0.5e-7


def test_n_min(candidates_56, candidates_58):
    # TMLA eq. 4 and section 5: 3579 orbits / 7157 crossings (5.6 km), 3455 / 6910 (5.8 km)
    c56 = _find(candidates_56, 78, "westward")
    c58 = _find(candidates_58, 78, "eastward")
    assert (c56.n_min_orbits, c56.n_min_crossings) == (3579, 7157)
    assert (c58.n_min_orbits, c58.n_min_crossings) == (3455, 6910)


def test_mean_sma_vs_tmla_figure14(candidates_58):
    # TMLA Figure 14: the mean SMA paired with runs 3-4 (5.8 km, DLONG 23.0762551) is 6759.62 km.
    # The design solves the Sun-synchronous inclination (96.962 deg) where Table 5 flies 97.0116 deg:
    # measured 6759.524 km, 96 m below the figure, of which 92 m is that inclination difference
    # (test_meanmodel.test_repeat_design_path_is_meanmodel_at_equal_inclination) and 4 m the model.
    # Limit 0.2 km (2x).
    c = _find(candidates_58, 78, "eastward")
    print(f"mean SMA {c.mean_sma_m / 1e3:.3f} km vs Figure 14 6759.62 km")
    assert abs(c.mean_sma_m / 1e3 - 6759.62) < 0.2


def test_sentinel3a_repeat_sma(data_dir):
    # Sentinel-3A flies a 385-revolution / 27-day repeat. The design SMA for DL = 360*27/385 must
    # match the real orbit's SMA (mean over 9 days of the osculating SMA from the IDS DORIS SP3).
    # Tolerance 100 m: J3/J4 and drag change the nodal period at the 1e-5 level (~70 m in SMA), the
    # orbit average of the osculating SMA differs from the mean SMA by O(J2^2).
    from pipeline.ingest.service import read_ephemeris_file
    e = read_ephemeris_file(data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3")
    r = np.linalg.norm(e.r_gcrf_m, axis=1)
    v = np.linalg.norm(e.v_gcrf_mps, axis=1)
    a_obs = np.mean(1.0 / (2.0 / r - v ** 2 / rp.MU_M3PS2))
    a_des = rp.sma_for_dlong_m(360.0 * 27 / 385)
    print(f"Sentinel-3A SMA: SP3 {a_obs / 1e3:.4f} km, design {a_des / 1e3:.4f} km, diff {a_des - a_obs:+.1f} m")
    assert abs(a_des - a_obs) < 100.0


def test_sun_synchronous_and_sensitivity():
    a = 6759.78e3
    i = rp.sun_sync_inclination_rad(a)
    # node rate equals the mean Sun's 360 deg per tropical year (definition)
    assert abs(rp.node_rate_radps(a, 0.0, i) - rp.SUN_SYNC_RATE_RADPS) < 1e-18
    # dDL/da (TMLA eq. 6 with dP/da = 3P/2a) vs a central difference of the full DL(a): they differ by
    # the a-dependence of Omega-dot and of the J2 part of the nodal period that eq. 6 neglects, about
    # 0.5 % (J2 (R/a)^2 ~ 1e-3 times the 7/2 power); 1 % tolerance.
    h = 2.0
    num = (rp.dlong_deg(a + h, 0.0, i) - rp.dlong_deg(a - h, 0.0, i)) / (2 * h)
    ana = rp.dlong_sensitivity_deg_per_m(a, 0.0, i)
    print(f"dDL/da: eq. 6 {ana * 1e3:.6e} deg/km, numerical {num * 1e3:.6e} deg/km")
    assert abs(num - ana) / ana < 1e-2
    # westward 5.6 km track: after R orbits the node is S west of k full turns (TMLA eq. 1a)
    dl = rp.dlong_for_repeat_deg(78, 5, 5600.0, "westward")
    assert abs(78 * dl - 1800.0 - math.degrees(5600.0 / rp.RE_TMLA_M)) < 1e-9


def test_ideal_efficiency_reported(candidates_56):
    # every candidate carries its ideal coverage at N_min; the unperturbed 78-rev westward 5.6 km track
    # tiles the equator to within a fraction of a percent (TMLA: "seldom obtained in exactly N_min")
    c = _find(candidates_56, 78, "westward")
    print(f"R=78 westward ideal coverage after 7157 crossings: {c.ideal_coverage_percent:.3f} %")
    assert 99.0 < c.ideal_coverage_percent <= 100.0
    assert all(0.0 <= x.efficiency <= 1.0 for x in candidates_56)
    assert all(math.gcd(x.revs, x.days) == 1 for x in candidates_56)
