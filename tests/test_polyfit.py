"""Roll polynomial sets on the memo's scenario (seed 002: 1 km west at the equator, inclination 0.03° lower,
20×20 EGM2008 propagation when ops.propagator is present): the GLAS 20 × 7th-order scheme, the adaptive
mode, GLAS Table 1 rows as loose references, and exactness of the basis machinery."""
from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import chebyshev as C

from ops import polyfit as pf
from ops import timescales as ts
from ops.roll import roll_profile
from ops.scenarios import glas_scenario


@pytest.fixture(scope="module")
def truth():
    t0, t1 = ts.utc_day_bounds_tt_s("2025-10-01")
    sc = glas_scenario(t0, 86400.0, 1.0)
    rp = roll_profile(sc.t_tt_s, sc.r_cur_gcrf_m, sc.v_cur_gcrf_mps, sc.track_itrf_m,
                      gcrf_to_itrf=sc.gcrf_to_itrf)
    assert np.all(np.isfinite(rp.roll_arcsec))
    return t0, t1, rp.t_tt_s[:-1], rp.roll_arcsec[:-1], sc.force


def test_glas_default_scheme_below_5_arcsec(truth):
    t0, t1, t, y, force = truth
    segs = pf.fit_fixed(t, y, t0, t1, segment_s=4320.0, order=7)
    mx, rms, n = pf.set_errors(segs, t, y)
    lsq = pf.fit_fixed(t, y, t0, t1, segment_s=4320.0, order=7, method="lsq")
    mx_lsq, rms_lsq, _ = pf.set_errors(lsq, t, y)
    ncoef = sum(s.order + 1 for s in segs)
    print(f"\nGLAS fixed scheme ({force}): {len(segs)} x order 7 = {ncoef} coefficients, 1 Hz truth "
          f"range {y.min():.0f}..{y.max():.0f} arcsec: max {mx:.3f} arcsec, rms {rms:.3f} (minimax fit); "
          f"least squares: max {mx_lsq:.3f}, rms {rms_lsq:.3f}")
    assert len(segs) == 20 and n == 86400 and ncoef == 160
    assert mx < 5.0          # GLAS requirement (memo: 20 sets of 7th order < 5 arcsec max deviation)
    assert mx <= mx_lsq      # the minimax fit is never worse in the max norm than least squares
    assert all(abs(s.max_error_arcsec - e) < 1e-9 for s, e in
               zip(segs, [np.nanmax(np.abs(pf.evaluate([s], t[(t >= s.start_tt_s) & (t < s.end_tt_s)])
                                           - y[(t >= s.start_tt_s) & (t < s.end_tt_s)])) for s in segs]))


@pytest.mark.slow
def test_adaptive_below_1_arcsec_with_coefficient_count(truth):
    t0, t1, t, y, force = truth
    ar = pf.fit_adaptive(t, y, tolerance_arcsec=1.0, end_tt_s=t1)
    mx, rms, n = pf.set_errors(ar.segments, t, y)
    print(f"\nadaptive (tol 1 arcsec): order {ar.order}, {len(ar.segments)} segments, "
          f"{ar.n_coefficients} coefficients (fixed GLAS scheme: 160 at ~3 arcsec); max {mx:.3f}, rms {rms:.3f}; "
          f"coefficients by order tried: {ar.tried}")
    assert mx < 1.0 and n == 86400
    assert ar.segments[0].start_tt_s == t0 and abs(ar.segments[-1].end_tt_s - t1) < 1e-6
    ends = [s.end_tt_s for s in ar.segments[:-1]]
    assert np.allclose(ends, [s.start_tt_s for s in ar.segments[1:]], atol=0)   # consecutive
    # at the GLAS tolerance the adaptive set is smaller than the fixed scheme's 160 coefficients
    ar5 = pf.fit_adaptive(t, y, tolerance_arcsec=5.0, end_tt_s=t1)
    print(f"adaptive (tol 5 arcsec): order {ar5.order}, {len(ar5.segments)} segments, {ar5.n_coefficients} "
          f"coefficients, max {pf.set_errors(ar5.segments, t, y)[0]:.3f}")
    assert ar5.n_coefficients < 160 and pf.set_errors(ar5.segments, t, y)[0] < 5.0


# GLAS Table 1 (seed 002; reference/seed_tables.md): one least-squares polynomial over N orbits.
# Loose reference: the memo's scenario differs in detail (50×50 field, ~600 km, "nearly 2 km" high-latitude
# separation where our 0.03° gives ~3.3 km), so the rows where the fit error is dominated by the
# once-per-rev signal are compared within a factor 5 in RMS; the rest only by the memo's conclusion.
TABLE1 = [  # (order, orbits, rms arcsec, max arcsec, row)
    (9, 1, 0.3, 0.6, "row 1"), (9, 2, 10.7, 21.0, "row 2"), (13, 4, 124.3, 220.0, "row 5"),
    (14, 4, 72.0, 115.0, "row 8")]


def test_glas_table1_rows_loosely(truth):
    t0, t1, t, y, _ = truth
    period_s = 2 * np.pi * np.sqrt((6378137.0 + 590e3) ** 3 / 3.986004418e14)
    for order, orbits, rms_memo, max_memo, row in TABLE1:
        s = pf.fit_segment(t, y, t0, orbits * period_s, order, method="lsq")
        print(f"Table 1 {row}: order {order}, {orbits} orbit(s): rms {s.rms_error_arcsec:.2f} (memo {rms_memo}), "
              f"max {s.max_error_arcsec:.2f} (memo {max_memo})")
        assert rms_memo / 5 < s.rms_error_arcsec < rms_memo * 5
    # memo's conclusion from Table 1: one polynomial cannot describe 24 h to 5 arcsec (order 25 here)
    s = pf.fit_segment(t, y, t0, t1 - t0, 25, method="lsq")
    assert s.max_error_arcsec > 5.0
    # and at fixed order the error grows with the span (Table 1 rows 3-5)
    e = [pf.fit_segment(t, y, t0, k * period_s, 13, method="lsq").rms_error_arcsec for k in (2, 3, 4)]
    assert e[0] < e[1] < e[2]


@pytest.mark.parametrize("basis", pf.BASES)
def test_basis_reproduces_an_exact_polynomial(basis):
    # a degree-7 polynomial sampled at 1 Hz over 1.2 h is fitted back exactly (to rounding) in either basis
    t = np.arange(0.0, 4320.0)
    ref = np.array([120.0, -800.0, 35.0, 12.0, -3.0, 0.5, 0.25, -0.125])
    y = C.chebval(2 * t / 4320.0 - 1, ref)
    s = pf.fit_segment(t, y, 0.0, 4320.0, 7, basis=basis)
    assert s.max_error_arcsec < 1e-9    # arcsec; rounding of ~1e3 arcsec values is ~1e-13
    if basis == "CHEBYSHEV":
        assert np.allclose(s.coefs, ref, atol=1e-9)
    else:
        assert np.allclose(s.coefs, C.cheb2poly(ref), atol=1e-9)
