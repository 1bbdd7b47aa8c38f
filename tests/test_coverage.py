"""Equator coverage (ops/coverage.py, the coverage stage tables): exact on constructed crossings; the real
Sentinel-3A SP3 nodes against its 385-revolution / 27-day repeat grid."""
import math

import numpy as np
import pytest

from ops.coverage import band_coverage, equator_coverage, spacing_histogram

RE_KM = 6378.14
C_KM = 2 * math.pi * RE_KM


def _constructed(n=7157, remove=(10, 500, 501), seed=3):
    """n equally spaced crossings (spacing C/n = 5.5994 km < 6 km swath) with some removed, shuffled,
    offset so that the grid straddles the ±180° seam."""
    lon = -179.99 + np.arange(n) * 360.0 / n + 0.05
    lon = np.delete(lon, list(remove))
    lon = (lon + 180.0) % 360.0 - 180.0
    rng = np.random.default_rng(seed)
    return lon[rng.permutation(lon.size)], C_KM / n


def test_constructed_gaps_exact():
    lon, s = _constructed()
    rep = equator_coverage(lon, 6000.0)
    # removing crossing 10 leaves one spacing of 2s; removing 500 and 501 one of 3s; with a 6 km swath
    # the gaps are 2s - 6 and 3s - 6 km, everything else overlaps by 6 - s. Exact up to float rounding
    # (1e-9 km = 1 µm).
    gaps = sorted([2 * s - 6.0, 3 * s - 6.0])
    print(f"gaps {rep.n_gaps}: mean {rep.gap_mean_km:.9f} max {rep.gap_max_km:.9f} km, "
          f"coverage {rep.coverage_percent:.9f} %")
    assert rep.n_crossings == 7154
    assert rep.n_gaps == 2
    assert rep.gap_max_km == pytest.approx(gaps[1], abs=1e-9)
    assert rep.gap_mean_km == pytest.approx(sum(gaps) / 2, abs=1e-9)
    assert rep.uncovered_km == pytest.approx(sum(gaps), abs=1e-9)
    assert rep.coverage_percent == pytest.approx(100.0 * (1 - sum(gaps) / C_KM), abs=1e-10)
    assert rep.overlap_total_km == pytest.approx(7152 * (6.0 - s), abs=1e-7)
    # Figure-11 histogram, 0.1 km bins: 7152 in [5.5, 5.6), one in [11.1, 11.2), one in [16.7, 16.8)
    counts = np.array(rep.histogram_counts)
    assert counts[55] == 7152 and counts[111] == 1 and counts[167] == 1 and counts.sum() == 7154
    assert rep.histogram_edges_km[55] == pytest.approx(5.5)


def test_first_n_crossings_and_full_tiling():
    # the first 2n/2 crossings of the complete grid tile it with no gap; n_crossings counts in order
    lon, s = _constructed(remove=())
    rep = equator_coverage(np.sort(lon), 5599.0)   # swath narrower than the spacing by 0.4 m
    assert rep.n_gaps == 7157
    assert rep.uncovered_km == pytest.approx(7157 * (s - 5.599), abs=1e-8)
    assert equator_coverage(lon, 6000.0).coverage_percent == 100.0
    # crossings in the order even grid points first, then odd: the first 3579 are every other grid
    # point, 3578 spacings of 2s and one of s across index 7156 -> 0 (7157 is odd)
    srt = np.sort(lon)
    order = np.r_[np.arange(0, 7157, 2), np.arange(1, 7157, 2)]
    half = equator_coverage(srt[order], 6000.0, n_crossings=3579)
    assert half.n_crossings == 3579 and half.n_gaps == 3578
    assert half.uncovered_km == pytest.approx(3578 * (2 * s - 6.0), abs=1e-7)
    with pytest.raises(ValueError):
        equator_coverage(lon, 6000.0, n_crossings=10 ** 5)


def test_histogram_edges():
    e, c = spacing_histogram(np.array([0.0, 0.1, 0.05, 0.19999, 0.2]), 0.1)
    assert list(c) == [2, 2, 1]   # an exact edge goes to the upper bin
    assert e[-1] == pytest.approx(0.3)


def test_band_coverage_shrinks_spacing():
    lon, s = _constructed(n=4000, remove=())   # spacing 10.02 km: 40 % gaps at the equator
    bands = band_coverage(lon, 6000.0, [0.0, 30.0, 60.0])
    eq = equator_coverage(lon, 6000.0).coverage_percent
    assert bands[0]["coverage_percent"] == pytest.approx(eq)
    # at 60 deg the tracks are cos 60 = 0.5 closer: 5.01 km < 6 km, no gap
    assert bands[1]["coverage_percent"] > eq and bands[1]["coverage_percent"] < 100.0
    assert bands[1]["n_gaps"] == 4000


@pytest.fixture(scope="module")
def s3a_nodes(data_dir):
    from ops.nodes import find_nodes
    from pipeline.ingest.service import read_ephemeris_file
    e = read_ephemeris_file(data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3")
    return find_nodes(e.t_tt_s, e.r_gcrf_m, e.v_gcrf_mps)


def test_sentinel3a_spacing_histogram_repeat_grid(s3a_nodes):
    # Sentinel-3A: 385 revolutions in 27 days; its ascending nodes sit on the grid 360/385 deg
    # (104.08 km). Over 9 days the spacing of the sorted ascending-node longitudes must be whole
    # multiples of the grid to within the ground-track control band (~1 km; 0.5 km tolerance covers
    # the observed 0.1 km), and the most frequent 0.1 km bin is the one holding the grid spacing.
    g = C_KM / 385
    asc = s3a_nodes.lon_deg[s3a_nodes.ascending]
    rep = equator_coverage(asc, 6000.0)
    k = rep.spacing_km / g
    dev_km = np.abs(k - np.round(k)) * g
    peak = int(np.argmax(rep.histogram_counts))
    print(f"Sentinel-3A: {asc.size} ascending nodes, max deviation from the 385-rev grid {dev_km.max():.3f} km, "
          f"peak bin [{peak * 0.1:.1f}, {peak * 0.1 + 0.1:.1f}) km, grid {g:.3f} km")
    assert dev_km.max() < 0.5
    assert peak * 0.1 <= g < (peak + 1) * 0.1 + 0.1
    # node-to-node step: 360*27/385 deg westward (measured mean within 1e-5 deg; drag changes it by < 1e-6)
    step = -np.diff(np.unwrap(np.radians(asc))) * 180 / np.pi
    print(f"mean node step {step.mean():.7f} deg vs 360*27/385 = {360 * 27 / 385:.7f}")
    assert abs(step.mean() - 360 * 27 / 385) < 1e-5
    # both directions: 259 crossings, far from a cycle: coverage is what 259 swaths of 6 km give at most
    both = equator_coverage(s3a_nodes.lon_deg, 6000.0)
    assert both.coverage_percent <= 259 * 6.0 / C_KM * 100 + 1e-9


def test_coverage_tables_schema():
    from pipeline.config import demo_defaults
    from pipeline.stages.coverage import coverage_tables
    lon, s = _constructed()
    ep = np.datetime64("2025-10-01T00:00:00", "ns") + np.arange(lon.size) * np.timedelta64(2769, "s")
    direc = np.where(np.arange(lon.size) % 2 == 0, "ascending", "descending")
    cfg = demo_defaults()
    cross, summ, rep = coverage_tables(ep, direc, lon, cfg, "2025-10-01", "L99")
    assert cross.num_rows == 7154 and summ.num_rows == 1
    assert summ.column("n_min_crossings")[0].as_py() == 7157
    assert summ.column("complete_cycle")[0].as_py() is False
    assert summ.column("n_gaps")[0].as_py() == 2
    gap = np.array(cross.column("gap_km").to_pylist())
    assert np.count_nonzero(gap) == 2 and gap.max() == pytest.approx(3 * s - 6.0, abs=1e-9)
    lon_sorted = np.array(cross.column("lon_deg").to_pylist())
    assert np.all(np.diff(lon_sorted) > 0)


def test_stage_writes_tables(warehouse):
    from schemas import base as schemas
    spec = schemas.get("node_crossings")
    import pyarrow as pa
    from pipeline.config import demo_defaults
    from pipeline.stages import coverage as stage
    from pipeline.stages.base import StageContext
    lon, s = _constructed(n=7157, remove=(7,))
    n = lon.size
    ep = np.datetime64("2025-10-01T00:00:00", "ns") + np.arange(n) * np.timedelta64(40, "s")
    cols = {"epoch_utc": pa.array(ep, pa.timestamp("ns")).cast(pa.timestamp("ns", tz="UTC")),
            "direction": ["ascending" if i % 2 == 0 else "descending" for i in range(n)],
            "lon_deg": lon, "alt_m": np.full(n, 391e3), "rev": np.arange(n) // 2,
            "source": ["ephemeris"] * n, "epoch_tt_s": np.arange(n) * 40.0 + 8.1e8}
    for idc in ("object_id", "satellite"):
        if idc in spec.schema.names:
            cols[idc] = ["L99"] * n
    have = {k: v for k, v in cols.items() if k in spec.schema.names}
    warehouse.write("node_crossings", pa.table(have), date="2025-10-03")
    # predicted crossings of the same satellite are not coverage: a far-off one must not count
    pred = {k: (v[:1] if not isinstance(v, list) else v[:1]) for k, v in have.items()}
    if "source" in pred:
        pred["source"] = ["predicted"]
        pred["lon_deg"] = np.array([0.0])
        warehouse.write("node_crossings", pa.table(pred), date="2025-10-03", part="predicted")
    res = stage.run(StageContext("2025-10-04", demo_defaults(), warehouse, "L99"))
    assert res.status == "ok", res.message
    summ = warehouse.read("coverage_summary")
    assert summ.column("n_gaps")[0].as_py() == 1
    assert summ.column("n_crossings")[0].as_py() == 7156      # the predicted row is not counted
    assert summ.column("uncovered_km")[0].as_py() == pytest.approx(2 * s - 6.0, abs=1e-9)


def test_stage_day_by_day_equals_the_whole_window(warehouse):
    """The incremental stage (previous day's coverage_crossings + the day's node_crossings) keeps the same
    latest-N crossings as one read of the whole window: five days of 30 crossings with N = 70 (so the
    cut moves inside the stored days), a day without crossings in the middle (the cycle carries over),
    compared row for row with ``coverage_tables`` on every crossing to date (independent of the stage's
    bookkeeping)."""
    import pyarrow as pa
    from pipeline.config import demo_defaults
    from pipeline.stages import coverage as stage
    from pipeline.stages.base import StageContext
    from schemas import base as schemas

    cfg = demo_defaults()
    cfg["coverage"]["n_crossings"] = 70
    spec = schemas.get("node_crossings")
    rng = np.random.default_rng(11)
    days = ["2025-10-01", "2025-10-02", "2025-10-03", "2025-10-04", "2025-10-05"]
    all_ep, all_dir, all_lon = [], [], []
    for k, day in enumerate(days):
        if day == "2025-10-03":
            continue                                   # no crossings that day (no ephemeris)
        ep = np.datetime64(day, "ns") + np.sort(rng.choice(86_000, 30, replace=False)) * np.timedelta64(1, "s")
        lon = rng.uniform(-180, 180, 30)
        direc = ["ascending" if i % 2 == 0 else "descending" for i in range(30)]
        cols = {"epoch_utc": pa.array(ep, pa.timestamp("ns")).cast(pa.timestamp("ns", tz="UTC")),
                "direction": direc, "lon_deg": lon, "alt_m": np.full(30, 391e3), "rev": np.arange(30) + 30 * k,
                "source": ["ephemeris"] * 30, "epoch_tt_s": np.zeros(30), "object_id": ["L99"] * 30,
                "satellite": ["L99"] * 30}
        warehouse.write("node_crossings", pa.table({c: v for c, v in cols.items() if c in spec.schema.names}),
                        date=day)
        all_ep.append(ep), all_dir.append(direc), all_lon.append(lon)
    for day in days:
        res = stage.run(StageContext(day, cfg, warehouse, "L99"))
        assert res.status == "ok", res.message
    assert "crossings to 2025-10-04 + this day's" in res.message
    want, _, _ = stage.coverage_tables(np.concatenate(all_ep), np.concatenate(all_dir), np.concatenate(all_lon),
                                       cfg, days[-1], "L99")
    got = warehouse.read("coverage_crossings", [days[-1]])
    assert got.num_rows == 70
    for col in ("epoch_utc", "direction", "lon_deg", "rank", "spacing_km", "gap_km"):
        assert got.column(col).to_pylist() == want.column(col).to_pylist(), col
