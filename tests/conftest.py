"""Shared test fixtures: paths to the staged real data, a temporary warehouse, and the Orekit oracle."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("RGTOPS_SHARED", ROOT.parent / "shared"))
DATA = SHARED / "data"
ARTIFACTS = ROOT / "artifacts"


@pytest.fixture(scope="session")
def data_dir() -> Path:
    if not DATA.exists():
        pytest.skip(f"shared data folder not found at {DATA}")
    return DATA


@pytest.fixture
def warehouse(tmp_path):
    from pipeline.warehouse import Warehouse

    return Warehouse(tmp_path / "wh")
