"""Reader of the gridded elevation file used for the roll's topography (``ops.topography``).

Format: the ESRI ASCII raster ("ArcInfo ASCII grid", ``.asc``), with geographic coordinates:

    ncols         <int>
    nrows         <int>
    xllcorner     <lon_deg>     (or xllcenter: longitude of the lower-left cell centre)
    yllcorner     <lat_deg>     (or yllcenter)
    cellsize      <deg>         (or dx / dy for unequal spacing)
    NODATA_value  <number>      (optional)
    <nrows lines of ncols numbers: heights in metres above the WGS84 ellipsoid, first line = north>

Keywords are case-insensitive and in this order (NODATA_value optional); numbers are plain decimal
(no locale). Longitudes east positive, latitudes geodetic. Any deviation raises ``IngestError`` with the
file and line.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ops.topography import TopographyGrid
from pipeline.ingest.base import IngestError

_NUM = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


def parse_esri_ascii(text: str, name: str = "<grid>") -> TopographyGrid:
    lines = text.splitlines()
    hdr = {}
    i = 0
    expect = [("ncols",), ("nrows",), ("xllcorner", "xllcenter"), ("yllcorner", "yllcenter"),
              ("cellsize", "dx")]
    for keys in expect:
        if i >= len(lines):
            raise IngestError(name, i + 1, "file ends inside the header", " / ".join(keys))
        parts = lines[i].split()
        if len(parts) != 2 or parts[0].lower() not in keys or not _NUM.match(parts[1]):
            raise IngestError(name, i + 1, f"bad header line {lines[i][:40]!r}", f"{' or '.join(keys)} <number>")
        hdr[parts[0].lower()] = float(parts[1])
        i += 1
        if parts[0].lower() == "dx":
            p2 = lines[i].split() if i < len(lines) else []
            if len(p2) != 2 or p2[0].lower() != "dy" or not _NUM.match(p2[1]):
                raise IngestError(name, i + 1, "dx must be followed by dy", "dy <number>")
            hdr["dy"] = float(p2[1])
            i += 1
    nodata = None
    if i < len(lines) and lines[i].split() and lines[i].split()[0].lower() == "nodata_value":
        parts = lines[i].split()
        if len(parts) != 2 or not _NUM.match(parts[1]):
            raise IngestError(name, i + 1, "bad NODATA_value line", "NODATA_value <number>")
        nodata = float(parts[1])
        i += 1
    if not all(np.isfinite(v) for v in hdr.values()) or max(hdr["ncols"], hdr["nrows"]) > 1e8:
        raise IngestError(name, 1, "header values must be finite (ncols, nrows at most 1e8)")
    ncols, nrows = int(hdr["ncols"]), int(hdr["nrows"])
    if ncols != hdr["ncols"] or nrows != hdr["nrows"] or ncols < 2 or nrows < 2:
        raise IngestError(name, 1, "ncols and nrows must be integers >= 2")
    dlon = hdr.get("cellsize", hdr.get("dx"))
    dlat = hdr.get("cellsize", hdr.get("dy"))
    if not (dlon > 0 and dlat > 0):
        raise IngestError(name, 5, "cell size must be > 0")
    rows = []
    for k in range(nrows):
        ln = i + k
        if ln >= len(lines):
            raise IngestError(name, ln + 1, f"file ends after {k} of {nrows} data rows")
        vals = lines[ln].split()
        if len(vals) != ncols:
            raise IngestError(name, ln + 1, f"{len(vals)} values, expected ncols = {ncols}")
        for v in vals:
            if not _NUM.match(v):
                raise IngestError(name, ln + 1, f"not a number: {v!r}", "plain decimal heights in metres")
        rows.append([float(v) for v in vals])
    for ln in range(i + nrows, len(lines)):
        if lines[ln].strip():
            raise IngestError(name, ln + 1, "data after the last row")
    h = np.array(rows[::-1])          # south first
    if nodata is not None:
        h[h == nodata] = np.nan
    lon0 = hdr.get("xllcenter", hdr.get("xllcorner", 0.0) + 0.5 * dlon)
    lat0 = hdr.get("yllcenter", hdr.get("yllcorner", 0.0) + 0.5 * dlat)
    return TopographyGrid(lat0, lon0, dlat, dlon, h)


def read_topography(path) -> TopographyGrid:
    p = Path(path)
    try:
        text = p.read_text(encoding="ascii")
    except UnicodeDecodeError as exc:
        raise IngestError(p.name, 0, f"not ASCII text ({exc.reason})") from None
    except OSError as exc:
        raise IngestError(p.name, 0, f"cannot read: {exc.strerror}") from None
    return parse_esri_ascii(text, p.name)
