"""Fuzz: Reference-track and request readers (RGT KML, reference-track CSV v1, target requests, ESRI topography grid).

Each reader gets mutated real inputs (tests/fuzz/harness.py: truncation, byte flips, swapped/duplicated/
reversed lines, huge numbers, NaN, latin-1/UTF-16, CRLF, BOM, empty ...); the only allowed outcomes are a
valid parse or the reader's documented error naming the file and a line within it, within the target's
time limit and traced-memory bound (tests/fuzz/targets.py). Deterministic (derandomized hypothesis)."""
from __future__ import annotations

import pytest

from fuzz.harness import fuzz_test, print_stats, seeds_test

NAMES = ['kml', 'reftrack_csv', 'targets', 'topography']


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    print_stats(NAMES)


test_seeds_parse = seeds_test(NAMES)
test_fuzz_kml = fuzz_test("kml")
test_fuzz_reftrack_csv = fuzz_test("reftrack_csv")
test_fuzz_targets = fuzz_test("targets")
test_fuzz_topography = fuzz_test("topography")
