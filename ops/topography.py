"""Topography for the roll: heights above the WGS84 ellipsoid on a regular latitude/longitude grid.

The GLAS memo (seed 002, note under "Orbit and Ground Track Used for Simulation", and the Summary) asks
for the offset between the ellipsoid and the local topography (~3000 m over the ice sheets) to be added
to the zeroed height of each reference ground-track point before converting back to Cartesian. This
module holds the grid and its bilinear interpolation; the file reader (ESRI ASCII grid, documented in
``pipeline/topography.py``) is in ``pipeline/`` since ``ops`` does no I/O.

Grid: ``h_m[i, j]`` at latitude ``lat0_deg + i · dlat_deg`` (i = 0 the southernmost row) and longitude
``lon0_deg + j · dlon_deg``, cell centres; heights in metres above the WGS84 ellipsoid. Longitude wraps
when the grid spans 360°; outside the grid's latitude span (or a NODATA cell) the height is NaN, and
:func:`apply_topography` keeps the point's own height there.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ops.geodesy import geodetic_to_ecef


@dataclass(frozen=True)
class TopographyGrid:
    lat0_deg: float
    lon0_deg: float
    dlat_deg: float
    dlon_deg: float
    h_m: np.ndarray           # (n_lat, n_lon), NaN = no data

    @property
    def global_lon(self) -> bool:
        return abs(self.h_m.shape[1] * self.dlon_deg - 360.0) < 1e-9

    def height_m(self, lat_deg, lon_deg) -> np.ndarray:
        """Bilinear interpolation of the grid at geodetic latitude/longitude (deg); NaN outside."""
        lat = np.asarray(lat_deg, float)
        lon = np.asarray(lon_deg, float)
        nl, nm = self.h_m.shape
        fi = (lat - self.lat0_deg) / self.dlat_deg
        fj = (lon - self.lon0_deg) / self.dlon_deg
        if self.global_lon:
            fj = np.mod(fj, nm)
        i0 = np.floor(fi).astype(np.int64)
        j0 = np.floor(fj).astype(np.int64)
        wi = fi - i0
        wj = fj - j0
        i1 = i0 + 1
        j1 = (j0 + 1) % nm if self.global_lon else j0 + 1
        ok = (i0 >= 0) & (i1 < nl) & (j0 >= 0) & (j1 < nm) if not self.global_lon else (i0 >= 0) & (i1 < nl)
        # points exactly on the last row/column
        on_edge_i = (i0 == nl - 1) & (wi == 0.0)
        i1 = np.where(on_edge_i, i0, i1)
        ok |= on_edge_i & (j0 >= 0) & (j0 < nm)
        out = np.full(np.broadcast(lat, lon).shape, np.nan)
        if np.any(ok):
            a, b, c, d = (self.h_m[np.clip(ii, 0, nl - 1)[ok], np.clip(jj, 0, nm - 1)[ok]]
                          for ii, jj in ((i0, j0), (i0, j1), (i1, j0), (i1, j1)))
            w_i, w_j = wi[ok], wj[ok]
            out[ok] = (1 - w_i) * ((1 - w_j) * a + w_j * b) + w_i * ((1 - w_j) * c + w_j * d)
        return out


def apply_topography(lat_deg, lon_deg, h_m, grid: TopographyGrid | None):
    """Reference-track heights with the grid's topography (memo: replace the zeroed height); where the
    grid has no value the point keeps ``h_m``. Returns (h_m, xyz ITRF (N,3) m)."""
    h = np.asarray(h_m, float).copy()
    if grid is not None:
        g = grid.height_m(lat_deg, lon_deg)
        h = np.where(np.isfinite(g), g, h)
    xyz = geodetic_to_ecef(np.deg2rad(lat_deg), np.deg2rad(lon_deg), h)
    return h, xyz
