"""SP3 parser on the real files of ../shared/data/ephemeris/sp3: counts against SOURCES.md, values against
the files' own text, time systems, touching fields, velocity-unit detection, refusals and bad input."""
from __future__ import annotations

import hashlib

import numpy as np
import pytest

from pipeline.ingest import sp3
from pipeline.ingest.base import IngestError, IngestOptions, SourceFile


def _parse(path, data=None, **opts):
    data = path.read_bytes() if data is None else data
    src = SourceFile(path.name, str(path), hashlib.sha256(data).hexdigest())
    return sp3.parse(data, src, IngestOptions(**opts))


def _line_of(path, text: str) -> int:
    for n, ln in enumerate(path.read_text().splitlines(), start=1):
        if ln.startswith(text):
            return n
    raise AssertionError(text)


def _row(t, line):
    k = t.column("source_line").to_pylist().index(line)
    return {c: t.column(c)[k].as_py() for c in t.column_names}


@pytest.fixture(scope="module")
def sp3dir(data_dir):
    return data_dir / "ephemeris" / "sp3"


def test_sentinel3a_counts_and_first_record(sp3dir):
    f = sp3dir / "ssas3a20.b18358.e19003.DG_.sp3"
    res = _parse(f)
    t = res.tables["ephemeris"]
    assert t.num_rows == 13109  # SOURCES.md: 13 109 epochs
    assert res.object_id == "L74" and res.warnings == []
    first = _row(t, 24)  # "PL74  -4380.408826    769.413868  -5647.173482 999999.999999"
    # the ITRF state is the file's text, km → m (1 µm: decimal-to-binary only)
    assert first["x_itrf_m"] == pytest.approx(-4380408.826, abs=1e-6)
    assert first["y_itrf_m"] == pytest.approx(769413.868, abs=1e-6)
    assert first["z_itrf_m"] == pytest.approx(-5647173.482, abs=1e-6)
    # "VL74  59518.998110  11168.857706 -44673.836982" dm/s → m/s
    assert first["vx_itrf_mps"] == pytest.approx(5951.8998110, abs=1e-9)
    assert first["vz_itrf_mps"] == pytest.approx(-4467.3836982, abs=1e-9)
    # header "%c L  cc TAI": 2018-12-24 21:56:00 TAI = 21:55:23 UTC (TAI-UTC = 37 s since 2017-01-01)
    assert str(np.datetime64(first["epoch_utc"].replace(tzinfo=None), "s")) == "2018-12-24T21:55:23"
    assert first["orig_time_scale"] == "TAI" and first["orig_frame"] == "ITRF"
    # GCRF radius equals ITRF radius (a rotation): 1 µm
    r_i = np.hypot.reduce([first["x_itrf_m"], first["y_itrf_m"], first["z_itrf_m"]])
    r_g = np.hypot.reduce([first["x_m"], first["y_m"], first["z_m"]])
    assert abs(r_i - r_g) < 1e-6
    last = t.column("epoch_utc")[-1].as_py()
    assert (last.year, last.month, last.day, last.hour, last.minute) == (2019, 1, 3, 0, 23)  # 00:24 TAI


def test_spot5_and_jason2_counts(sp3dir):
    assert _parse(sp3dir / "ssasp501.b10170.e10181.D__.sp3").rows == 14429  # SOURCES.md
    res = _parse(sp3dir / "grgja203.b08243.e08247.D_S.sp3")
    assert res.rows == 5406  # SOURCES.md


def test_jason2_velocity_unit_detected_as_mps(sp3dir):
    """The GRG Jason-2 file writes m/s: detected from |V| vs differenced positions and logged."""
    res = _parse(sp3dir / "grgja203.b08243.e08247.D_S.sp3")
    assert res.meta["velocity_unit"] == "m/s"
    assert any("m/s, not dm/s" in w for w in res.warnings)
    t = res.tables["ephemeris"]
    r = np.column_stack([t.column(c).to_numpy() for c in ("x_itrf_m", "y_itrf_m", "z_itrf_m")])
    v = np.column_stack([t.column(c).to_numpy() for c in ("vx_itrf_mps", "vy_itrf_mps", "vz_itrf_mps")])
    tt = t.column("epoch_tt_s").to_numpy()
    # central differences over 120 s approximate v to ~0.1 % for a 1336 km orbit (arc vs chord)
    vd = (r[2:] - r[:-2]) / (tt[2:] - tt[:-2])[:, None]
    rel = np.linalg.norm(vd - v[1:-1], axis=1) / np.linalg.norm(v[1:-1], axis=1)
    print(f"Jason-2: median |v - dr/dt|/|v| = {np.median(rel):.2e}")
    assert np.median(rel) < 2e-3
    # SSA files stay dm/s
    assert _parse(sp3dir / "ssas3a20.b18358.e19003.DG_.sp3").meta["velocity_unit"] == "dm/s"


def test_swarm_touching_fields_gps_time_and_interval_warning(sp3dir):
    f = sp3dir / "SW_OPER_SP3ACOM_2_L47_2022001_3h.sp3"
    res = _parse(f)
    t = res.tables["ephemeris"]
    assert t.num_rows == 181  # SOURCES.md
    line = _line_of(f, "VL47-12395.3079485 -2538.6250110-75385.7480502")
    row = _row(t, line - 1)  # the P record just above
    assert row["vx_itrf_mps"] == pytest.approx(-1239.53079485, abs=1e-9)
    assert row["vy_itrf_mps"] == pytest.approx(-253.86250110, abs=1e-9)
    assert row["vz_itrf_mps"] == pytest.approx(-7538.57480502, abs=1e-9)
    # every one of the 112 touching-field records parsed (no NaN velocity anywhere)
    assert np.isfinite(t.column("vx_itrf_mps").to_numpy()).all()
    # 7-decimal positions in the 14 columns: "PL47  6683.9579397   649.2079702 -1129.1270617"
    first = _row(t, 24)
    assert first["x_itrf_m"] == pytest.approx(6683957.9397, abs=1e-6)
    # GPS time: 2022-01-01 00:00:00 GPS = 2021-12-31 23:59:42 UTC (GPS-UTC = 18 s)
    assert str(np.datetime64(first["epoch_utc"].replace(tzinfo=None), "s")) == "2021-12-31T23:59:42"
    assert any("header interval 10 s, body interval 60 s" in w for w in res.warnings)


@pytest.mark.parametrize("name,n", [("COD0MGXFIN_20181260000_01D_05M_ORB.SP3", 81), ("esa11802.eph", 26),
                                    ("example-d-1.sp3", 140)])
def test_multi_satellite_needs_choice(sp3dir, name, n):
    with pytest.raises(IngestError) as ei:
        _parse(sp3dir / name)
    assert f"{n} satellites" in ei.value.reason and "--satellite" in ei.value.reason


def test_sp3a_numeric_prn_and_gnss_choice(sp3dir):
    f = sp3dir / "esa11802.eph"
    res = _parse(f, satellite="G05")
    t = res.tables["ephemeris"]
    assert t.num_rows == 96  # SOURCES.md: 96 epochs
    assert res.object_id == "G05"
    row = _row(t, _line_of(f, "P  5"))
    # the file's first "P  5" record, km → m; SP3-a has no time system: GPS
    text = [ln for ln in f.read_text().splitlines() if ln.startswith("P  5")][0]
    assert row["x_itrf_m"] == pytest.approx(float(text[4:18]) * 1e3, abs=1e-6)
    assert row["orig_time_scale"] == "GPS"
    assert row["vx_mps"] is None and row["vx_itrf_mps"] is None  # a P-only file: velocity stored as null
    # CODE MGEX file, a Galileo satellite
    g = _parse(sp3dir / "COD0MGXFIN_20181260000_01D_05M_ORB.SP3", satellite="E11")
    assert g.rows == 289  # SOURCES.md: 289 epochs


def test_bad_position_value_dropped(sp3dir):
    """example-d: 'PG01      0.00000       0.000000      0.000000' at the second epoch is a bad record."""
    res = _parse(sp3dir / "example-d-1.sp3", satellite="G01")
    assert res.rows == 2
    assert any("0.000000" in w for w in res.warnings)


def _corrupt(f, old: bytes, new: bytes) -> bytes:
    d = f.read_bytes()
    assert old in d
    return d.replace(old, new, 1)


def test_bad_input_names_file_and_line(sp3dir):
    f = sp3dir / "ssas3a20.b18358.e19003.DG_.sp3"
    d = f.read_bytes()
    # truncated in the middle of a record
    with pytest.raises(IngestError) as ei:
        _parse(f, d[: len(d) // 2])
    assert ei.value.file == f.name and ei.value.line > 20
    # an unreadable number: the reported line is the one we broke
    bad = _corrupt(f, b"PL74  -4014.845710", b"PL74  -4014.8X5710")
    with pytest.raises(IngestError) as ei:
        _parse(f, bad)
    assert ei.value.line == _line_of(f, "PL74  -4014.845710")
    assert "position" in ei.value.reason
    # cut at a line boundary: the missing EOF is noticed
    cut = d[: d.index(b"\n*  2018 12 30") + 1]
    with pytest.raises(IngestError, match="EOF"):
        _parse(f, cut)
    # velocities that are neither dm/s nor m/s
    lines = d.split(b"\n")
    lines = [ln[:4] + b"%14.6f%14.6f%14.6f" % (float(ln[4:18]) * 3.3, float(ln[18:32]), float(ln[32:46])) + ln[46:]
             if ln.startswith(b"V") else ln for ln in lines]
    with pytest.raises(IngestError, match="inconsistent"):
        _parse(f, b"\n".join(lines))


@pytest.mark.parametrize("tsys,utc", [("TAI", "2018-12-24T21:55:23"), ("UTC", "2018-12-24T21:56:00"),
                                      ("GPS", "2018-12-24T21:55:42"), ("GLO", "2018-12-24T18:56:00")])
def test_time_system_field(sp3dir, tsys, utc):
    """The '%c' time system decides the scale: TAI-UTC = 37 s, GPS-UTC = 18 s (2018), GLONASS = UTC + 3 h."""
    f = sp3dir / "ssas3a20.b18358.e19003.DG_.sp3"
    d = _corrupt(f, b"%c L  cc TAI", b"%c L  cc " + tsys.encode())
    res = _parse(f, d)
    first = res.tables["ephemeris"].column("epoch_utc")[0].as_py().replace(tzinfo=None)
    assert str(np.datetime64(first, "s")) == utc
    assert res.tables["ephemeris"].column("orig_time_scale")[0].as_py() == tsys


def test_unknown_time_system_refused(sp3dir):
    f = sp3dir / "ssas3a20.b18358.e19003.DG_.sp3"
    with pytest.raises(IngestError, match="time system"):
        _parse(f, _corrupt(f, b"%c L  cc TAI", b"%c L  cc XYZ"))


def _flag_p_line(data: bytes, k: int) -> tuple[bytes, int]:
    """The file with the orbit-maneuver flag 'M' put in column 79 of its k-th P record (SP3-c/d layout:
    cols 75-80 are clock-event E, clock-predicted P, two blanks, maneuver M, orbit-predicted P)."""
    lines = data.split(b"\n")
    p = [i for i, ln in enumerate(lines) if ln.startswith(b"P")]
    i = p[k]
    lines[i] = lines[i].rstrip(b"\r").ljust(78) + b"M"
    return b"\n".join(lines), i + 1


def test_maneuver_flag_column_79(sp3dir):
    """SP3-c/d: an 'M' in column 79 of a P record is kept on that epoch's row (``maneuver_flag``); the other
    rows are False; the flag of a dropped bad record moves to the next kept epoch ('a maneuver after the
    previous epoch or at this one')."""
    f = sp3dir / "ssas3a20.b18358.e19003.DG_.sp3"
    data, line = _flag_p_line(f.read_bytes(), 10)
    res = _parse(f, data)
    t = res.tables["ephemeris"]
    man = t.column("maneuver_flag").to_pylist()
    assert sum(man) == 1 and _row(t, line)["maneuver_flag"] is True
    plain = _parse(f).tables["ephemeris"].column("maneuver_flag").to_pylist()
    assert not any(plain) and len(plain) == len(man)
    # example-d: G01's record at the second epoch is bad (0.000000) and dropped; its flag moves to the third
    g = sp3dir / "example-d-1.sp3"
    raw = g.read_bytes()
    idx = [i for i, ln in enumerate(raw.split(b"\n")) if ln.startswith(b"PG01")]
    lines = raw.split(b"\n")
    lines[idx[1]] = lines[idx[1]].ljust(78) + b"M"
    t2 = _parse(g, b"\n".join(lines), satellite="G01").tables["ephemeris"]
    assert t2.column("maneuver_flag").to_pylist() == [False, True]
    assert t2.column("source_line").to_pylist()[1] == idx[2] + 1


def test_writer_maneuver_flag_round_trip():
    """products.sp3.write_sp3d puts 'M' in column 79 of the flagged epochs; the reader gives them back."""
    from products.sp3 import write_sp3d

    t = 8.0e8 + 30.0 * np.arange(6)
    r = np.tile([7.0e6, 1.0e5, 2.0e5], (6, 1)) + np.outer(np.arange(6), [0.0, 2.25e5, 0.0])
    v = np.tile([10.0, 7.5e3, 20.0], (6, 1))
    flags = np.array([False, False, True, False, False, True])
    text = write_sp3d("L99", t, r, v, maneuver=flags).encode()
    plines = [ln for ln in text.split(b"\n") if ln.startswith(b"P")]
    assert [len(ln) == 79 and ln[78:79] == b"M" for ln in plines] == flags.tolist()
    src = SourceFile("x.sp3", "x.sp3", hashlib.sha256(text).hexdigest())
    out = sp3.parse(text, src, IngestOptions()).tables["ephemeris"]
    assert out.column("maneuver_flag").to_pylist() == flags.tolist()
