"""Product verification registry: which verifier re-parses and re-checks each kind of rendered file.

Stages write their products to ``<warehouse>/products/<date>/``. A product's kind comes from its file
name (:data:`KINDS`); its verifier is a function ``verify(path, warehouse, date) -> (ok, message)``
that parses the file back with the project's own parser and compares it with the stored truth
(the warehouse tables of that date). The ``products`` stage and ``rgtops verify`` both call
:func:`verify_product`.
"""
from __future__ import annotations

import fnmatch
import importlib
import inspect
import re
import zlib
from dataclasses import dataclass
from pathlib import Path

# (file-name pattern, kind, producing stage, "module:function" of the verifier)
KINDS = [
    ("roll_*.load", "roll_load", "roll_polynomials", "products.uplink.roll:verify_product"),
    ("quaternions_*.load", "quaternion_load", "attitude", "products.uplink.quaternion:verify_product"),
    ("maneuver_*.load", "maneuver_load", "maneuver_plan", "products.uplink.maneuver:verify_product"),
    ("*.oem", "oem", "prediction", "products.ccsds.oem:verify_product"),
    ("*.aem", "aem", "attitude", "products.ccsds.aem:verify_product"),
    ("*.opm", "opm", "maneuver_plan", "products.ccsds.opm:verify_product"),
    ("*.html", "html", "report", "products.html.render:verify_product"),
]


@dataclass
class Verification:
    kind: str
    stage: str
    ok: bool
    message: str
    crc32: str | None


def classify(name: str) -> tuple[str, str, str] | None:
    for pattern, kind, stage, fn in KINDS:
        if fnmatch.fnmatch(name, pattern):
            return kind, stage, fn
    return None


def load_crc(text: str) -> str | None:
    """The CRC the trailer of an uplink load states (``CRC32 xxxxxxxx``), if any."""
    m = re.search(r"^CRC32\s+([0-9A-Fa-f]{8})\s*$", text, re.M)
    return m.group(1).upper() if m else None


def verify_product(path: Path, warehouse, date: str, config: dict | None = None) -> Verification:
    """Verify one rendered file; ``config`` (the run's mission config) gives the tolerances to verifiers
    that take it (the release manifest records it, so ``rgtops verify`` uses the same)."""
    kind = classify(path.name)
    if kind is None:
        return Verification("unknown", "", False, f"{path.name}: no verifier for this kind of file", None)
    kind_name, stage, target = kind
    crc = None
    if path.suffix == ".load":
        crc = load_crc(path.read_text(encoding="ascii", errors="replace"))
    mod_name, fn_name = target.split(":")
    try:
        fn = getattr(importlib.import_module(mod_name), fn_name)
    except (ModuleNotFoundError, AttributeError):
        return Verification(kind_name, stage, False, f"verifier {target} not available", crc)
    kwargs = {"config": config} if config is not None and "config" in inspect.signature(fn).parameters else {}
    try:
        ok, message = fn(path, warehouse, date, **kwargs)
    except Exception as exc:  # a verifier that breaks is a failed verification, with its reason
        ok, message = False, f"verification raised {type(exc).__name__}: {exc}"
    return Verification(kind_name, stage, bool(ok), message, crc)


def crc32_hex(data: bytes) -> str:
    """CRC-32/ISO-HDLC (polynomial 0x04C11DB7, reflected, init/xorout 0xFFFFFFFF) = zlib.crc32."""
    return f"{zlib.crc32(data) & 0xFFFFFFFF:08X}"
