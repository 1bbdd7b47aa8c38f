"""The generic uplink load format: CRC standard vector, byte-exact round trip, every single-character
corruption detected, and strict refusal of malformed loads with the line number."""
from __future__ import annotations

import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from products.uplink.format import (LoadFormatError, LoadHeader, crc32_text, parse_load, write_load)
from schemas.uplink import CRC_CHECK_123456789, ROLL_POLYNOMIAL_SET


def _header(n_from="2025-10-01T00:00:00Z", n_to="2025-10-02T00:00:00Z"):
    return LoadHeader("RGTOPS-DEMO", "L99", "ROLL_POLYNOMIAL_SET", "ROLL-20251001-01",
                      np.datetime64("2025-09-30T18:00:00.123456", "ns"), np.datetime64(n_from[:-1], "ns"),
                      np.datetime64(n_to[:-1], "ns"))


def _sample(n_seg=3, n_coef=8, seed=1):
    rng = np.random.default_rng(seed)
    cols = ROLL_POLYNOMIAL_SET.columns_for(n_coef)
    t0 = np.datetime64("2025-10-01T00:00:00", "ns")
    recs = []
    for k in range(n_seg):
        coefs = tuple(float(x) for x in rng.normal(0, 100, n_coef) * 10.0 ** rng.integers(-12, 3, n_coef))
        recs.append((k, t0 + np.timedelta64(4320 * k, "s"), 4320.0, n_coef - 1, "CHEBYSHEV") + coefs)
    return cols, recs


def test_crc_is_crc32_iso_hdlc_check_value():
    # CRC catalogue (Greg Cook, "CRC-32/ISO-HDLC"): check = CRC of ASCII "123456789" = 0xCBF43926
    assert crc32_text(b"123456789") == CRC_CHECK_123456789 == 0xCBF43926


def test_round_trip_byte_identical_and_values_exact():
    cols, recs = _sample()
    text = write_load(_header(), cols, recs)
    p = parse_load(text)
    assert write_load(p.header, p.columns, p.records) == text
    assert p.record_count == 3
    # sci16 carries 17 significant digits: every float64 coefficient comes back bit-identical
    for r_in, r_out in zip(recs, p.records):
        assert r_out[5:] == r_in[5:]
        assert r_out[1] == r_in[1]
    assert text.endswith(f"CRC32 {zlib.crc32(text.rsplit('CRC32', 1)[0].encode()):08x}\n")
    print(text)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1, max_size=12))
def test_any_float64_round_trips(values):
    cols = ROLL_POLYNOMIAL_SET.columns_for(len(values))
    rec = (0, np.datetime64("2025-10-01T00:00:00", "ns"), 4320.0, len(values) - 1, "CHEBYSHEV") + tuple(values)
    text = write_load(_header(), cols, [rec])
    p = parse_load(text)
    # bit-identical (including the sign of zero): sci16 = 17 significant digits
    assert np.array_equal(np.array(p.records[0][5:]).view(np.int64), np.array(values).view(np.int64))
    assert write_load(p.header, p.columns, p.records) == text


def test_every_single_character_change_is_refused():
    # Exhaustive: every position of the file, replaced by several different printable characters
    # (and by a non-ASCII byte). CRC-32 detects all bursts <= 32 bits, so each must raise.
    cols, recs = _sample(n_seg=2, n_coef=4)
    data = write_load(_header(), cols, recs).encode()
    subs = [ord(c) for c in "0 9+-.Ex\n"] + [0xE9]
    n_checked = 0
    for i in range(len(data)):
        for b in subs:
            if data[i] == b:
                continue
            bad = data[:i] + bytes([b]) + data[i + 1:]
            with pytest.raises(LoadFormatError):
                parse_load(bad)
            n_checked += 1
    print(f"{n_checked} single-character corruptions of a {len(data)}-byte load: all refused")
    # the README's figure: 752 positions x the 10 substitutes, less the positions already holding one
    assert (len(data), n_checked) == (752, 7288)


def _recrc(body: str) -> str:
    return body + f"CRC32 {zlib.crc32(body.encode()):08x}\n"


def _body(text: str) -> str:
    return text[: text.rindex("CRC32 ")]


@pytest.mark.parametrize("mutate, line, words", [
    (lambda b: b.replace("RECORD_COUNT 3", "RECORD_COUNT 4"), 9, "RECORD_COUNT 4 but 3"),
    (lambda b: b.replace(" CHEBYSHEV", " CHEBYSHEV 1.0", 1), 11, "fields for"),
    (lambda b: b.replace("4320.000000", "4320.00", 1), 11, "duration_s"),
    (lambda b: b.replace("4320.000000", "4,320.000", 1), 11, "duration_s"),
    (lambda b: b.replace("T00:00:00.000000Z", "T00:00:00Z", 1), 7, "VALID_FROM_UTC"),
    (lambda b: b.replace("LOAD_TYPE ROLL_POLYNOMIAL_SET", "LOAD_TYPE BOGUS"), 4, "unknown load type"),
    (lambda b: b.replace(":arcsec:sci16", ":deg:sci16", 1), 10, "columns of ROLL_POLYNOMIAL_SET"),
    (lambda b: b.replace("SPACECRAFT L99\n", ""), 3, "SPACECRAFT"),
    (lambda b: b.replace("REC 1 ", "REC 01 ", 1), 12, "segment"),
])
def test_malformed_but_correct_crc_is_refused_with_line(mutate, line, words):
    cols, recs = _sample()
    bad = _recrc(mutate(_body(write_load(_header(), cols, recs))))
    with pytest.raises(LoadFormatError) as ei:
        parse_load(bad, file="x.load")
    assert ei.value.line == line and words in ei.value.reason, str(ei.value)
    assert str(ei.value).startswith(f"x.load:{line}:")


def test_nan_coefficient_cannot_be_written_and_crlf_refused():
    cols, recs = _sample(n_seg=1)
    bad = list(recs[0])
    bad[6] = float("nan")
    with pytest.raises(ValueError, match="not finite"):
        write_load(_header(), cols, [tuple(bad)])
    text = write_load(_header(), cols, recs)
    with pytest.raises(LoadFormatError, match="CR or TAB"):
        parse_load(text.replace("\n", "\r\n"))
    with pytest.raises(ValueError, match="before VALID_FROM_UTC"):
        write_load(_header("2025-10-02T00:00:00Z", "2025-10-01T00:00:00Z"), cols, recs)
