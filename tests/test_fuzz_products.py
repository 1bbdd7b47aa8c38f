"""Fuzz: Product parsers (uplink load container and the roll/quaternion/maneuver loads with their CRC repaired after mutation so that field checks are reached, CCSDS AEM and OPM).

Each reader gets mutated real inputs (tests/fuzz/harness.py: truncation, byte flips, swapped/duplicated/
reversed lines, huge numbers, NaN, latin-1/UTF-16, CRLF, BOM, empty ...); the only allowed outcomes are a
valid parse or the reader's documented error naming the file and a line within it, within the target's
time limit and traced-memory bound (tests/fuzz/targets.py). Deterministic (derandomized hypothesis)."""
from __future__ import annotations

import pytest

from fuzz.harness import fuzz_test, print_stats, seeds_test

NAMES = ['uplink_load', 'roll_load', 'quaternion_load', 'maneuver_load', 'aem', 'opm']


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    print_stats(NAMES)


test_seeds_parse = seeds_test(NAMES)
test_fuzz_uplink_load = fuzz_test("uplink_load")
test_fuzz_roll_load = fuzz_test("roll_load")
test_fuzz_quaternion_load = fuzz_test("quaternion_load")
test_fuzz_maneuver_load = fuzz_test("maneuver_load")
test_fuzz_aem = fuzz_test("aem")
test_fuzz_opm = fuzz_test("opm")
