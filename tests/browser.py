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
