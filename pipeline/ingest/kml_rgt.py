"""ICESat-2 reference ground track KML (NASA/NSIDC ``IS2_RGT_nnnn_cycleNN_dd-Mon-yyyy.kml``, KML 2.2).

Layout: a ``<Placemark>`` named ``RGT n`` holding a ``<LineString>`` of about 5 656 vertices (one a
second, ``lon,lat,alt`` triples in degrees), then ``<Folder>``s each with a ``<Point>`` placemark whose
description reads ``RGT n / dd-Mon-yyyy hh:mm:ss / DOY ddd / Cycle cc`` (one a minute, 95 per file; the
folder name repeats it as ``RGT n DOY-ddd dd-Mon-yyyy hh:mm:ss``).

Rows (``reference_track``): every LineString vertex in order (``point_kind = vertex``); a time-tagged
Point that coincides with a vertex (same coordinates within 1e-9 deg, as in all staged files) gives that
vertex its ``epoch_utc`` (UTC, as written) and ``epoch_tt_s``; a Point matching no vertex is kept as an
extra ``time_tag`` row. The day-of-year and the RGT number in each description are checked against the
date and the track's name. ``cycle`` is the Points' cycle. Height: the triple's altitude, except under
``altitudeMode`` ``clampToGround``/``clampToSeaFloor`` (KML's default, used by these files), where KML
ignores the altitude: ``h_m = 0`` on the ellipsoid. Earth-fixed ITRF XYZ from ``ops.geodesy.
geodetic_to_ecef`` (WGS84). Parsed with ``defusedxml`` (no entities, no external references); more than
``MAX_COORDINATES`` (2 000 000) coordinates refuse the file.
"""
from __future__ import annotations

import datetime as _dt
import re

import numpy as np
import pyarrow as pa
from defusedxml import ElementTree as DET

from ops import geodesy, timescales
from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile
from schemas import reference_track as rts

FORMAT = "kml_rgt"
MAX_COORDINATES = 2_000_000
KML_NS = "http://www.opengis.net/kml/2.2"
_DESC_RE = re.compile(r"RGT\s+(\d+)\s+(\d{1,2}-[A-Za-z]{3}-\d{4}\s+\d{2}:\d{2}:\d{2})\s+DOY\s+(\d{1,3})\s+"
                      r"Cycle\s+(\d+)", re.S)
_FOLDER_RE = re.compile(r"RGT\s+(\d+)\s+DOY-(\d{1,3})\s+(\d{1,2}-[A-Za-z]{3}-\d{4}\s+\d{2}:\d{2}:\d{2})")
_CLAMPED = ("clampToGround", "clampToSeaFloor", "")


def detect(head: bytes, name: str) -> bool:
    h = head[:4000]
    return b"<kml" in h and b"opengis.net/kml" in h


def _line_of(data: bytes, needle: str) -> int:
    i = data.find(needle.encode()[:200])
    return 0 if i < 0 else data[:i].count(b"\n") + 1


def _tag(el) -> str:
    return el.tag.rsplit("}", 1)[-1]


def _child(el, name):
    for c in el:
        if _tag(c) == name:
            return c
    return None


def _text(el, name) -> str:
    c = _child(el, name)
    return "" if c is None or c.text is None else c.text


def parse_coordinates(text: str, fname: str, data: bytes, budget: list[int]) -> np.ndarray:
    """KML ``<coordinates>`` text → (N,3) lon, lat, alt (alt 0 where a tuple has two values)."""
    tuples = text.split()
    budget[0] -= len(tuples)
    if budget[0] < 0:
        raise IngestError(fname, _line_of(data, "<coordinates>"),
                          f"more than {MAX_COORDINATES:,} coordinates: refused (size limit)",
                          f"at most {MAX_COORDINATES:,} lon,lat[,alt] tuples per file")
    out = np.zeros((len(tuples), 3))
    for i, t in enumerate(tuples):
        parts = t.split(",")
        try:
            if len(parts) not in (2, 3):
                raise ValueError
            out[i, :len(parts)] = [float(p) for p in parts]
        except ValueError:
            raise IngestError(fname, _line_of(data, t), f"coordinate tuple {t[:60]!r} not lon,lat[,alt]",
                              "lon,lat[,alt] in degrees/metres separated by whitespace") from None
    bad = ~np.isfinite(out).all(axis=1) | (np.abs(out[:, 1]) > 90.0) | (np.abs(out[:, 0]) > 360.0) \
        | (np.abs(out[:, 2]) > 1e6)
    if bad.any():
        t = tuples[int(np.flatnonzero(bad)[0])]
        raise IngestError(fname, _line_of(data, t), f"coordinate {t!r} out of range",
                          "|lat| <= 90, |lon| <= 360, |alt| <= 1e6 m, finite")
    return out


def build_table(track_id, cycle, kind, lon_deg, lat_deg, h_m, epoch_utc, source: SourceFile) -> pa.Table:
    """Columns → a ``reference_track`` table (ITRF XYZ on the WGS84 ellipsoid via ops.geodesy).

    ``epoch_utc``: datetime64[ns] array with NaT where there is no time tag."""
    lat = np.asarray(lat_deg, float)
    lon = np.asarray(lon_deg, float)
    lon = np.where((lon >= -180.0) & (lon < 180.0), lon, geodesy.wrap_lon_deg(lon))  # keep given bits
    h = np.asarray(h_m, float)
    xyz = geodesy.geodetic_to_ecef(np.deg2rad(lat), np.deg2rad(lon), h).reshape(-1, 3)
    ep = np.asarray(epoch_utc, "datetime64[ns]")
    has = ~np.isnat(ep)
    tt = np.full(len(ep), np.nan)
    if has.any():
        tt[has] = timescales.utc_to_tt_s(ep[has])
    track_id = np.asarray(track_id, np.int64)
    n = len(lat)
    idx = np.zeros(n, np.int32)     # 0-based order within each track (rows of a track in their given order)
    if n:
        order = np.argsort(track_id, kind="stable")
        st = track_id[order]
        start = np.concatenate([[0], np.flatnonzero(np.diff(st)) + 1])
        idx[order] = np.arange(n) - np.repeat(start, np.diff(np.concatenate([start, [n]])))
    cols = {
        "track_id": pa.array(track_id, pa.int32()),
        "cycle": (pa.nulls(len(cycle), pa.int32()) if len(set(cycle)) == 1 and cycle[0] is None else
                  pa.array([None if c is None else int(c) for c in cycle], pa.int32())),
        "point_index": pa.array(idx, pa.int32()),
        "point_kind": pa.array(list(kind), pa.string()),
        "epoch_utc": pa.array(ep, pa.timestamp("ns"), mask=~has).cast(pa.timestamp("ns", tz="UTC")),
        "epoch_tt_s": pa.array(tt, pa.float64(), mask=~has),
        "lat_deg": pa.array(lat), "lon_deg": pa.array(lon), "h_m": pa.array(h),
        "x_itrf_m": pa.array(xyz[:, 0]), "y_itrf_m": pa.array(xyz[:, 1]), "z_itrf_m": pa.array(xyz[:, 2]),
        "source_file": pa.array([source.name] * n), "source_sha256": pa.array([source.sha256] * n),
    }
    return rts.REFERENCE_TRACK.conform(pa.table(cols))


def parse(data: bytes, source: SourceFile, options: IngestOptions | None = None) -> ParseResult:
    fname = source.name
    if b"<!DOCTYPE" in data[:4000] or b"<!ENTITY" in data:
        raise IngestError(fname, _line_of(data, "<!"), "DTD/entity declarations are not accepted in KML",
                          "plain KML 2.2 without <!DOCTYPE>/<!ENTITY>")
    try:
        root = DET.fromstring(data)
    except DET.ParseError as e:
        line = getattr(e, "position", (0, 0))[0]
        raise IngestError(fname, line, f"XML not well formed ({e})", "KML 2.2 document") from None
    except Exception as e:  # defusedxml's refusals (entities, external references)
        raise IngestError(fname, 0, f"XML refused by the safe parser: {type(e).__name__}: {e}",
                          "plain KML 2.2") from None
    if _tag(root) != "kml":
        raise IngestError(fname, 1, f"root element <{_tag(root)}> is not <kml>", "<kml xmlns=...kml/2.2>")
    budget = [MAX_COORDINATES]
    lines, points = [], []
    for pm in root.iter():
        if _tag(pm) != "Placemark":
            continue
        name = _text(pm, "name").strip()
        for geom in pm.iter():
            g = _tag(geom)
            if g not in ("LineString", "Point"):
                continue
            coords = parse_coordinates(_text(geom, "coordinates"), fname, data, budget)
            mode = _text(geom, "altitudeMode").strip()
            if mode in _CLAMPED:
                coords[:, 2] = 0.0
            if g == "LineString":
                lines.append((name, coords))
            else:
                points.append((_text(pm, "description"), coords, pm))
    if len(lines) != 1:
        raise IngestError(fname, _line_of(data, "<LineString"),
                          f"{len(lines)} LineString placemarks; one reference track per file expected",
                          "one <Placemark><name>RGT n</name><LineString>")
    lname, line = lines[0]
    m = re.fullmatch(r"RGT\s+(\d+)", lname)
    if not m:
        raise IngestError(fname, _line_of(data, "<LineString"), f"track placemark name {lname!r}",
                          "RGT <number>")
    track = int(m.group(1))
    if track > 2**31 - 1:  # the schema's int32
        raise IngestError(fname, _line_of(data, "<LineString"), f"track number {track} out of range", "RGT 1..1387")
    if len(line) < 2:
        raise IngestError(fname, _line_of(data, "<coordinates>"), "track line has fewer than 2 vertices",
                          "a LineString of the track")
    folder_names = {}
    for fo in root.iter():
        if _tag(fo) == "Folder":
            pmf = _child(fo, "Placemark")
            if pmf is not None:
                folder_names[id(pmf)] = _text(fo, "name").strip()
    epochs = np.full(len(line), np.datetime64("NaT"), "datetime64[ns]")
    extra = []
    cycles = set()
    # vertex lookup by coordinates rounded to 1e-9 deg (numpy rounding on both sides: one vectorised pass,
    # 10x faster than Python's round() per vertex on a 10^6-vertex file)
    key = dict(zip(map(tuple, np.round(line[:, :2], 9).tolist()), range(len(line))))
    for desc, c, pm in points:
        m = _DESC_RE.search(desc or "")
        fm = _FOLDER_RE.search(folder_names.get(id(pm), ""))
        ln = _line_of(data, (desc or "").strip().split("\n")[0]) or _line_of(data, "<Point")
        if not m:
            raise IngestError(fname, ln, f"time-tag description {desc!r} not understood",
                              "RGT n / dd-Mon-yyyy hh:mm:ss / DOY ddd / Cycle cc")
        rgt, when, doy, cyc = int(m.group(1)), m.group(2), int(m.group(3)), int(m.group(4))
        if cyc > 2**31 - 1:
            raise IngestError(fname, ln, f"cycle {cyc} out of range", "Cycle cc (a small integer)")
        try:
            t = _dt.datetime.strptime(" ".join(when.split()), "%d-%b-%Y %H:%M:%S")
        except ValueError:
            raise IngestError(fname, ln, f"time tag {when!r} not dd-Mon-yyyy hh:mm:ss", "12-Sep-2026 21:40:01") \
                from None
        if t.timetuple().tm_yday != doy:
            raise IngestError(fname, ln, f"DOY {doy} disagrees with {when} (day {t.timetuple().tm_yday})",
                              "DOY of the date")
        if rgt != track:
            raise IngestError(fname, ln, f"time tag of RGT {rgt} in the file of RGT {track}", f"RGT {track}")
        if fm and (int(fm.group(1)) != rgt or int(fm.group(2)) != doy):
            raise IngestError(fname, ln, f"folder name {folder_names[id(pm)]!r} disagrees with the description",
                              "the same RGT and DOY")
        cycles.add(cyc)
        lab = np.datetime64(t, "ns")
        for (lo, la, h), rk in zip(c, np.round(c[:, :2], 9).tolist()):
            i = key.get(tuple(rk))
            if i is not None:
                epochs[i] = lab
            else:
                extra.append((lo, la, h, lab))
    if len(cycles) > 1:
        raise IngestError(fname, 0, f"time tags name several cycles {sorted(cycles)}", "one cycle per file")
    cycle = cycles.pop() if cycles else None
    tagged = epochs[~np.isnat(epochs)]
    if len(tagged) > 1 and (np.diff(tagged).astype(np.int64) <= 0).any():
        raise IngestError(fname, 0, "time tags do not increase along the track", "increasing time tags")
    n = len(line) + len(extra)
    lon = np.concatenate([line[:, 0], [e[0] for e in extra]])
    lat = np.concatenate([line[:, 1], [e[1] for e in extra]])
    h = np.concatenate([line[:, 2], [e[2] for e in extra]])
    ep = np.concatenate([epochs, np.array([e[3] for e in extra], "datetime64[ns]")])
    kind = ["vertex"] * len(line) + ["time_tag"] * len(extra)
    t = build_table(np.full(n, track), [cycle] * n, kind, lon, lat, h, ep, source)
    warnings = []
    if extra:
        warnings.append(f"{len(extra)} time-tagged point(s) not on the track line kept as time_tag rows")
    allt = ep[~np.isnat(ep)]
    return ParseResult(tables={"reference_track": t}, warnings=warnings, object_id=f"RGT{track:04d}",
                       time_start_utc=allt.min() if len(allt) else None,
                       time_end_utc=allt.max() if len(allt) else None,
                       meta={"track_id": track, "cycle": cycle, "vertices": len(line),
                             "time_tags": len(points), "matched_time_tags": int((~np.isnat(epochs)).sum()),
                             "part": rts.part_name([track], source.sha256)})
