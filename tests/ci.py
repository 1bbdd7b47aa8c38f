"""Skip-or-fail for a missing reference (../shared, Orekit, Chromium, Airflow, skyfield's DE430 excerpt).

Locally a missing reference skips with its reason; under ``CI=true`` (any of true/1/yes) it FAILS, so a
CI run cannot pass with a check that did not run (issue 19)."""
from __future__ import annotations

import importlib
import os

import pytest


def in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


def missing(reason: str) -> None:
    """Skip (locally) or fail (CI=true) because a reference the test needs is not there."""
    if in_ci():
        pytest.fail(f"CI=true and a reference is missing: {reason}", pytrace=False)
    pytest.skip(reason)


def require_path(path):
    """The reference file or folder ``path`` (returned), else skip (locally) or fail (CI=true)."""
    from pathlib import Path

    if not Path(path).exists():
        missing(f"reference data not found: {path}")
    return path


def require_module(name: str, reason: str):
    """``pytest.importorskip`` that fails under CI=true; returns the module."""
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        missing(f"{reason} ({exc})")
