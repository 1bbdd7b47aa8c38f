"""Headless Chromium for page checks (Debian's ``chromium``): screenshot + console errors of a local file."""
from __future__ import annotations

import re
import shutil
import struct
import subprocess
import tempfile
import zlib
from pathlib import Path

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-quic",
         "--no-first-run", "--disable-component-update", "--disable-sync", "--hide-scrollbars"]


def chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def load_page(html: Path, png: Path, width: int = 1200, height: int = 2400) -> list[str]:
    """Load ``html`` in headless Chromium, save a screenshot, return console error lines."""
    exe = chromium()
    with tempfile.TemporaryDirectory() as profile:
        out = subprocess.run([exe, *FLAGS, f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
                              f"--window-size={width},{height}", f"--screenshot={png}", html.resolve().as_uri()],
                             capture_output=True, text=True, timeout=120)
    errors = [ln for ln in out.stderr.splitlines() if re.search(r"CONSOLE|Uncaught|ERR_FILE|net::ERR", ln)
              and "Fontconfig" not in ln]
    if not png.exists():
        errors.append(f"no screenshot written (exit {out.returncode}): {out.stderr[-500:]}")
    return errors


def png_pixels(path: Path) -> tuple[int, int, bytes]:
    """Decode a non-interlaced 8-bit RGB/RGBA PNG to raw scanlines (filter bytes kept) — enough to tell
    a blank page from a drawn one."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w, h = 8, b"", 0, 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h = struct.unpack(">II", chunk[:8])
        elif kind == b"IDAT":
            idat += chunk
        pos += 12 + n
    return w, h, zlib.decompress(idat)


def distinct_byte_values(path: Path) -> int:
    return len(set(png_pixels(path)[2]))


_LAYOUT_PROBE = """<script>(function(){var W=window.innerWidth,res={width:W,
scroll_width:document.documentElement.scrollWidth,tables:[]};
document.querySelectorAll('table').forEach(function(t){var r=t.getBoundingClientRect(),p=t.parentElement,sc=null;
while(p&&p!==document.body){var o=getComputedStyle(p).overflowX;if(o==='auto'||o==='scroll'){sc=p;break;}p=p.parentElement;}
var last=t.rows.length?t.rows[0].cells[t.rows[0].cells.length-1]:null;
res.tables.push({right:r.right,columns:t.rows.length?t.rows[0].cells.length:0,
header:last?last.textContent:'',scroller_right:sc?sc.getBoundingClientRect().right:null,
scrollable:sc?(sc.scrollWidth>sc.clientWidth):false});});
document.body.setAttribute('data-layout',JSON.stringify(res));})();</script>"""


def layout(html: Path, width: int = 1400, height: int = 2400) -> dict:
    """Lay out a page in headless Chromium at ``width`` px and measure it: the document's scroll width and,
    for every <table>, its right edge, its column count and the right edge of the nearest ancestor that
    scrolls horizontally (overflow-x auto/scroll), if any. The page itself has no script: a copy with a
    measuring script appended is loaded (``--dump-dom``) and the numbers read back from the DOM."""
    import json

    exe = chromium()
    text = html.read_text(encoding="utf-8")
    probe = text.replace("</body>", _LAYOUT_PROBE + "</body>") if "</body>" in text else text + _LAYOUT_PROBE
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / ("probe-" + html.name)
        page.write_text(probe, encoding="utf-8")
        out = subprocess.run([exe, *FLAGS, f"--user-data-dir={tmp}/profile", f"--window-size={width},{height}",
                              "--dump-dom", page.resolve().as_uri()], capture_output=True, text=True, timeout=120)
    m = re.search(r'data-layout="([^"]*)"', out.stdout)
    if not m:
        raise AssertionError(f"layout probe gave no result (exit {out.returncode}): {out.stderr[-400:]}")
    import html as _html

    return json.loads(_html.unescape(m.group(1)))


def require_chromium():
    """Skip without headless Chromium, except under CI=true where a missing browser is a failure."""
    from ci import missing

    if chromium():
        return
    missing("headless Chromium not installed (apt-get install chromium): browser check not run")
