"""Equator coverage statistics from node-crossing longitudes (TMLA 1992, section 5, Figures 11-12).

TMLA's procedure ("Computation of statistics", section 5): take the first N equator crossings
(ascending and descending; TMLA uses the theoretical minimum N = 2πRₑ/S, 7157 for 5.6 km), sort their
longitudes, compute the spacing between adjacent longitudes around the whole equator (the last one
wraps to the first), and sum the gaps (spacing − swath, where positive) and overlaps (swath − spacing,
where positive). Coverage at the equator = 1 − Σgaps / (2πRₑ). The spacing histogram uses 0.1 km bins
(Figure 11). Distances are along the equator on a sphere of radius ``radius_m`` (TMLA eq. 3: 6378.14 km),
the swath counted along the equator as the paper does.

Latitude bands (optional): at geocentric latitude φ the same tracks are ``cos φ`` closer in distance
while the swath keeps its width, so :func:`band_coverage` applies the statistic with the spacing scaled
by cos φ at the band's equatorward edge (a conservative, swath-perpendicular-free approximation, stated
as such; the TMLA paper reports only the equator).

Units: metres in arguments (``*_m``), degrees for longitudes; reports carry km fields (named ``*_km``)
because the paper states them so.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

RE_TMLA_M = 6378140.0


@dataclass
class CoverageReport:
    n_crossings: int
    swath_km: float
    coverage_percent: float
    uncovered_km: float
    n_gaps: int
    gap_mean_km: float
    gap_max_km: float
    overlap_total_km: float
    overlap_mean_km: float
    spacing_mean_km: float
    spacing_min_km: float
    spacing_max_km: float
    spacing_std_km: float
    histogram_bin_km: float
    histogram_edges_km: list = field(default_factory=list)
    histogram_counts: list = field(default_factory=list)
    # per-crossing arrays (sorted by longitude), not in summary dicts
    lon_sorted_deg: np.ndarray | None = field(default=None, repr=False)
    spacing_km: np.ndarray | None = field(default=None, repr=False)
    order: np.ndarray | None = field(default=None, repr=False)

    def summary(self, with_histogram: bool = True) -> dict:
        # the scalar fields and copies of the histogram lists (dataclasses.asdict would deep-copy the
        # per-crossing arrays only to drop them: 0.2 s a day for a cycle of crossings)
        d = {f.name: (list(getattr(self, f.name)) if isinstance(getattr(self, f.name), list) else getattr(self, f.name))
             for f in fields(self) if f.name not in ("lon_sorted_deg", "spacing_km", "order")}
        if not with_histogram:
            for k in ("histogram_edges_km", "histogram_counts"):
                d.pop(k)
        return d


def spacing_histogram(spacing_km: np.ndarray, bin_km: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Counts of adjacent spacings in ``bin_km`` bins starting at 0 (TMLA Figure 11: 0.1 km bins);
    edges (km) and counts; a spacing exactly on an edge goes to the upper bin."""
    s = np.asarray(spacing_km, dtype=float)
    if s.size == 0:
        return np.array([0.0, bin_km]), np.zeros(1, dtype=np.int64)
    idx = np.floor(s / bin_km + 1e-9).astype(np.int64)
    nb = int(idx.max()) + 1
    counts = np.bincount(idx, minlength=nb)
    edges = np.arange(nb + 1) * bin_km
    return edges, counts


def equator_coverage(lon_deg, swath_m: float, n_crossings: int | None = None,
                     radius_m: float = RE_TMLA_M, bin_km: float = 0.1) -> CoverageReport:
    """TMLA section 5 coverage of the first ``n_crossings`` longitudes (all if None), in crossing order.

    Returns gaps (spacing > swath: size spacing − swath), overlaps, the percent of the equator covered
    and the 0.1 km spacing histogram. Exact for the given crossings (no sampling)."""
    lon = np.asarray(lon_deg, dtype=float).ravel()
    if n_crossings is not None:
        if n_crossings > lon.size:
            raise ValueError(f"asked for {n_crossings} crossings, only {lon.size} available")
        lon = lon[:n_crossings]
    if lon.size < 2:
        raise ValueError("coverage needs at least two crossings")
    if not np.all(np.isfinite(lon)):
        raise ValueError("crossing longitudes must be finite")
    w = (lon + 180.0) % 360.0 - 180.0
    order = np.argsort(w, kind="stable")
    ws = w[order]
    d_deg = np.diff(np.concatenate([ws, ws[:1] + 360.0]))
    circ_km = 2.0 * math.pi * radius_m / 1e3
    sp_km = np.radians(d_deg) * radius_m / 1e3
    sw_km = swath_m / 1e3
    gaps = sp_km - sw_km
    gap_mask = gaps > 0
    gsum = float(gaps[gap_mask].sum())
    ov = sw_km - sp_km
    ov_mask = ov > 0
    edges, counts = spacing_histogram(sp_km, bin_km)
    return CoverageReport(
        n_crossings=int(lon.size), swath_km=sw_km,
        coverage_percent=100.0 * (1.0 - gsum / circ_km), uncovered_km=gsum,
        n_gaps=int(gap_mask.sum()),
        gap_mean_km=float(gaps[gap_mask].mean()) if gap_mask.any() else 0.0,
        gap_max_km=float(gaps[gap_mask].max()) if gap_mask.any() else 0.0,
        overlap_total_km=float(ov[ov_mask].sum()),
        overlap_mean_km=float(ov[ov_mask].mean()) if ov_mask.any() else 0.0,
        spacing_mean_km=float(sp_km.mean()), spacing_min_km=float(sp_km.min()),
        spacing_max_km=float(sp_km.max()), spacing_std_km=float(sp_km.std()),
        histogram_bin_km=bin_km, histogram_edges_km=[float(x) for x in edges],
        histogram_counts=[int(c) for c in counts],
        lon_sorted_deg=ws, spacing_km=sp_km, order=order)


def band_coverage(lon_deg, swath_m: float, lat_edges_deg, n_crossings: int | None = None,
                  radius_m: float = RE_TMLA_M) -> list[dict]:
    """Coverage per latitude band [lat0, lat1) from the equator crossings, spacing scaled by cos of the
    band's equatorward edge (see the module docstring: approximation, not in TMLA)."""
    out = []
    edges = list(lat_edges_deg)
    for lo, hi in zip(edges[:-1], edges[1:]):
        phi = min(abs(lo), abs(hi)) if lo * hi > 0 else 0.0
        r = radius_m * math.cos(math.radians(phi))
        rep = equator_coverage(lon_deg, swath_m, n_crossings, radius_m=r)
        out.append({"lat_min_deg": float(lo), "lat_max_deg": float(hi),
                    "coverage_percent": rep.coverage_percent, "n_gaps": rep.n_gaps})
    return out
