"""Inline SVG line plots for the HTML pages (no JavaScript, no network, no plotting library).

Text is escaped here (``xml.sax.saxutils.escape``) because the templates insert the SVG with ``|safe``.
"""
from __future__ import annotations

import math
from xml.sax.saxutils import escape

import numpy as np

def _attr(text: str) -> str:
    """Escape for a double-quoted XML attribute value."""
    return escape(str(text), {'"': "&quot;", "'": "&#39;"})


PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]


def _ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    if not math.isfinite(lo) or not math.isfinite(hi) or hi <= lo:
        return [lo]
    raw = (hi - lo) / n
    mag = 10 ** math.floor(math.log10(raw))
    step = min((s * mag for s in (1, 2, 2.5, 5, 10) if s * mag >= raw), default=raw)
    start = math.ceil(lo / step) * step
    return [start + k * step for k in range(int((hi - start) / step) + 1)]


def _fmt(v: float) -> str:
    return f"{v:.4g}"


MAX_POINTS = 2000    # per series on a page


def thin(x: np.ndarray, y: np.ndarray, n: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """At most ``n`` of the points (x, y), in their order: the first and the last, and in each of
    ``n // 2 - 1`` runs of consecutive points the one of the lowest and the one of the highest y — so
    a plot keeps every run's extremes (an excursion beyond a band stays on the page), which evenly
    spaced picks would drop. Fewer than ``n`` points: all of them."""
    if len(x) <= n:
        return x, y
    runs = n // 2 - 1
    b = np.linspace(1, len(x) - 1, runs + 1).astype(int)       # run k: points b[k] .. b[k+1]-1 (≥ 2 each)
    yi = y[1:-1]
    seg = np.repeat(np.arange(runs), np.diff(b))
    idx = [np.array([0, len(x) - 1])]
    for ext in (np.minimum, np.maximum):                       # the first point at each run's extreme
        hit = np.flatnonzero(yi == ext.reduceat(yi, b[:-1] - 1)[seg])
        idx.append(hit[np.unique(seg[hit], return_index=True)[1]] + 1)
    idx = np.unique(np.concatenate(idx))
    return x[idx], y[idx]


def line_plot(series: list[dict], *, title: str, xlabel: str, ylabel: str, width: int = 720,
              height: int = 260, hbands: list[tuple[float, float]] | None = None,
              step: bool = False) -> str:
    """``series``: [{"x": array, "y": array, "label": str}] (x numeric, e.g. hours). Returns an <svg>."""
    pad_l, pad_r, pad_t, pad_b = 64, 16, 28, 40
    xs = [np.asarray(s["x"], float) for s in series if len(s["x"])]
    ys = [np.asarray(s["y"], float) for s in series if len(s["y"])]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" role="img" '
           f'aria-label="{_attr(title)}" viewBox="0 0 {width} {height}">',
           f'<rect width="{width}" height="{height}" fill="#fff"/>',
           f'<text x="{width / 2}" y="16" text-anchor="middle" font-size="13" font-family="sans-serif">{escape(title)}</text>']
    finite_y = [y[np.isfinite(y)] for y in ys]
    if not xs or not any(len(y) for y in finite_y):
        out.append(f'<text x="{width / 2}" y="{height / 2}" text-anchor="middle" font-size="12" '
                   'font-family="sans-serif" fill="#666">no data</text></svg>')
        return "".join(out)
    x0, x1 = min(float(np.nanmin(x)) for x in xs), max(float(np.nanmax(x)) for x in xs)
    allv = np.concatenate([y for y in finite_y if len(y)])
    y0, y1 = float(allv.min()), float(allv.max())
    for lo, hi in hbands or []:
        y0, y1 = min(y0, lo), max(y1, hi)
    if x1 == x0:
        x1 = x0 + 1
    if y1 == y0:
        y0, y1 = y0 - 1, y1 + 1
    margin = 0.05 * (y1 - y0)
    y0, y1 = y0 - margin, y1 + margin
    pw, ph = width - pad_l - pad_r, height - pad_t - pad_b

    def sx(v):
        return pad_l + (v - x0) / (x1 - x0) * pw

    def sy(v):
        return pad_t + (1 - (v - y0) / (y1 - y0)) * ph

    for lo, hi in hbands or []:
        out.append(f'<rect x="{pad_l}" y="{sy(hi):.1f}" width="{pw}" height="{max(sy(lo) - sy(hi), 0):.1f}" '
                   'fill="#2ca02c" fill-opacity="0.08" stroke="#2ca02c" stroke-dasharray="4 3"/>')
    for t in _ticks(y0, y1):
        out.append(f'<line x1="{pad_l}" x2="{pad_l + pw}" y1="{sy(t):.1f}" y2="{sy(t):.1f}" stroke="#eee"/>'
                   f'<text x="{pad_l - 6}" y="{sy(t) + 4:.1f}" text-anchor="end" font-size="10" '
                   f'font-family="sans-serif">{_fmt(t)}</text>')
    for t in _ticks(x0, x1):
        out.append(f'<text x="{sx(t):.1f}" y="{pad_t + ph + 14}" text-anchor="middle" font-size="10" '
                   f'font-family="sans-serif">{_fmt(t)}</text>')
    out.append(f'<rect x="{pad_l}" y="{pad_t}" width="{pw}" height="{ph}" fill="none" stroke="#999"/>')
    for k, s in enumerate(series):
        x, y = np.asarray(s["x"], float), np.asarray(s["y"], float)
        good = np.isfinite(x) & np.isfinite(y)
        x, y = thin(x[good], y[good])
        color = PALETTE[k % len(PALETTE)]
        if s.get("markers"):
            # one path of zero-length segments drawn with round caps: a dot of diameter 4 px at each
            # point (an SVG renderer caps a zero-length subpath; the same dots as r=2 circles), one
            # element for the series instead of one per point (a year's node errors: 5500)
            d = "".join(f"M{sx(a):.1f} {sy(b):.1f}h0" for a, b in zip(x, y))
            out.append(f'<path fill="none" stroke="{color}" stroke-width="4" stroke-linecap="round" d="{d}"/>')
        else:
            pts = " ".join(f"{sx(a):.1f},{sy(b):.1f}" for a, b in zip(x, y))
            out.append(f'<polyline fill="none" stroke="{color}" stroke-width="1.3" points="{pts}"/>')
        out.append(f'<text x="{pad_l + 8 + 150 * k}" y="{pad_t + 14}" font-size="11" font-family="sans-serif" '
                   f'fill="{color}">{escape(str(s.get("label", "")))}</text>')
    out.append(f'<text x="{pad_l + pw / 2}" y="{height - 6}" text-anchor="middle" font-size="11" '
               f'font-family="sans-serif">{escape(xlabel)}</text>')
    out.append(f'<text transform="translate(14,{pad_t + ph / 2}) rotate(-90)" text-anchor="middle" '
               f'font-size="11" font-family="sans-serif">{escape(ylabel)}</text></svg>')
    return "".join(out)


def ground_track_map(tracks: list[dict], *, title: str, width: int = 720, height: int = 380,
                     note: str = "") -> str:
    """An equirectangular world map (longitude −180..180° east → x, geodetic latitude 90..−90° → y,
    a 30° graticule) with ground tracks as polylines: ``tracks`` = [{"lat_deg", "lon_deg", "label",
    "stroke_width" (optional)}]. A track is broken where consecutive points jump by more than 180° in
    longitude (the ±180° meridian), so no line crosses the map. Returns an <svg>."""
    pad_l, pad_r, pad_t, pad_b = 36, 12, 40, 34
    pw, ph = width - pad_l - pad_r, height - pad_t - pad_b

    def sx(lon):
        return pad_l + (np.asarray(lon, float) + 180.0) / 360.0 * pw

    def sy(lat):
        return pad_t + (90.0 - np.asarray(lat, float)) / 180.0 * ph

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" role="img" '
           f'aria-label="{_attr(title)}" viewBox="0 0 {width} {height}">',
           f'<rect width="{width}" height="{height}" fill="#fff"/>',
           f'<text x="{width / 2}" y="16" text-anchor="middle" font-size="13" font-family="sans-serif">{escape(title)}</text>',
           f'<rect x="{pad_l}" y="{pad_t}" width="{pw}" height="{ph}" fill="#f4f8fb" stroke="#999"/>']
    for lon in range(-180, 181, 30):
        x = float(sx(lon))
        out.append(f'<line x1="{x:.1f}" x2="{x:.1f}" y1="{pad_t}" y2="{pad_t + ph}" stroke="#dde"/>'
                   f'<text x="{x:.1f}" y="{pad_t + ph + 13}" text-anchor="middle" font-size="9" '
                   f'font-family="sans-serif">{lon}</text>')
    for lat in range(-90, 91, 30):
        y = float(sy(lat))
        out.append(f'<line x1="{pad_l}" x2="{pad_l + pw}" y1="{y:.1f}" y2="{y:.1f}" stroke="#dde"/>'
                   f'<text x="{pad_l - 4}" y="{y + 3:.1f}" text-anchor="end" font-size="9" '
                   f'font-family="sans-serif">{lat}</text>')
    drawn = 0
    for k, tr in enumerate(tracks):
        lat = np.asarray(tr["lat_deg"], float)
        lon = ((np.asarray(tr["lon_deg"], float) + 180.0) % 360.0) - 180.0
        good = np.isfinite(lat) & np.isfinite(lon)
        lat, lon = lat[good], lon[good]
        color = PALETTE[k % len(PALETTE)]
        if lat.size:
            cuts = np.flatnonzero(np.abs(np.diff(lon)) > 180.0) + 1
            for a, b in zip(np.r_[0, cuts], np.r_[cuts, lon.size]):
                if b - a < 2:
                    continue
                pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in zip(sx(lon[a:b]), sy(lat[a:b])))
                out.append(f'<polyline fill="none" stroke="{color}" stroke-width="{tr.get("stroke_width", 1.2)}" '
                           f'stroke-opacity="0.85" points="{pts}"/>')
                drawn += 1
        out.append(f'<text x="{pad_l + 8 + 300 * k}" y="{pad_t - 6}" font-size="11" font-family="sans-serif" '
                   f'fill="{color}">— {escape(str(tr.get("label", "")))}</text>')
    if not drawn:
        out.append(f'<text x="{width / 2}" y="{height / 2}" text-anchor="middle" font-size="12" '
                   'font-family="sans-serif" fill="#666">no data</text>')
    out.append(f'<text x="{pad_l + pw / 2}" y="{height - 6}" text-anchor="middle" font-size="11" '
               f'font-family="sans-serif">{escape(note or "longitude [deg east], geodetic latitude [deg]")}</text></svg>')
    return "".join(out)
