"""Reference-track ingest: the ICESat-2 RGT KML files in ../shared/data/reftrack and the rgtops CSV v1.

Counts and ranges are those of SOURCES.md (about 5 656 vertices and 95 time tags per file, latitude
-88.01 to +88.01, 2026-09-12 21:40 to 2026-09-13 13:22 UTC); spot values are copied from the file text.
Independent references: astropy ``EarthLocation.from_geodetic`` (WGS84) for the Earth-fixed XYZ and
astropy ``Time`` for UTC → TT.
"""
from __future__ import annotations

import functools
import hashlib
import re

import numpy as np
import pyarrow.compute as pc
import pytest

from ops import geodesy
from pipeline.ingest import kml_rgt, reftrack_csv, registry
from pipeline.ingest.base import IngestError, SourceFile


def _src(name, data):
    return SourceFile(name, name, hashlib.sha256(data).hexdigest())


@functools.lru_cache(maxsize=None)
def _parsed(path):
    data = path.read_bytes()
    return kml_rgt.parse(data, _src(path.name, data))


def _kml_files(data_dir):
    files = sorted((data_dir / "reftrack").glob("*.kml"))
    assert len(files) == 10
    return files


def test_every_kml_parses_with_the_stated_counts_and_ranges(data_dir):
    t_first, t_last = [], []
    for p in _kml_files(data_dir):
        head = p.read_bytes()[:registry.HEAD_BYTES]
        assert registry.detect_format(head, "x.bin").FORMAT == "kml_rgt"
        res = _parsed(p)
        t = res.tables["reference_track"]
        text = p.read_text()
        n_vertices = len(re.search(r"<LineString.*?<coordinates>(.*?)</coordinates>", text, re.S).group(1).split())
        n_points = text.count("<Point")
        assert res.meta["vertices"] == n_vertices and 5600 <= n_vertices <= 5700
        assert n_points == 95 and res.meta["time_tags"] == 95 and res.meta["matched_time_tags"] == 95
        assert t.num_rows == n_vertices  # every time tag sits on a vertex: no extra rows
        track = int(re.search(r"<name>RGT (\d+)</name>", text).group(1))
        assert set(t.column("track_id").to_pylist()) == {track} and set(t.column("cycle").to_pylist()) == {33}
        assert t.column("point_index").to_pylist() == list(range(n_vertices))
        lat = t.column("lat_deg").to_numpy()
        assert 88.0 < np.abs(lat).max() <= 88.011 and lat.min() < -88.0  # SOURCES.md: -88.01 to +88.01
        assert np.all(t.column("h_m").to_numpy() == 0.0)  # altitudeMode clampToGround: on the ellipsoid
        ep = t.column("epoch_utc").to_numpy(zero_copy_only=False)
        tagged = np.flatnonzero(~np.isnat(ep))
        assert len(tagged) == 95
        # one tag a minute on one vertex a second: tagged vertices are 60 apart, tags 60 s apart
        assert np.all(np.diff(tagged) == 60) and tagged[0] == 0
        assert np.all(np.diff(ep[tagged]).astype("timedelta64[s]").astype(int) == 60)
        t_first.append(ep[tagged[0]])
        t_last.append(ep[tagged[-1]])
    assert str(min(t_first))[:16] == "2026-09-12T21:40" and str(max(t_last))[:16] == "2026-09-13T13:22"


def test_spot_values_from_the_text(data_dir):
    p = data_dir / "reftrack" / "IS2_RGT_0001_cycle33_12-Sep-2026.kml"
    t = _parsed(p).tables["reference_track"]
    # first LineString triple "-0.1318471781239014,0.02795892825175546,0" and the first Point's
    # description "RGT 1 / 12-Sep-2026 21:40:01 / DOY 255 / Cycle 33" at the same coordinates
    r = t.slice(0, 1).to_pylist()[0]
    assert r["lon_deg"] == -0.1318471781239014 and r["lat_deg"] == 0.02795892825175546
    assert str(np.datetime64(r["epoch_utc"].replace(tzinfo=None), "s")) == "2026-09-12T21:40:01"
    # the second Point (21:41:01) is at "-0.516212364576757,3.868758363928317", vertex 60
    r = t.slice(60, 1).to_pylist()[0]
    assert r["lon_deg"] == -0.516212364576757 and r["lat_deg"] == 3.868758363928317
    assert str(np.datetime64(r["epoch_utc"].replace(tzinfo=None), "s")) == "2026-09-12T21:41:01"
    assert r["point_kind"] == "vertex"


def test_itrf_xyz_against_astropy_and_round_trip(data_dir):
    from astropy import units as u
    from astropy.coordinates import EarthLocation

    t = _parsed(data_dir / "reftrack" / "IS2_RGT_0003_cycle33_13-Sep-2026.kml").tables["reference_track"]
    lat, lon, h = (t.column(c).to_numpy() for c in ("lat_deg", "lon_deg", "h_m"))
    xyz = np.stack([t.column(c).to_numpy() for c in ("x_itrf_m", "y_itrf_m", "z_itrf_m")], axis=1)
    loc = EarthLocation.from_geodetic(lon * u.deg, lat * u.deg, h * u.m, ellipsoid="WGS84")
    ref = np.stack([loc.x.to_value(u.m), loc.y.to_value(u.m), loc.z.to_value(u.m)], axis=1)
    d_astropy = np.max(np.linalg.norm(xyz - ref, axis=1))
    lat2, lon2, h2 = geodesy.ecef_to_geodetic(xyz)
    # angular differences as ground distance (a = 6378137 m): the round trip must close to < 0.1 mm
    dlat_m = np.abs(np.rad2deg(lat2) - lat).max() * np.pi / 180 * geodesy.WGS84_A_M
    dlon = (np.rad2deg(lon2) - lon + 180) % 360 - 180
    dlon_m = np.max(np.abs(dlon) * np.pi / 180 * geodesy.WGS84_A_M * np.cos(np.deg2rad(lat)))
    print(f"reftrack XYZ vs astropy: {d_astropy * 1e3:.3g} mm; round trip lat {dlat_m * 1e3:.3g} mm, "
          f"lon {dlon_m * 1e3:.3g} mm, h {np.abs(h2 - h).max() * 1e3:.3g} mm")
    # same WGS84 ellipsoid: only rounding differences. Measured 6.7e-9 m (astropy), round trip 2.4e-9 /
    # 6.3e-9 / 3.0e-9 m — a few float64 steps at 6.4e6 m (9e-10 m); limits 2x
    assert d_astropy < 1.5e-8
    assert dlat_m < 1.5e-8 and dlon_m < 1.5e-8 and np.abs(h2 - h).max() < 1.5e-8


def test_time_tags_in_tt_against_astropy(data_dir):
    from astropy.time import Time

    t = _parsed(data_dir / "reftrack" / "IS2_RGT_0010_cycle33_13-Sep-2026.kml").tables["reference_track"]
    ok = pc.is_valid(t.column("epoch_tt_s"))
    tt = t.column("epoch_tt_s").filter(ok).to_numpy()
    utc = t.column("epoch_utc").filter(ok).to_numpy(zero_copy_only=False).astype("datetime64[ns]")
    ref = (Time(utc.astype("datetime64[us]").astype(str), scale="utc").tt - Time("2000-01-01T12:00:00",
                                                                                  scale="tt")).sec
    print(f"epoch_tt_s vs astropy: {np.abs(tt - ref).max() * 1e9:.3g} ns")
    assert np.abs(tt - ref).max() < 1e-6   # 1 µs: float64 at 8e8 s resolves ~0.1 µs


def _kml(coords_line: str, points: list[tuple[str, str]]) -> bytes:
    pts = "".join(f"<Folder><Placemark><name/><description>{d}</description><Point><altitudeMode>clampToGround"
                  f"</altitudeMode><coordinates>{c}</coordinates></Point></Placemark></Folder>" for d, c in points)
    return (f'<?xml version="1.0" encoding="utf-8"?>\n<kml xmlns="http://www.opengis.net/kml/2.2">\n<Document>\n'
            f"<Placemark><name>RGT 7</name><LineString><altitudeMode>absolute</altitudeMode>\n"
            f"<coordinates>{coords_line}</coordinates></LineString></Placemark>\n{pts}\n</Document></kml>\n").encode()


def test_constructed_kml_heights_extra_tags_and_checks():
    data = _kml("10,20,5 10.1,20.5,6 10.2,21,7",
                [("RGT 7\n01-Jan-2026 00:00:00\nDOY 1\nCycle 4", "10,20,1"),
                 ("RGT 7\n01-Jan-2026 00:01:00\nDOY 1\nCycle 4", "30,40,1")])
    res = kml_rgt.parse(data, _src("c.kml", data))
    t = res.tables["reference_track"]
    assert t.column("h_m").to_pylist() == [5.0, 6.0, 7.0, 0.0]         # absolute heights kept; clamped → 0
    assert t.column("point_kind").to_pylist() == ["vertex"] * 3 + ["time_tag"]
    assert t.column("cycle").to_pylist() == [4] * 4 and res.warnings
    bad_doy = _kml("10,20 10.1,20.5", [("RGT 7\n01-Jan-2026 00:00:00\nDOY 2\nCycle 4", "10,20")])
    with pytest.raises(IngestError, match="DOY 2 disagrees"):
        kml_rgt.parse(bad_doy, _src("d.kml", bad_doy))
    bad_coord = _kml("10,20 10.1,2x0.5", [])
    with pytest.raises(IngestError) as e:
        kml_rgt.parse(bad_coord, _src("e.kml", bad_coord))
    assert e.value.line == 5 and "not lon,lat" in e.value.reason   # the <coordinates> line
    bad_lat = _kml("10,20 10.1,95", [])
    with pytest.raises(IngestError, match="out of range"):
        kml_rgt.parse(bad_lat, _src("f.kml", bad_lat))


def test_truncated_kml_is_refused_with_its_line(data_dir):
    data = (data_dir / "reftrack" / "IS2_RGT_0002_cycle33_12-Sep-2026.kml").read_bytes()
    cut = data[: len(data) // 2]
    with pytest.raises(IngestError) as e:
        kml_rgt.parse(cut, _src("cut.kml", cut))
    assert "not well formed" in e.value.reason and e.value.line > 0


def test_entity_expansion_is_refused():
    bomb = (b'<?xml version="1.0"?>\n<!DOCTYPE kml [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;">]>\n'
            b'<kml xmlns="http://www.opengis.net/kml/2.2"><Document><name>&b;</name></Document></kml>\n')
    with pytest.raises(IngestError, match="DTD/entity"):
        kml_rgt.parse(bomb, _src("bomb.kml", bomb))


def test_coordinate_limit(monkeypatch):
    """The limit itself: 2 000 000 coordinates; checked here with the limit lowered to 1 000 so that the
    test stays small (the code path is the same)."""
    assert kml_rgt.MAX_COORDINATES == 2_000_000
    monkeypatch.setattr(kml_rgt, "MAX_COORDINATES", 1000)
    ok = _kml(" ".join(f"{i * 0.01},{i * 0.01}" for i in range(1000)), [])
    assert kml_rgt.parse(ok, _src("ok.kml", ok)).tables["reference_track"].num_rows == 1000
    big = _kml(" ".join(f"{i * 0.01},{i * 0.01}" for i in range(1001)), [])
    with pytest.raises(IngestError, match="more than 1,000 coordinates: refused"):
        kml_rgt.parse(big, _src("big.kml", big))


# ---- rgtops CSV v1 -------------------------------------------------------------------------------------
def test_reftrack_csv_round_trip_from_a_kml(data_dir):
    t = _parsed(data_dir / "reftrack" / "IS2_RGT_0005_cycle33_13-Sep-2026.kml").tables["reference_track"]
    ep = t.column("epoch_utc").to_numpy(zero_copy_only=False).astype("datetime64[ns]")
    blob = reftrack_csv.write_csv(t.column("track_id").to_numpy(), t.column("lat_deg").to_numpy(),
                                  t.column("lon_deg").to_numpy(), t.column("h_m").to_numpy(), ep,
                                  comments=["from IS2_RGT_0005"])
    assert blob.startswith(b"# rgtops reference track v1\n# from IS2_RGT_0005\n"
                           b"track_id,epoch_utc,lat_deg,lon_deg,h_m\n")
    assert registry.detect_format(blob[:registry.HEAD_BYTES], "x").FORMAT == "rgtops_reftrack_csv"
    u = reftrack_csv.parse(blob, _src("rt.csv", blob)).tables["reference_track"]
    for c in ("track_id", "point_index", "lat_deg", "lon_deg", "h_m", "x_itrf_m", "y_itrf_m", "z_itrf_m",
              "epoch_utc", "epoch_tt_s"):
        assert u.column(c).equals(t.column(c)), c
    assert set(u.column("cycle").to_pylist()) == {None}


@pytest.mark.parametrize("text, line, match", [
    ("track_id,epoch_utc,lat_deg,lon_deg,h_m\n1,,0,0,0\n", 1, "format line"),
    ("# rgtops reference track v1\ntrack,lat,lon\n1,0,0\n", 2, "column line"),
    ("# rgtops reference track v1\ntrack_id,epoch_utc,lat_deg,lon_deg,h_m\n1,,0,0,0\n1,,91,0,0\n", 4, "out of range"),
    ("# rgtops reference track v1\ntrack_id,epoch_utc,lat_deg,lon_deg,h_m\n1,,0,0,0\n2,,0,1,0\n1,,0,2,0\n", 5,
     "resumes"),
    ("# rgtops reference track v1\ntrack_id,epoch_utc,lat_deg,lon_deg,h_m\n1,2026-01-01T00:00:10Z,0,0,0\n"
     "1,2026-01-01T00:00:05Z,0,1,0\n", 4, "not after"),
    ("# rgtops reference track v1\ntrack_id,epoch_utc,lat_deg,lon_deg,h_m\n1,2026-13-01T00:00:00Z,0,0,0\n", 3, ""),
    ("# rgtops reference track v1\ntrack_id,epoch_utc,lat_deg,lon_deg,h_m\n1,,0,0\n", 3, "4 fields"),
])
def test_reftrack_csv_errors_name_the_line(text, line, match):
    data = text.encode()
    with pytest.raises(IngestError) as e:
        reftrack_csv.parse(data, _src("bad.csv", data))
    assert e.value.line == line and match in e.value.reason


def test_reftrack_csv_values():
    """CSV v1 values; the ITRF position's truth is astropy's ``EarthLocation.from_geodetic`` (WGS84),
    not ops.geodesy."""
    import astropy.units as u
    from astropy.coordinates import EarthLocation

    data = (b"# rgtops reference track v1\n# comment\ntrack_id,epoch_utc,lat_deg,lon_deg,h_m\n"
            b"3,2026-255T21:40:01Z,10.5,350.0,\n3,,11.0,-179.0,12.5\n")
    t = reftrack_csv.parse(data, _src("ok.csv", data)).tables["reference_track"]
    r0, r1 = t.to_pylist()
    assert r0["lon_deg"] == -10.0 and r0["h_m"] == 0.0 and r0["point_index"] == 0    # wrapped; empty h = 0
    assert str(np.datetime64(r0["epoch_utc"].replace(tzinfo=None), "s")) == "2026-09-12T21:40:01"  # DOY 255
    assert r1["epoch_utc"] is None and r1["epoch_tt_s"] is None and r1["h_m"] == 12.5
    x = EarthLocation.from_geodetic(-179.0 * u.deg, 11.0 * u.deg, 12.5 * u.m, ellipsoid="WGS84")
    x = np.array([x.x.to_value(u.m), x.y.to_value(u.m), x.z.to_value(u.m)])
    # both are the closed-form geodetic -> ECEF (ERFA gd2gc underneath astropy): agreement to ~1e-9 m
    assert np.allclose([r1["x_itrf_m"], r1["y_itrf_m"], r1["z_itrf_m"]], x, rtol=0, atol=1e-8)


def test_ingest_service_stores_tracks_and_sql_counts_them(data_dir, warehouse):
    from pipeline.ingest.service import ingest_files
    from pipeline.sql import run_readonly_query

    files = _kml_files(data_dir)[:3]
    out = ingest_files(warehouse, files)
    assert [o.status for o in out] == ["accepted"] * 3
    again = ingest_files(warehouse, files[:1])
    assert again[0].status == "duplicate"
    r = run_readonly_query(str(warehouse.root), "SELECT track_id, count(*) AS n, count(epoch_utc) AS tags, "
                           "min(epoch_utc) AS t0 FROM reference_track GROUP BY track_id ORDER BY track_id").to_pylist()
    assert [x["track_id"] for x in r] == [1, 2, 3] and all(x["tags"] == 95 for x in r)
    assert [x["n"] for x in r] == [_parsed(p).meta["vertices"] for p in files]
