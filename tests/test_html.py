"""HTML summaries: autoescaped, self-contained, and checked in a real browser (headless Chromium)."""
from __future__ import annotations

from pathlib import Path

import pytest

from browser import distinct_byte_values, layout, load_page, require_chromium
from conftest import ARTIFACTS
from products.html import render, svg


def _context(name: str) -> dict:
    plot = svg.line_plot([{"x": [0, 1, 2, 3], "y": [1.0, -2.0, 0.5, 3.0], "label": name}],
                         title=f"roll for {name}", xlabel="hours", ylabel="arcsec", hbands=[(-1.0, 1.0)])
    return {"mission": name, "satellite": "L99", "date": "2025-10-01", "warnings": [f"comment {name}"],
            "stages": [{"stage": "roll_polynomials", "status": "ok"}, {"stage": "attitude", "status": "failed"}],
            "sections": [{"title": "Products", "columns": ["kind", "verification"], "plots": [plot], "note": name,
                          "empty": None, "rows": [{"kind": "roll_load", "verification": name, "_class": "bad"}]}]}


def test_every_field_is_autoescaped():
    hostile = '<script>alert("x")</script><img src="http://evil.example/x.png">'
    html = render.render_daily(_context(hostile))
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert "<img" not in html  # the tag arrives as inert text, quotes and all
    assert render.check_html(html) == []


def test_check_html_flags_network_and_scripts():
    assert render.check_html('<!DOCTYPE html><img src="https://x.example/a.png">')
    assert render.check_html("<!DOCTYPE html><script>1</script>")


@pytest.mark.browser
def test_page_renders_in_headless_chromium(tmp_path):
    require_chromium()
    page = tmp_path / "summary.html"
    page.write_text(render.render_daily(_context("DEMO <b>bold</b>")), encoding="utf-8")
    ARTIFACTS.mkdir(exist_ok=True)
    png = ARTIFACTS / "html_unit_page.png"
    errors = load_page(page, png)
    assert errors == []
    assert distinct_byte_values(png) > 8, "screenshot is blank"


def _assert_fits(page: Path, width: int, *, must_fit: bool) -> dict:
    """Every table of ``page`` laid out at ``width`` px either fits in the window or sits in a section
    that scrolls horizontally inside the window; the page itself never scrolls sideways (that is what
    cut the last columns). ``must_fit``: every table fits outright (all its columns on screen)."""
    lay = layout(page, width)
    assert lay["width"] == width
    assert lay["scroll_width"] <= width, f"{page.name} at {width} px is {lay['scroll_width']} px wide"
    for t in lay["tables"]:
        fits = t["right"] <= width + 0.5
        assert fits or (t["scrollable"] and t["scroller_right"] <= width + 0.5), (page.name, width, t)
        if must_fit:
            assert fits, f"{page.name}: table ending in column {t['header']!r} ends at {t['right']} px > {width}"
    return lay


@pytest.mark.browser
@pytest.mark.slow
@pytest.mark.xdist_group("demo")
def test_demo_pages_in_browser(demo_run):
    """The daily page, the index and the mission overview of a three-day demo run, in headless Chromium at
    1400 px: self-contained (no script, no network), every table's last column on screen (before issue 18
    the daily page was 1695 px wide at 1400 px and the orbit-fit and maneuver tables lost their last
    columns), at 800 px the wide tables scroll inside their section; the daily page has the ground-track
    map, the index names every stage not ok, the mission page has its five plots."""
    root, cfg, dates = demo_run
    reports = root / "reports"
    page = reports / dates[-1] / "summary.html"
    html = page.read_text(encoding="utf-8")
    assert render.check_html(html) == []
    for title in ("Inputs received", "Orbit fit", "Ground-track error", "Next maneuver", "Roll profile",
                  "Ground track", "Yaw regime", "Coverage", "Products"):
        assert f">{title}" in html, title
    assert 'aria-label="ground track ' in html and "largest distance from the sub-satellite point" in html
    assert 'href="../mission.html"' in html
    index = (reports / "index.html").read_text(encoding="utf-8")
    assert render.check_html(index) == [] and 'href="mission.html"' in index
    from pipeline import runner

    n = len(runner.STAGES)
    assert f">{n}/{n}<" in index                    # every stage of the graph ok on these days
    mission = reports / "mission.html"
    mhtml = mission.read_text(encoding="utf-8")
    assert render.check_html(mhtml) == []
    for label in ("ground-track error (east positive) against the band", "worst roll-fit error per day",
                  "product files per day", "Δv per burn", "fuel left after each burn",
                  "Sun beta angle per day against the yaw threshold", "yaw regime"):
        assert f'aria-label="{label}' in mhtml, label
    assert f"{len(dates)} days)" in mhtml
    require_chromium()
    ARTIFACTS.mkdir(exist_ok=True)
    for p, name in ((page, f"demo_day_{dates[-1]}"), (reports / "index.html", "demo_index"), (mission, "demo_mission")):
        _assert_fits(p, 1400, must_fit=True)
        _assert_fits(p, 800, must_fit=False)
        png = ARTIFACTS / f"{name}_1400px.png"
        assert load_page(p, png, width=1400, height=5200) == []          # the whole page
        assert distinct_byte_values(png) > 8
        print(f"screenshot saved: {png}")


def test_index_problems_name_every_stage_not_ok():
    """9 of 10 stages recorded ok and one with no run record: the problems column says which (issue 18:
    it was empty on such a day); a failed or partial stage is named with its status."""
    from pipeline import runner
    from pipeline.stages import report

    runs = {s: {"status": "ok"} for s in runner.STAGES if s != "coverage"}
    assert report.stage_problems(runs) == ["coverage did not run"]
    runs["coverage"] = {"status": "skipped"}
    runs["products"] = {"status": "partial"}
    runs["orbit_fit"] = {"status": "failed"}
    assert report.stage_problems(runs) == ["orbit_fit failed", "products partial"]


@pytest.mark.xdist_group("demo")
def test_ground_track_map_distance_on_the_demos_third_day(demo_run):
    """The map note of the demo's third day (README "HTML": largest distance 0.31 km, median 0.08 km)
    against the same distance computed here from the tables with astropy (``EarthLocation`` geodetic of
    the predicted ITRF position, put on the ellipsoid, to the ``roll_profile`` target at the same epoch,
    every 30 s): the page's figures within 10 m of astropy's (the page prints 2 decimals of a km), and the
    README's within ~2x (the day's geometry: how far the orbit is from its RGT that day)."""
    import re

    import astropy.units as u
    import numpy as np
    import pyarrow.parquet as pq
    from astropy.coordinates import EarthLocation

    root, cfg, dates = demo_run
    d = dates[-1]
    html = (root / "reports" / d / "summary.html").read_text(encoding="utf-8")
    m = re.search(r"largest distance from the sub-satellite point to its reference target: ([0-9.]+) km "
                  r"\(median ([0-9.]+) km", html)
    assert m, "map note missing"
    page_max, page_med = float(m.group(1)), float(m.group(2))

    def table(name):
        return pq.read_table(sorted((root / name / f"date={d}").glob("*.parquet"))).to_pandas()

    pred = table("predicted_ephemeris").sort_values("epoch_tt_s").drop_duplicates("epoch_tt_s")
    roll = table("roll_profile").sort_values("epoch_tt_s")
    t0 = float(roll["epoch_tt_s"].iloc[0])
    pred = pred[((pred["epoch_tt_s"] - t0 + 1e-3) % 30.0) < 2e-3]
    pred["key"], roll["key"] = pred["epoch_tt_s"].round(3), roll["epoch_tt_s"].round(3)
    both = pred.merge(roll, on="key", suffixes=("", "_r"))
    loc = EarthLocation.from_geocentric(both["x_itrf_m"].to_numpy() * u.m, both["y_itrf_m"].to_numpy() * u.m,
                                        both["z_itrf_m"].to_numpy() * u.m)
    g = loc.to_geodetic("WGS84")
    foot = EarthLocation.from_geodetic(g.lon, g.lat, 0.0 * u.m, ellipsoid="WGS84")
    xyz = np.stack([foot.x.to_value(u.m), foot.y.to_value(u.m), foot.z.to_value(u.m)], axis=1)
    tgt = both[["target_x_itrf_m", "target_y_itrf_m", "target_z_itrf_m"]].to_numpy()
    dist_km = np.linalg.norm(xyz - tgt, axis=1) / 1e3
    print(f"\n{d}: page {page_max:.2f} / {page_med:.2f} km; astropy {np.nanmax(dist_km):.4f} / "
          f"{np.nanmedian(dist_km):.4f} km over {np.isfinite(dist_km).sum()} epochs")
    assert np.isfinite(dist_km).sum() > 2000
    assert abs(page_max - np.nanmax(dist_km)) < 0.01 and abs(page_med - np.nanmedian(dist_km)) < 0.01
    assert 0.155 < page_max < 0.62 and 0.04 < page_med < 0.16    # README: 0.31 / 0.08 km


def test_ground_track_map_geometry():
    """Equirectangular: lon −180..180 → the plot's left..right edge, lat 90..−90 → top..bottom; a track
    crossing the ±180° meridian is drawn as two polylines (no line across the map)."""
    import re

    out = svg.ground_track_map([{"lat_deg": [0.0, 10.0, 20.0, 30.0], "lon_deg": [170.0, 175.0, -175.0, -170.0],
                                 "label": "t"}], title="map", width=396, height=254)
    lines = re.findall(r'<polyline[^>]*points="([^"]+)"', out)
    assert len(lines) == 2
    pts = [[tuple(map(float, p.split(","))) for p in ln.split()] for ln in lines]
    pw, ph = 396 - 36 - 12, 254 - 40 - 34           # plot area 348 x 180 px: 1 px = 1.034° lon, 1° lat
    assert pts[0][0] == pytest.approx((36 + (170 + 180) / 360 * pw, 40 + 90 / 180 * ph), abs=0.06)
    assert pts[1][-1] == pytest.approx((36 + (-170 + 180) / 360 * pw, 40 + 60 / 180 * ph), abs=0.06)
    assert max(abs(a[0] - b[0]) for ln in pts for a, b in zip(ln, ln[1:])) < 0.1 * pw




def test_index_page_names_the_missing_stage(tmp_path):
    """The issue's case end to end: a day with 9 of the 10 stages recorded ok; the index says "9/10" and
    "coverage did not run"; a campaign folder under reports/ is not listed as a day."""
    import datetime as dt

    import pyarrow as pa

    from pipeline import config as cfgmod
    from pipeline import runner
    from pipeline.stages import report
    from pipeline.stages.base import StageContext
    from pipeline.warehouse import Warehouse
    from schemas import base as schemas

    wh = Warehouse(tmp_path / "wh")
    t0 = dt.datetime(2025, 10, 1, tzinfo=dt.timezone.utc)
    for stage in runner.STAGES:
        if stage == "coverage":
            continue
        row = dict(run_id="r", stage=stage, date="2025-10-01", satellite="L99", status="ok", reason="first run",
                   message="", warnings_json="[]", inputs_json="[]", inputs_sha256="x", config_sha256="y",
                   outputs_json="[]", rows=1, started_utc=t0, ended_utc=t0, duration_s=0.1)
        wh.write("runs", pa.Table.from_pylist([row], schema=schemas.get("runs").schema), date="2025-10-01",
                 part=f"stage-{stage}", refresh=False)
    (wh.root / "reports" / "2025-10-01").mkdir(parents=True)
    (wh.root / "reports" / "campaigns").mkdir()
    cfg = cfgmod.load_mission()
    html = report._index(StageContext("2025-10-02", cfg, wh, "L99"))
    assert render.check_html(html) == []
    n = len(runner.STAGES)
    assert f">{n - 1}/{n}<" in html and "coverage did not run" in html
    assert "campaigns" not in html
