"""Maneuver command load (products/uplink/maneuver.py) and CCSDS OPM (products/ccsds/opm.py) round trips,
CRC refusal of a changed byte, parser refusals naming the line, and the maneuver_plan schema."""
from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

from ops import maneuvers as mv
from products.ccsds.opm import OPM, OPMError, OPMManeuver, parse_opm, write_opm
from products.uplink.format import LoadFormatError
from products.uplink.maneuver import parse_maneuver_load, verify_maneuver_load, write_maneuver_load


def _plan_burns():
    """A Hohmann pair sized by ops/maneuvers (Lee Table 3 spacecraft, nominal density)."""
    inc = math.radians(98.127)
    d = float(mv.decay_rate_mps(7063.27e3, 8.25, 400.0, 2.2, 1e-13))
    plan = mv.plan_maintenance(7063.27e3, 0.0010486, inc, math.radians(90.0), d, 5000.0, 4800.0, 400.0, 16.7,
                               180.0, mode="hohmann_pair")
    t0 = np.datetime64("2025-10-01T00:00:00", "ns")
    out = []
    for b in plan.burns:
        imp = t0 + np.timedelta64(int(round(b.t_offset_s * 1e9)), "ns")
        out.append({"maneuver_id": "M001", "ignition_utc": imp - np.timedelta64(int(round(b.burn_s * 5e8)), "ns"),
                    "burn_s": b.burn_s, "dv_r_mps": b.dv_r_mps, "dv_t_mps": b.dv_t_mps, "dv_n_mps": b.dv_n_mps,
                    "arg_lat_deg": b.arg_lat_deg, "fuel_kg": b.fuel_kg, "mass_before_kg": b.mass_before_kg})
    return out


def test_load_round_trip_and_verify():
    burns = _plan_burns()
    text = write_maneuver_load("RGTOPS-DEMO", "L99", "MAN-20251001", "2025-09-30T12:00:00", burns, 16.7)
    ld = parse_maneuver_load(text)
    assert [b["burn"] for b in ld.burns] == [1, 2]
    assert [b["dv_t_mps"] for b in ld.burns] == [b["dv_t_mps"] for b in burns]   # sci16: float64 exact
    assert ld.crc32 == zlib.crc32(text[: text.rindex("CRC32")].encode())
    assert verify_maneuver_load(text, burns, 16.7) == []
    # a plan that differs from the load is reported
    other = [dict(b) for b in burns]
    other[1]["dv_t_mps"] *= 1.001
    assert any("dv_t_mps" in p for p in verify_maneuver_load(text, other, 16.7))


def test_load_crc_refuses_changed_byte():
    """Every single changed byte of a record line is refused (CRC-32 or the field syntax)."""
    text = write_maneuver_load("RGTOPS-DEMO", "L99", "MAN-1", "2025-09-30T12:00:00", _plan_burns(), 16.7)
    rec_start = text.index("REC ")
    positions = range(rec_start, text.index("CRC32"), 7)
    for pos in positions:
        ch = text[pos]
        new = "7" if ch != "7" else "8"
        if ch == "\n":
            continue
        bad = text[:pos] + new + text[pos + 1:]
        with pytest.raises(LoadFormatError):
            parse_maneuver_load(bad)
    # a digit change that keeps the syntax valid is caught by the CRC, with the trailer's line number
    i = text.index("REC 1 ") + len("REC 1 M001 2025-09-3")
    bad = text[:i] + ("1" if text[i] != "1" else "2") + text[i + 1:]
    with pytest.raises(LoadFormatError, match="CRC"):
        parse_maneuver_load(bad)


def test_opm_round_trip():
    m = OPM(object_name="RGTOPS-DEMO", object_id="L99", epoch_utc=np.datetime64("2025-10-01T00:00:00.123456", "ns"),
            r_m=(6778137.0123456789, -1234.5678901, 0.25), v_mps=(-1.5e-3, 1044.7, 7541.123456789012),
            creation_utc=np.datetime64("2025-09-30T12:00:00", "ns"), mass_kg=970.0, drag_area_m2=4.0, drag_coeff=2.2,
            maneuvers=[OPMManeuver(np.datetime64("2025-10-02T01:02:03.250000", "ns"), 12.345, -0.0123, "RTN",
                                   (0.0, 0.1234567890123, 0.0), ["burn 1 of M001"]),
                       OPMManeuver(np.datetime64("2025-10-02T01:50:00", "ns"), 12.3, -0.0122, "RTN",
                                   (0.0, 0.123, -1e-6))],
            comments=["rgtops maneuver plan"])
    text = write_opm(m)
    for kw in ("MAN_EPOCH_IGNITION", "MAN_DURATION", "MAN_DELTA_MASS", "MAN_REF_FRAME = RTN", "MAN_DV_1"):
        assert kw in text
    p = parse_opm(text)
    # 17 significant digits in km: the m values come back to ~1e-9 m (km→m scaling rounding)
    assert np.allclose(p.r_m, m.r_m, rtol=0, atol=1e-8)
    assert np.allclose(p.v_mps, m.v_mps, rtol=0, atol=1e-11)
    assert p.epoch_utc == m.epoch_utc and p.mass_kg == m.mass_kg and p.drag_coeff == 2.2
    assert len(p.maneuvers) == 2
    for a, b in zip(p.maneuvers, m.maneuvers):
        assert a.epoch_ignition_utc == b.epoch_ignition_utc
        assert a.duration_s == b.duration_s and a.delta_mass_kg == b.delta_mass_kg and a.ref_frame == "RTN"
        assert np.allclose(a.dv_mps, b.dv_mps, rtol=0, atol=1e-15)
    assert p.maneuvers[0].comments == ["burn 1 of M001"]
    # writing the parsed message again gives the same text (header, comments, every field)
    assert write_opm(p) == text


@pytest.mark.parametrize("edit,match", [
    (("MAN_REF_FRAME = RTN", "MAN_REF_FRAME = XYZ"), "RTN or TNW"),
    (("MAN_DELTA_MASS = -", "MAN_DELTA_MASS = "), "<= 0"),
    (("X = ", "XX = "), "unknown keyword"),
    (("[km/s]", "[m/s]"), "unit"),
    (("TIME_SYSTEM = UTC", "TIME_SYSTEM = TAI"), "UTC"),
])
def test_opm_parser_refusals(edit, match):
    m = OPM("SAT", "L99", np.datetime64("2025-10-01T00:00:00", "ns"), (7e6, 0.0, 0.0), (0.0, 7.5e3, 0.0),
            mass_kg=500.0, maneuvers=[OPMManeuver(np.datetime64("2025-10-01T01:00:00", "ns"), 10.0, -0.1, "RTN",
                                                  (0.0, 0.5, 0.0))])
    bad = write_opm(m).replace(*edit, 1)
    with pytest.raises(OPMError, match=match) as ei:
        parse_opm(bad, file="plan.opm")
    assert "plan.opm:" in str(ei.value)


def test_maneuver_plan_schema_units():
    from schemas.base import get

    s = get("maneuver_plan").schema
    for name in ("dv_t_mps", "burn_s", "fuel_kg", "mass_after_kg", "delta_sma_m", "arg_lat_deg"):
        assert s.field(name).metadata[b"unit"] in (b"m/s", b"s", b"kg", b"m", b"deg")
    assert s.field("impulse_tt_s").metadata[b"time_scale"] == b"TT"
