"""Roll polynomial set load: byte-exact round trip, CRC over single-character changes, refusal at
verification of a corrupted coefficient (with a valid CRC) and of a set that misses the tolerance."""
from __future__ import annotations

import re
import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ops import polyfit as pf
from ops import timescales as ts
from ops.roll import roll_profile
from ops.scenarios import glas_scenario
from products.uplink.format import LoadFormatError, parse_load, write_load
from products.uplink.roll import parse_roll_load, verify_roll_load, write_roll_load


@pytest.fixture(scope="module")
def case():
    t0, _ = ts.utc_day_bounds_tt_s("2025-10-01")
    sc = glas_scenario(t0, 6 * 4320.0, 1.0)
    rp = roll_profile(sc.t_tt_s, sc.r_cur_gcrf_m, sc.v_cur_gcrf_mps, sc.track_itrf_m,
                      gcrf_to_itrf=sc.gcrf_to_itrf)
    t, y = rp.t_tt_s[:-1], rp.roll_arcsec[:-1]
    segs = pf.fit_fixed(t, y, t0, t0 + 6 * 4320.0, 4320.0, 7)
    text = write_roll_load(segs, mission="RGTOPS-DEMO", spacecraft="L99", load_id="ROLL-20251001",
                           creation_utc=np.datetime64("2025-09-30T20:00:00", "ns"))
    return t, y, segs, text


def test_round_trip_byte_identical(case):
    t, y, segs, text = case
    p = parse_load(text)
    assert write_load(p.header, p.columns, p.records) == text
    load = parse_roll_load(text)
    again = write_roll_load(load.segments, mission=load.header.mission, spacecraft=load.header.spacecraft,
                            load_id=load.header.load_id, creation_utc=load.header.creation_utc,
                            valid_from_utc=load.header.valid_from_utc, valid_to_utc=load.header.valid_to_utc)
    assert again == text
    # coefficients survive bit for bit; time tags to the microsecond (the UTC label resolution)
    for a, b in zip(segs, load.segments):
        assert a.coefs == b.coefs and a.order == b.order
        assert abs(a.start_tt_s - b.start_tt_s) < 1e-6
    print("\n" + "\n".join(text.splitlines()[:12]) + "\n...")


def test_verification_releases_a_good_load(case):
    t, y, segs, text = case
    v = verify_roll_load(text, t, y, tolerance_arcsec=5.0)
    print(v.message())
    assert v.released and v.n_samples == t.size and v.max_error_arcsec < 5.0
    # reconstructing from the parsed load equals evaluating the in-memory set (to rounding, 1e-9 arcsec)
    assert abs(v.max_error_arcsec - pf.set_errors(segs, t, y)[0]) < 1e-9


@settings(max_examples=300, deadline=None)
@given(pos=st.integers(min_value=0), ch=st.characters(min_codepoint=32, max_codepoint=126))
def test_crc_catches_any_single_changed_character(case, pos, ch):
    text = case[3]
    pos %= len(text)
    if text[pos] == ch:
        return
    bad = text[:pos] + ch + text[pos + 1:]
    with pytest.raises(LoadFormatError):
        parse_roll_load(bad)


def _recrc(text: str, body_edit) -> str:
    body = text[: text.rindex("CRC32 ")]
    body = body_edit(body)
    return body + f"CRC32 {zlib.crc32(body.encode()):08x}\n"


def test_corrupted_coefficient_refused_at_verification(case):
    t, y, segs, text = case
    lines = text.split("\n")
    rec = lines[12].split(" ")                     # line 13: segment 2
    c3 = rec[9]                                    # c3_arcsec
    mant = re.match(r"([+-]\d\.)(\d)(.*)", c3)
    new_digit = str((int(mant.group(2)) + 1) % 10)
    rec[9] = mant.group(1) + new_digit + mant.group(3)

    def edit(body):
        bl = body.split("\n")
        bl[12] = " ".join(rec)
        return "\n".join(bl)

    bad = _recrc(text, edit)                       # a consistent CRC: only verification can catch it
    parse_roll_load(bad)
    v = verify_roll_load(bad, t, y, tolerance_arcsec=5.0)
    print(f"\ncorrupted c3 of segment 2 ({c3} -> {rec[9]}): {v.message()}")
    assert not v.released and "max deviation" in v.reason and v.max_error_arcsec > 5.0
    # and the same change without fixing the CRC is refused as corrupted
    raw = text.replace(c3, rec[9], 1)
    v2 = verify_roll_load(raw, t, y)
    assert not v2.released and "CRC mismatch" in v2.reason


def test_refusals(case):
    t, y, segs, text = case
    # a set that misses the tolerance (order 2 over 1.2 h) is not released, and says why
    low = pf.fit_fixed(t, y, segs[0].start_tt_s, segs[-1].end_tt_s, 4320.0, 2)
    v = verify_roll_load(write_roll_load(low, mission="M", spacecraft="S", load_id="L",
                                         creation_utc="2025-09-30T00:00:00Z"), t, y, 5.0)
    assert not v.released and "tolerance" in v.reason
    # non-contiguous segments are a format error (line of the offending record)
    bad = _recrc(text, lambda b: b.replace("REC 1 2025-10-01T01:12:00.000000Z",
                                           "REC 1 2025-10-01T01:12:01.000000Z"))
    with pytest.raises(LoadFormatError, match="contiguous") as ei:
        parse_roll_load(bad)
    assert ei.value.line == 12
    # truth epochs outside the set's coverage: not released
    v3 = verify_roll_load(text, t, y, 5.0)
    assert v3.released
    tt = np.concatenate([t, [t[-1] + 1.0]])
    yy = np.concatenate([y, [0.0]])
    assert verify_roll_load(text, tt, yy, 5.0).n_samples == t.size   # outside validity: ignored


@pytest.mark.slow
def test_stages_write_profile_polynomials_and_a_verified_load(warehouse, tmp_path):
    """roll_profile + roll_polynomials stages on a warehouse holding a 60 s predicted_ephemeris of the
    memo's current orbit for 2025-10-01 and the reference track ingested from an rgtops CSV file."""
    import pyarrow as pa

    from pipeline.config import load_mission
    from pipeline.ingest.reftrack_csv import write_csv
    from pipeline.ingest.service import ingest_files
    from pipeline.stages import roll_polynomials, roll_profile as rp_stage
    from pipeline.stages.base import StageContext
    from products.verify import verify_product
    from schemas import base as schemas

    date = "2025-10-01"
    t0, t1 = ts.utc_day_bounds_tt_s(date)
    sc = glas_scenario(t0 - 600.0, 86400.0 + 1200.0, 1.0)
    k = slice(0, None, 60)
    utc = ts.tt_s_to_utc(sc.t_tt_s[k])
    n = utc.size
    pe = pa.table({"object_id": ["L99"] * n, "epoch_utc": pa.array(utc, pa.timestamp("ns", tz="UTC")),
                   "epoch_tt_s": sc.t_tt_s[k],
                   **{c: sc.r_cur_gcrf_m[k][:, i] for i, c in enumerate(("x_m", "y_m", "z_m"))},
                   **{c: sc.v_cur_gcrf_mps[k][:, i] for i, c in enumerate(("vx_mps", "vy_mps", "vz_mps"))}})
    warehouse.write("predicted_ephemeris", schemas.get("predicted_ephemeris").conform(pe), date=date)
    f = tmp_path / "ref.csv"
    f.write_bytes(write_csv(np.ones(sc.t_tt_s.size, int), sc.track_lat_deg, sc.track_lon_deg, sc.track_h_m,
                            ts.tt_s_to_utc(sc.t_tt_s)))
    assert all(o.status == "accepted" for o in ingest_files(warehouse, [f])), "reference track ingest"
    ctx = StageContext(date, load_mission(), warehouse, "L99")
    r1 = rp_stage.run(ctx)
    assert r1.status == "ok", r1.message
    prof = warehouse.read("roll_profile", [date])
    assert prof.num_rows == 86400 and set(prof.column("status").to_pylist()) == {"ok"}
    r2 = roll_polynomials.run(ctx)
    print(f"\nroll_profile: {r1.message}\nroll_polynomials: {r2.message}")
    assert r2.status == "ok" and "released" in r2.message
    polys = warehouse.read("roll_polynomials", [date])
    assert polys.num_rows == 20 and max(polys.column("max_error_arcsec").to_pylist()) < 5.0
    load = warehouse.root / "products" / date / f"roll_{date}.load"
    v = verify_product(load, warehouse, date)
    assert v.ok and v.kind == "roll_load", v.message
    # deterministic: a second run writes the same load bytes
    before = load.read_bytes()
    roll_polynomials.run(ctx)
    assert load.read_bytes() == before
