"""HTML pages from warehouse data: jinja2 with autoescape on, plots as inline SVG, no network resources.

``render_daily(context) -> str``, ``render_index(context) -> str`` and ``render_mission(context) -> str``; ``verify_product`` checks a page
is well-formed HTML that loads nothing from outside (no ``src``/``href`` to another host, no scripts).
"""
from __future__ import annotations

from html.parser import HTMLParser
from pathlib import Path

import jinja2

_ENV = jinja2.Environment(
    loader=jinja2.FileSystemLoader(str(Path(__file__).parent / "templates")),
    autoescape=True, undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
    keep_trailing_newline=True,
)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rgtops")
    except PackageNotFoundError:
        return "dev"


def render_daily(context: dict) -> str:
    return _ENV.get_template("daily.html.j2").render(version=_version(), **context)


def render_index(context: dict) -> str:
    return _ENV.get_template("index.html.j2").render(version=_version(), **context)


def render_mission(context: dict) -> str:
    """The mission overview page (``reports/mission.html``, ``pipeline.stages.report.mission_context``)."""
    return _ENV.get_template("mission.html.j2").render(version=_version(), **context)


class _Checker(HTMLParser):
    def __init__(self):
        super().__init__()
        self.problems: list[str] = []

    def handle_starttag(self, tag, attrs):
        if tag == "script":
            self.problems.append("contains a <script>")
        for k, v in attrs:
            if k in ("src", "href") and v and ("://" in v or v.startswith("//")):
                self.problems.append(f"<{tag} {k}={v!r}> loads from the network")


def check_html(text: str) -> list[str]:
    c = _Checker()
    c.feed(text)
    c.close()
    if not text.lstrip().lower().startswith("<!doctype html>"):
        c.problems.append("no <!DOCTYPE html>")
    return c.problems


def verify_product(path: Path, warehouse, date: str) -> tuple[bool, str]:
    problems = check_html(path.read_text(encoding="utf-8"))
    return (not problems, "self-contained HTML" if not problems else "; ".join(problems))


def render_campaign(context: dict) -> str:
    """The campaign summary page (``pipeline.campaign.page_context``)."""
    return _ENV.get_template("campaign.html.j2").render(version=_version(), **context)
