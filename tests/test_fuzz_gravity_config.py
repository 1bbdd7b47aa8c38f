"""Fuzz: Gravity-model readers (ICGEM .gfc, NGA EGM) and the mission configuration (TOML file, --set items).

Each reader gets mutated real inputs (tests/fuzz/harness.py: truncation, byte flips, swapped/duplicated/
reversed lines, huge numbers, NaN, latin-1/UTF-16, CRLF, BOM, empty ...); the only allowed outcomes are a
valid parse or the reader's documented error naming the file and a line within it, within the target's
time limit and traced-memory bound (tests/fuzz/targets.py). Deterministic (derandomized hypothesis)."""
from __future__ import annotations

import pytest

from fuzz.harness import fuzz_test, print_stats, seeds_test

NAMES = ['gravity_gfc', 'gravity_egm', 'mission_toml', 'mission_set']


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    print_stats(NAMES)


test_seeds_parse = seeds_test(NAMES)
test_fuzz_gravity_gfc = fuzz_test("gravity_gfc")
test_fuzz_gravity_egm = fuzz_test("gravity_egm")
test_fuzz_mission_toml = fuzz_test("mission_toml")
test_fuzz_mission_set = fuzz_test("mission_set")
