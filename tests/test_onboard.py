"""The memo's on-board sparse-track study (seed 002) on the memo's scenario: every method against the dense
(1 Hz reference track) truth, for 10 s and 60 s stored spacing; the table is printed."""
from __future__ import annotations

import numpy as np
import pytest

from ops import onboard
from ops import timescales as ts
from ops.scenarios import glas_scenario


@pytest.fixture(scope="module")
def study():
    t0, _ = ts.utc_day_bounds_tt_s("2025-10-01")
    sc = glas_scenario(t0, 86400.0, 1.0)
    truth, rolls, table = onboard.onboard_study(sc.t_tt_s, sc.r_cur_gcrf_m, sc.v_cur_gcrf_mps, sc.t_tt_s,
                                                sc.track_itrf_m, sc.track_arglat_rad, sc.cur_arglat_rad,
                                                (10.0, 60.0), sc.gcrf_to_itrf)
    print("\nspacing  method                 max arcsec   rms arcsec  max near crossovers")
    for r in table:
        print(f"{r.spacing_s:5.0f} s  {r.method:22s} {r.max_error_arcsec:11.4f} {r.rms_error_arcsec:11.4f} "
              f"{r.max_error_crossover_arcsec:11.4f}")
    return truth, rolls, {(r.spacing_s, r.method): r for r in table}


def test_argument_of_latitude_60s_within_a_few_arcsec(study):
    _, _, tab = study
    r = tab[(60.0, "argument_of_latitude")]
    # issue 4: "within a few arcsec" (memo: ~1 arcsec with 1-minute points). Measured 0.314 arcsec (the
    # README's 0.31); limit 0.63 arcsec = 2x (about 2 m on the ground)
    assert r.max_error_arcsec < 0.63 and r.n_epochs > 86000


def test_methods_order_and_memo_findings(study):
    truth, rolls, tab = study
    # 10 s spacing: time, pointer and argument-of-latitude interpolation are sub-arcsec everywhere,
    # including the crossovers (memo, FORTRAN implementation with 10 s points)
    for m in ("time", "pointer", "argument_of_latitude", "linear_crossover"):
        assert tab[(10.0, m)].max_error_arcsec < 0.1, m
    # sparser is worse
    for m in ("time", "pointer", "argument_of_latitude"):
        assert tab[(60.0, m)].max_error_arcsec > tab[(10.0, m)].max_error_arcsec
    # memo: geodetic latitude as the first independent variable breaks down at extreme latitudes
    # (latitude stationary), while it is as good as the others near the crossovers
    g = tab[(60.0, "geodetic_latitude")]
    assert g.max_error_arcsec > 10 * tab[(60.0, "argument_of_latitude")].max_error_arcsec
    assert g.max_error_crossover_arcsec < 1.0


def test_linear_crossover_passes_through_zero(study):
    truth, rolls, _ = study
    lc = rolls[60.0]["linear_crossover"]
    zc = np.flatnonzero(np.sign(truth[1:]) * np.sign(truth[:-1]) < 0)
    assert zc.size > 10
    for z in zc[:5]:
        w = slice(z - 5, z + 6)
        # inside the |beta| < 50 arcsec window the profile is a straight line through zero on each side
        d2 = np.diff(lc[w], 2)
        assert np.max(np.abs(d2[:3])) < 1e-6 and np.max(np.abs(d2[-3:])) < 1e-6
