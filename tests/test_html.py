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


def _drawn_points(plot: str) -> list[tuple[float, float]]:
    """The (x, y) pixel points of a plot's marker paths (``M x y h0``) and polylines."""
    import re

    pts = [(float(a), float(b)) for a, b in re.findall(r"M(-?[\d.]+) (-?[\d.]+)h0", plot)]
    for line in re.findall(r'points="([^"]*)"', plot):
        pts += [tuple(map(float, p.split(","))) for p in line.split()]
    return pts


@pytest.mark.parametrize("markers", [True, False])
def test_a_long_series_keeps_its_extremes_on_the_page(markers):
    """A year of node errors (5496 points, a page draws at most ``svg.MAX_POINTS`` per series): the
    one node beyond the band (an excursion of 1 in 5496) and the lowest one are still drawn — the
    highest and the lowest pixel of the plot are theirs — and the rest is thinned to ≤ 2000 points.
    Markers are one path per series (a dot per point), not one element per point. Evenly spaced
    picks, the former thinning, drew index 0, 2.75, 5.5 … and lost the excursion at 4001."""
    import numpy as np

    x = np.arange(5496) / 15.0
    y = 400.0 * np.sin(x / 9.0)
    y[4001], y[1234] = 1180.0, -990.0          # beyond the ±1000 m band; the lowest
    plot = svg.line_plot([{"x": x, "y": y, "label": "node error", "markers": markers}], title="t",
                         xlabel="days", ylabel="m", hbands=[(-1000.0, 1000.0)])
    pts = _drawn_points(plot)
    assert 1000 < len(pts) <= svg.MAX_POINTS
    top = min(pts, key=lambda p: p[1])          # pixel y grows downward
    low = max(pts, key=lambda p: p[1])
    assert top == _drawn_points(svg.line_plot([{"x": x[[0, 4001, -1]], "y": y[[0, 4001, -1]], "markers": markers}],
                                              title="t", xlabel="d", ylabel="m", hbands=[(-1000.0, 1000.0)]))[1]
    assert low[1] > top[1] and abs(low[0] - (64 + (x[1234] - x[0]) / (x[-1] - x[0]) * 640)) < 0.06
    assert plot.count("<circle") == 0 and plot.count("<path") == (1 if markers else 0)
    assert render.check_html("<!DOCTYPE html>" + plot) == []


def test_mission_page_keeps_the_burns_of_a_pending_day(tmp_path):
    """The mission page lists each burn as last planned before its ignition: a day's plan supersedes
    the earlier-planned burns not yet ignited — but a day that made no plan does not. The demo's burn
    days are such days (a commanded maneuver pending, ``maneuver_plan.is_pending``): on the design
    before ``plan_made`` the burn day dropped its own burns, and the year's overview listed 8 of the
    batch's 69 planned burns. Here (day digests as the report writes them): planned on 1 October,
    re-planned on the 2nd, flown on the 3rd while pending → listed once, as planned on the 2nd; a burn
    planned on the 5th for the 9th and dropped by the 6th's plan (no burn in the horizon) → not listed."""
    import json

    from pipeline import config as cfgmod
    from pipeline.stages import report
    from pipeline.stages.base import StageContext
    from pipeline.warehouse import Warehouse

    wh = Warehouse(tmp_path / "wh")

    def digest(d, burns, plan_made=True):
        f = wh.root / "reports" / d / report.DIGEST
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(json.dumps({"date": d, "plan_made": plan_made, "burns": [
            {"maneuver_id": f"M{d}", "burn_index": 1, "ignition_utc": ign, "dv_mps": dv, "fuel_kg": 0.04,
             "mass_after_kg": 499.9, "verified": True} for ign, dv in burns]}))

    digest("2025-10-01", [("2025-10-03T00:30:00Z", 0.081)])
    digest("2025-10-02", [("2025-10-03T00:30:00Z", 0.079)])
    digest("2025-10-03", [], plan_made=False)
    digest("2025-10-04", [])
    digest("2025-10-05", [("2025-10-09T12:00:00Z", 0.05)])
    digest("2025-10-06", [])
    ctx = StageContext("2025-10-06", cfgmod.load_mission(), wh, "L99")
    sec = next(s for s in report.mission_context(ctx)["sections"] if s["title"].startswith("Maneuvers"))
    assert [(r["ignition_utc"], r["planned_on"], r["dv_mps"]) for r in sec["rows"]] == \
        [("2025-10-03T00:30:00Z", "2025-10-02", "0.079")]
    # the digest's flag from the day's maneuver_plan rows: the pending row (its message as the stage
    # writes it), a plan with no burn in the horizon, no rows at all (the stage failed)
    from pipeline.stages import maneuver_plan as mp

    pending = mp.pending_table("2025-10-03", "L99", 1000.0,
                               f"commanded maneuver M pending: {mp.PENDING_NOTE}").to_pylist()
    none = [{**pending[0], "message": "no maneuver needed in the 20-day horizon"}]
    flags = [report.day_digest("2025-10-03", None, [], man, [], {})["plan_made"] for man in (pending, none, [])]
    assert flags == [False, True, False]


def test_mission_history_memos_follow_the_partitions(tmp_path):
    """The mission page's rows of ``ground_track_error`` and ``products`` come from one memo per day
    (``reports/.mission/<day>.json``) while that day's partitions are unchanged (the digest of their
    recorded sha256), and from the partitions once they change: a memo whose rows were altered is
    what is read (it is used) until its day is re-written, then the partition's rows again."""
    import json

    from pipeline.stages import report
    from pipeline.warehouse import Warehouse
    from tables import filled_rows

    wh = Warehouse(tmp_path / "wh", auto_refresh=False)
    for d, e in (("2025-10-01", [-120.5, 80.25]), ("2025-10-02", [300.0])):
        wh.write("ground_track_error", filled_rows("ground_track_error", len(e), d, error_m=e), date=d)
    wh.write("products", filled_rows("products", 1, "2025-10-02", kind=["roll_load"]), date="2025-10-02")
    h = report.mission_history(wh)
    assert sorted(h) == ["2025-10-01", "2025-10-02"]
    assert h["2025-10-01"]["gte"]["error_m"] == [-120.5, 80.25] and h["2025-10-01"]["products"] == []
    assert [p["kind"] for p in h["2025-10-02"]["products"]] == ["roll_load"]
    memo = wh.root / "reports" / report.MISSION_MEMO / "2025-10-01.json"
    m = json.loads(memo.read_text())
    m["rows"]["gte"]["error_m"] = [1.0, 2.0]
    memo.write_text(json.dumps(m))
    assert report.mission_history(wh)["2025-10-01"]["gte"]["error_m"] == [1.0, 2.0]     # the memo, unchanged key
    wh.write("ground_track_error", filled_rows("ground_track_error", 1, "2025-10-01", error_m=[-7.0]), date="2025-10-01")
    h = report.mission_history(wh)
    assert h["2025-10-01"]["gte"]["error_m"] == [-7.0] and h["2025-10-02"]["gte"]["error_m"] == [300.0]
