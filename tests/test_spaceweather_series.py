"""ops.spaceweather: NRLMSISE-00 inputs from space_weather rows.

References: (1) the NRLMSISE-00 input definitions (Picone et al. 2002; the GTD7 header: F107 of the
previous day, F107A 81-day centred, AP(1..7)) applied by hand to lines of SW-All.csv quoted below;
(2) pymsis ``get_f107_ap`` — an independent implementation of the same conventions reading the same CSV —
at 400 random epochs. Values are the files' decimals (or means of eight integers), so agreement is
exact to 1e-9.
"""
from __future__ import annotations

import datetime as dt
import functools
import hashlib
import warnings

import numpy as np
import pyarrow as pa
import pytest

from ops.spaceweather import SpaceWeatherError, SpaceWeatherGapError, SpaceWeatherSeries
from pipeline.ingest import celestrak_sw, drao
from pipeline.ingest.base import SourceFile

EPS = 1e-9


def mjd(iso: str) -> float:
    return (np.datetime64(iso) - np.datetime64("1858-11-17T00:00")) / np.timedelta64(1, "D")


@functools.lru_cache(maxsize=None)
def _table(path):
    data = path.read_bytes()
    mod = drao if path.name == "fluxtable.txt" else celestrak_sw
    return mod.parse(data, SourceFile(path.name, str(path), hashlib.sha256(data).hexdigest())).tables["space_weather"]


@pytest.fixture(scope="module")
def sw_all(data_dir):
    return _table(data_dir / "flux" / "SW-All.csv")


def test_nrlmsise_inputs_at_a_known_epoch_equal_the_file_values(sw_all):
    """2025-03-22 13:30 UTC, from SW-All.csv lines 24644-24646:
    2025-03-20 ... AP 7,6,7,3,5,2,4,7 ...
    2025-03-21 ... AP 18,15,6,6,9,27,56,39, Ap 22, F10.7 obs 165.3
    2025-03-22 ... AP 67,48,15,9,22,27,22,27, Ap 30, F10.7 obs 177.9, obs Ctr81 170.1
    13:30 is in interval 5 (12-15 UT) of 2025-03-22."""
    s = SpaceWeatherSeries.from_table(sw_all)
    v = s.at_mjd_utc(mjd("2025-03-22T13:30"))
    assert abs(v.f107_prev_day_sfu - 165.3) < EPS      # previous day's observed F10.7
    assert abs(v.f107a_sfu - 170.1) < EPS              # 81-day centred, of the day itself
    assert v.ap_daily == 30
    expected = [30, 22, 9, 15, 48,
                (67 + 39 + 56 + 27 + 9 + 6 + 6 + 15) / 8,    # 12-33 h before: 8 intervals
                (18 + 7 + 4 + 2 + 5 + 3 + 7 + 6) / 8]        # 36-57 h before
    assert np.allclose(v.ap_3h, expected, rtol=0, atol=EPS), v.ap_3h
    assert v.status == "observed"
    # at 00:00 exactly the current interval is the first of the day
    v0 = s.at_mjd_utc(mjd("2025-03-22T00:00"))
    assert v0.ap_3h[1] == 67 and v0.ap_3h[2] == 39 and abs(v0.f107_prev_day_sfu - 165.3) < EPS


def test_agrees_with_pymsis_get_f107_ap_on_the_same_file(data_dir, sw_all):
    import pymsis.utils as pu   # pymsis is locked (uv.lock) and has use_space_weather_file
    s = SpaceWeatherSeries.from_table(sw_all)
    path = data_dir / "flux" / "SW-All.csv"
    rng = np.random.default_rng(7)
    t0, t1 = np.datetime64("1958-01-10T00:00"), np.datetime64("2025-03-23T00:00")
    span_min = int((t1 - t0) / np.timedelta64(1, "m"))
    epochs = t0 + rng.integers(0, span_min, 400).astype("timedelta64[m]")
    state = pu._SPACE_WEATHER                       # restored afterwards (the default file may not exist)
    saved = (state.path, state.data)
    pu.use_space_weather_file(str(path))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            f107, f107a, ap = pu.get_f107_ap(epochs)
    finally:
        state.path, state.data = saved
    worst = [0.0, 0.0, 0.0]
    n = 0
    for e, a, b, c in zip(epochs, f107, f107a, ap):
        v = s.at_mjd_utc(mjd(str(e)))
        if v.f107_prev_day_sfu > 400:   # pymsis replaces radio-burst values (> 400 sfu) by F10.7A
            continue
        worst[0] = max(worst[0], abs(v.f107_prev_day_sfu - a))
        worst[1] = max(worst[1], abs(v.f107a_sfu - b))
        worst[2] = max(worst[2], float(np.max(np.abs(v.ap_3h - c))))
        n += 1
    print(f"pymsis get_f107_ap vs ops.spaceweather at {n} epochs: max |dF10.7| {worst[0]:.3g} sfu, "
          f"|dF10.7A| {worst[1]:.3g} sfu, |d ap| {worst[2]:.3g}")
    assert n > 380
    assert max(worst) < EPS


def test_observed_rows_win_over_predicted_and_ties_go_to_the_latest_issue(data_dir, sw_all):
    """SW-All predicts 2025-03-24 (PRD, F10.7 171.1); SW-Last5Years observed it (156.0, line 1561). On
    2025-03-22 both are observed: the CSSI file (UPDATED 2026-07-01) is the later issue, so its Ctr81
    (167.5) is used, not the CSV's (170.1)."""
    both = pa.concat_tables([sw_all, _table(data_dir / "flux" / "SW-Last5Years.txt")])
    s = SpaceWeatherSeries.from_table(both)
    v = s.at_mjd_utc(mjd("2025-03-25T06:00"))
    assert abs(v.f107_prev_day_sfu - 156.0) < EPS and v.status == "observed"
    assert abs(s.at_mjd_utc(mjd("2025-03-22T12:00")).f107a_sfu - 167.5) < EPS
    only_csv = SpaceWeatherSeries.from_table(both, source="celestrak_csv")
    v = only_csv.at_mjd_utc(mjd("2025-03-25T06:00"))
    assert abs(v.f107_prev_day_sfu - 171.1) < EPS and v.status == "predicted_daily"


def test_predicted_daily_then_monthly_interpolated_and_status_counts(sw_all):
    """SW-All: PRD rows to 2025-05-07 (F10.7 176.8), PRM rows on 2025-06-01 (171.8, Ctr81 169.2) and
    2025-07-01 (168.1, Ctr81 169.7); monthly rows have no Ap, so ap_fallback supplies it."""
    s = SpaceWeatherSeries.from_table(sw_all, ap_fallback=12.0)
    v = s.at_mjd_utc(mjd("2025-06-16T12:00"))
    assert abs(v.f107_prev_day_sfu - (171.8 + (168.1 - 171.8) * 14 / 30)) < EPS
    assert abs(v.f107a_sfu - (169.2 + (169.7 - 169.2) * 15 / 30)) < EPS
    assert np.all(v.ap_3h == 12.0) and v.status == "predicted_monthly"
    # between the last daily row and the first monthly row: linear from 176.8 (05-07) to 171.8 (06-01)
    v = s.at_mjd_utc(mjd("2025-05-20T00:00"))
    assert abs(v.f107_prev_day_sfu - (176.8 + (171.8 - 176.8) * 12 / 25)) < EPS
    s.at_mjd_utc(mjd("2025-04-10T05:00"))
    s.at_mjd_utc(mjd("2024-04-10T05:00"))
    assert s.used_status == {"predicted_monthly": 2, "predicted_daily": 1, "observed": 1}
    assert "observed 1, predicted_daily 1, predicted_monthly 2" in s.status_note()
    # without a fallback the missing monthly Ap is an explicit error, not a zero
    with pytest.raises(SpaceWeatherGapError, match="Ap"):
        SpaceWeatherSeries.from_table(sw_all).at_mjd_utc(mjd("2025-06-16T12:00"))


def test_range_limits_are_explicit(sw_all):
    s = SpaceWeatherSeries.from_table(sw_all, ap_fallback=12.0)
    with pytest.raises(SpaceWeatherError, match="past the last space-weather row"):
        s.at_mjd_utc(mjd("2041-11-15T00:00"))
    v = s.at_mjd_utc(mjd("2041-11-15T00:00"), allow_extrapolation=True)
    assert v.status == "extrapolated" and abs(v.f107_prev_day_sfu - 69.8) < EPS  # last row: 2041-10-01 69.8
    with pytest.raises(SpaceWeatherError, match="before the space-weather series"):
        s.at_mjd_utc(mjd("1957-10-02T00:00"))
    c = SpaceWeatherSeries.constant(150.0, 140.0, 15.0)
    v = c.at_mjd_utc(mjd("1900-01-01T00:00"))
    assert (v.f107_prev_day_sfu, v.f107a_sfu, v.ap_daily, v.status) == (150.0, 140.0, 15.0, "constant")
    assert np.all(v.ap_3h == 15.0)


def test_drao_gaps_are_interpolated_and_missing_ap_is_a_clear_error(data_dir):
    """fluxtable.txt has no geomagnetic index and 12 missing days; its F10.7A is computed (centred 81-day
    mean of the daily values), the gaps are bridged and marked interpolated."""
    t = _table(data_dir / "flux" / "fluxtable.txt")
    with pytest.raises(SpaceWeatherGapError, match="Ap"):
        SpaceWeatherSeries.from_table(t).at_mjd_utc(mjd("2015-06-01T12:00"))
    s = SpaceWeatherSeries.from_table(t, ap_fallback=4.0)
    days = sorted(t.column("date_utc").to_pylist())
    gaps = [a + dt.timedelta(days=1) for a, b in zip(days, days[1:]) if (b - a).days > 1]
    assert len(gaps) >= 1
    g = gaps[len(gaps) // 2]
    v = s.at_mjd_utc(mjd(str(g + dt.timedelta(days=1)) + "T12:00"))   # previous day = the gap day
    assert v.status == "interpolated" and v.f107_prev_day_sfu > 0
    # F10.7A equals the mean of the 81 daily values around a day with no gap in its window
    day = dt.date(2015, 6, 1)
    vals = {r["date_utc"]: r["f107_obs_sfu"] for r in t.to_pylist()}
    win = [vals.get(day + dt.timedelta(days=k)) for k in range(-40, 41)]
    assert all(x is not None for x in win)
    assert abs(s.at_mjd_utc(mjd("2015-06-01T12:00")).f107a_sfu - float(np.mean(win))) < 1e-9


def test_builtin_series_covers_the_demo_dates_with_observed_values():
    from pipeline.spaceweather_io import builtin_series

    s = builtin_series()
    v = s.at_mjd_utc(mjd("2025-10-01T12:00"))
    assert v.status == "observed" and 50 < v.f107_prev_day_sfu < 400 and np.all(np.isfinite(v.ap_3h))
    # the CSSI monthly predictions carry Ap, so a far-future query needs no fallback
    v = s.at_mjd_utc(mjd("2030-01-15T00:00"))
    assert v.status == "predicted_monthly" and np.isfinite(v.ap_daily)


def test_load_series_picks_one_source_from_the_warehouse(data_dir, warehouse):
    from pipeline.spaceweather_io import choose_source, load_series, series_from_config

    t = pa.concat_tables([_table(data_dir / "flux" / "SW-All.csv"), _table(data_dir / "flux" / "fluxtable.txt")])
    warehouse.write("space_weather", t.filter(pa.compute.equal(t.column("year_start_utc"),
                                                               dt.date(2024, 1, 1))), date="2024-01-01")
    # DRAO's observed days end later in 2024, but it has no Ap: the CelesTrak CSV is chosen
    assert choose_source(warehouse.read("space_weather")) == "celestrak_csv"
    s = load_series(warehouse)
    assert s.sources == ("celestrak_csv",)
    assert load_series(warehouse, source="drao", ap_fallback=4.0).sources == ("drao",)
    with pytest.raises(ValueError, match="no space_weather rows of source"):
        load_series(warehouse, source="gfz")
    c = series_from_config({"space_weather": "constants", "f107_sfu": 100.0, "f107a_sfu": 90.0, "ap": 7.0})
    assert c.at_mjd_utc(0.0).ap_daily == 7.0


def test_array_queries_equal_scalar_queries(sw_all):
    """at_mjd_utc_array is the vectorised form of at_mjd_utc: same values and statuses at 600 epochs
    over observed, daily- and monthly-predicted and extrapolated days."""
    s1 = SpaceWeatherSeries.from_table(sw_all, ap_fallback=12.0)
    s2 = SpaceWeatherSeries.from_table(sw_all, ap_fallback=12.0)
    rng = np.random.default_rng(3)
    m = np.concatenate([rng.uniform(mjd("1958-01-01"), mjd("2025-03-20"), 300),
                        rng.uniform(mjd("2025-03-20"), mjd("2042-06-01"), 300)])
    f, fa, ap, st = s2.at_mjd_utc_array(m, allow_extrapolation=True)
    for j, x in enumerate(m):
        v = s1.at_mjd_utc(float(x), allow_extrapolation=True)
        assert (v.f107_prev_day_sfu, v.f107a_sfu, v.status) == (f[j], fa[j], st[j])
        assert np.array_equal(v.ap_3h, ap[j])
    assert s1.used_status == s2.used_status and {"observed", "predicted_monthly", "extrapolated"} <= set(st)
    with pytest.raises(SpaceWeatherError, match="past the last"):
        s2.at_mjd_utc_array(m)
