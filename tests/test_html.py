"""HTML summaries: autoescaped, self-contained, and checked in a real browser (headless Chromium)."""
from __future__ import annotations

from pathlib import Path

import pytest

from browser import chromium, distinct_byte_values, load_page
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
    if not chromium():
        pytest.skip("headless Chromium not installed (apt-get install chromium): browser check not run")
    page = tmp_path / "summary.html"
    page.write_text(render.render_daily(_context("DEMO <b>bold</b>")), encoding="utf-8")
    ARTIFACTS.mkdir(exist_ok=True)
    png = ARTIFACTS / "html_unit_page.png"
    errors = load_page(page, png)
    assert errors == []
    assert distinct_byte_values(png) > 8, "screenshot is blank"


@pytest.mark.browser
@pytest.mark.slow
@pytest.mark.xdist_group("demo")
def test_demo_day_page_in_browser(demo_day):
    root, cfg, dates = demo_day[:3]      # the session's demo day (read-only): the page is only read
    page = root / "reports" / dates[0] / "summary.html"
    html = page.read_text(encoding="utf-8")
    assert render.check_html(html) == []
    for title in ("Inputs received", "Orbit fit", "Ground-track error", "Next maneuver", "Roll profile",
                  "Yaw regime", "Coverage", "Products"):
        assert title in html
    assert "<svg" in html
    if not chromium():
        pytest.skip("headless Chromium not installed (apt-get install chromium): browser check not run")
    ARTIFACTS.mkdir(exist_ok=True)
    png = ARTIFACTS / f"demo_day_{dates[0]}.png"
    assert load_page(page, png) == []
    assert distinct_byte_values(png) > 8
    print(f"screenshot saved: {png}")
