"""Fuzz: Ephemeris readers (SP3-a/c/d, CCSDS OEM KVN/XML, CPF, CSV profiles, the RINEX refusal, content detection).

Each reader gets mutated real inputs (tests/fuzz/harness.py: truncation, byte flips, swapped/duplicated/
reversed lines, huge numbers, NaN, latin-1/UTF-16, CRLF, BOM, empty ...); the only allowed outcomes are a
valid parse or the reader's documented error naming the file and a line within it, within the target's
time limit and traced-memory bound (tests/fuzz/targets.py). Deterministic (derandomized hypothesis)."""
from __future__ import annotations

import pytest

from fuzz.harness import fuzz_test, print_stats, seeds_test

NAMES = ['sp3', 'sp3_gnss', 'oem_kvn', 'oem_xml', 'cpf', 'csv_ephem', 'rinex_obs', 'detect_any']


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    print_stats(NAMES)


test_seeds_parse = seeds_test(NAMES)
test_fuzz_sp3 = fuzz_test("sp3")
test_fuzz_sp3_gnss = fuzz_test("sp3_gnss")
test_fuzz_oem_kvn = fuzz_test("oem_kvn")
test_fuzz_oem_xml = fuzz_test("oem_xml")
test_fuzz_cpf = fuzz_test("cpf")
test_fuzz_csv_ephem = fuzz_test("csv_ephem")
test_fuzz_rinex_obs = fuzz_test("rinex_obs")
test_fuzz_detect_any = fuzz_test("detect_any")
