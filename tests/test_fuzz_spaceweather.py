"""Fuzz: Space-weather readers (CelesTrak CSV and CSSI text, DRAO, GFZ, MSAFE, the JB2008 refusal).

Each reader gets mutated real inputs (tests/fuzz/harness.py: truncation, byte flips, swapped/duplicated/
reversed lines, huge numbers, NaN, latin-1/UTF-16, CRLF, BOM, empty ...); the only allowed outcomes are a
valid parse or the reader's documented error naming the file and a line within it, within the target's
time limit and traced-memory bound (tests/fuzz/targets.py). Deterministic (derandomized hypothesis)."""
from __future__ import annotations

import pytest

from fuzz.harness import fuzz_test, print_stats, seeds_test

NAMES = ['celestrak_csv', 'celestrak_cssi', 'drao', 'gfz', 'msafe', 'jb2008']


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    print_stats(NAMES)


test_seeds_parse = seeds_test(NAMES)
test_fuzz_celestrak_csv = fuzz_test("celestrak_csv")
test_fuzz_celestrak_cssi = fuzz_test("celestrak_cssi")
test_fuzz_drao = fuzz_test("drao")
test_fuzz_gfz = fuzz_test("gfz")
test_fuzz_msafe = fuzz_test("msafe")
test_fuzz_jb2008 = fuzz_test("jb2008")
