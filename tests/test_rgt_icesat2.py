"""ICESat-2: the RGT set generated from public facts (pipeline/missions/icesat2.toml) against the
published reference ground tracks RGT 0001-0010 of cycle 33 (../shared/data/reftrack, NSIDC KML).

RGT 1's ascending node (epoch and longitude) and its inclination (the design's mean inclination,
calibrated on RGT 1's turning points) anchor the set; RGTs 2-10 are then an independent test.
The truth is the published files, read here with a short XML walk and the WGS84 geodetic→ECEF
formula written in this test (no product code on the truth side): for every published vertex the
distance to the generated track (nearest segment of the 1 s polyline, on the ellipsoid), and for every
time-tagged vertex the generated epoch at that point minus the published epoch.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from pipeline import rgt as prgt
from pipeline.config import load_mission

A, F = 6378137.0, 1.0 / 298.257223563
E2 = F * (2.0 - F)


def _ecef(lat_deg, lon_deg):
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    n = A / np.sqrt(1.0 - E2 * np.sin(lat) ** 2)
    return np.stack([n * np.cos(lat) * np.cos(lon), n * np.cos(lat) * np.sin(lon), n * (1 - E2) * np.sin(lat)], 1)


def _published(path: Path):
    """(lat, lon) of the LineString vertices and [(vertex index, UTC datetime64)] of the tagged points."""
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    root = ET.parse(path).getroot()
    line = root.find(".//k:LineString/k:coordinates", ns).text.split()
    ll = np.array([[float(x) for x in c.split(",")[:2]] for c in line])
    tags = []
    months = {m: i + 1 for i, m in enumerate("Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec".split())}
    for pm in root.iter("{http://www.opengis.net/kml/2.2}Placemark"):
        d = pm.find("k:description", ns)
        pt = pm.find(".//k:Point/k:coordinates", ns)
        if d is None or pt is None or not d.text:
            continue
        m = re.search(r"(\d{1,2})-([A-Za-z]{3})-(\d{4})\s+(\d{2}):(\d{2}):(\d{2})", d.text)
        day, mon, yr, hh, mm, ss = m.groups()
        when = np.datetime64(f"{yr}-{months[mon]:02d}-{int(day):02d}T{hh}:{mm}:{ss}", "ns")
        lon, lat = (float(x) for x in pt.text.split(",")[:2])
        k = int(np.argmin((ll[:, 0] - lon) ** 2 + (ll[:, 1] - lat) ** 2))
        tags.append((k, when))
    return ll[:, 1], ll[:, 0], tags


@pytest.fixture(scope="module")
def generated():
    from ops import timescales as ts

    cfg = load_mission("pipeline/missions/icesat2.toml")
    orbit = prgt.reference_orbit(cfg)
    s = prgt.rgt_set(cfg, orbit, step_s=1.0, tracks=10)
    utc = ts.tt_s_to_utc(s.t_tt_s).astype("datetime64[ns]")
    return s, utc


@pytest.mark.parametrize("track", range(1, 11))
def test_generated_rgt_matches_the_published_cycle33_kml(data_dir, generated, track):
    """The issue's goal is < 100 m horizontally and < 1 s in time for every published vertex. Measured
    over RGTs 1-10 (design at 92.004° mean inclination, calibrated on RGT 1 alone — see the mission
    file): at most 21.9 m (RGT 1), 10-16 m on RGTs 2-10 (medians 5.6-14 m); time tags within 0.022 s on
    RGT 1, growing ~2 ms per RGT to 0.038 s on RGT 10. Limits 50 m and 0.1 s (about 2× the worst: what
    is left is the published design's own force model and mean-element conventions, not ours to fit)."""
    s, utc = generated
    path = sorted((data_dir / "reftrack").glob(f"IS2_RGT_{track:04d}_cycle33_*.kml"))[0]
    lat, lon, tags = _published(path)
    pub = _ecef(lat, lon)
    # the generated RGT of the same number and two samples either side (its neighbours' passes come within
    # a few km of it near the poles: a nearest-vertex search over them finds the wrong pass there)
    own = np.flatnonzero(s.track == track)
    k = np.arange(max(own[0] - 2, 0), min(own[-1] + 3, s.track.size))
    gen = _ecef(s.lat_deg[k], s.lon_deg[k])
    t_gen = (utc[k] - utc[k][0]).astype(np.int64) / 1e9
    # nearest generated vertex, then the foot on the segment before or after it
    from scipy.spatial import cKDTree

    j = cKDTree(gen).query(pub)[1]
    best_d = np.full(len(pub), np.inf)
    best_t = np.zeros(len(pub))
    for off in (-1, 0):
        a = np.clip(j + off, 0, len(gen) - 2)
        p0, p1 = gen[a], gen[a + 1]
        seg = p1 - p0
        u = np.clip(np.einsum("ij,ij->i", pub - p0, seg) / np.einsum("ij,ij->i", seg, seg), 0.0, 1.0)
        foot = p0 + u[:, None] * seg
        d = np.linalg.norm(pub - foot, axis=1)
        better = d < best_d
        best_d[better] = d[better]
        best_t[better] = (t_gen[a] + u * (t_gen[a + 1] - t_gen[a]))[better]
    dt = np.array([best_t[i] - (w - utc[k][0]).astype(np.int64) / 1e9 for i, w in tags])
    print(f"RGT {track}: {len(pub)} vertices, max distance {best_d.max():.1f} m (median {np.median(best_d):.1f} m); "
          f"{len(tags)} time tags, max |dt| {np.abs(dt).max():.3f} s")
    assert best_d.max() < 50.0
    assert np.abs(dt).max() < 0.1
