"""The ordered list of input formats and content-based detection.

``FORMAT_MODULES`` names modules under :mod:`pipeline.ingest`; each defines ``FORMAT``, ``detect(head,
name)`` and ``parse(data, source, options)`` (:mod:`pipeline.ingest.base`). Modules are imported lazily;
a name whose module does not exist (yet) is skipped. Order matters only where two detectors could both
accept a file: the more specific one comes first. Detection looks at the content (the first
:data:`HEAD_BYTES` bytes); the name is passed only as a hint for formats with no signature (CSV profiles).
"""
from __future__ import annotations

import importlib
from types import ModuleType

HEAD_BYTES = 8192

FORMAT_MODULES = [
    "sp3",
    "oem",
    "cpf",
    "rinex_obs",      # recognised only to be refused with a reason (GPS receiver observations)
    "celestrak_sw",
    "drao",
    "gfz",
    "msafe",
    "jb2008",         # SOLFSMY / DTCFILE: recognised only to be refused (JB2008 indices unused)
    "solfsmy",
    "dtc",
    "kml_rgt",
    "opm",            # CCSDS OPM with maneuver blocks: commanded maneuvers
    "reftrack_csv",
    "csv_ephem",      # last: CSV profiles have the weakest signature
]


def format_modules() -> list[ModuleType]:
    """The importable format modules, in :data:`FORMAT_MODULES` order."""
    mods = []
    for name in FORMAT_MODULES:
        try:
            mods.append(importlib.import_module(f"pipeline.ingest.{name}"))
        except ModuleNotFoundError as exc:
            if exc.name != f"pipeline.ingest.{name}":
                raise
    return mods


def detect_format(head: bytes, name: str = "") -> ModuleType | None:
    """The first module whose ``detect(head, name)`` is true, or None."""
    for mod in format_modules():
        if mod.detect(head, name):
            return mod
    return None


def known_formats() -> list[str]:
    return [m.FORMAT for m in format_modules()]
