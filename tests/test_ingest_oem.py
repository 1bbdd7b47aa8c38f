"""CCSDS OEM parser (KVN, XML) on the staged files, and the OEM 2.0 KVN writer round trip."""
from __future__ import annotations

import hashlib

import numpy as np
import pytest

from ops import frames, timescales
from pipeline.ingest import oem
from pipeline.ingest.base import IngestError, IngestOptions, SourceFile
from products.ccsds.oem import write_oem


def _parse(name, data, **opts):
    return oem.parse(data, SourceFile(name, name, hashlib.sha256(data).hexdigest()), IngestOptions(**opts))


@pytest.fixture(scope="module")
def oemdir(data_dir):
    return data_dir / "ephemeris" / "oem"


def _state(t, k, cols):
    return np.array([t.column(c)[k].as_py() for c in cols])


def test_iss_xml_ndm_doy_units_uneven(oemdir):
    f = oemdir / "ISS.OEM_J2K_EPH_2025-057.xml"
    res = _parse(f.name, f.read_bytes())
    t = res.tables["ephemeris"]
    assert t.num_rows == 5413  # SOURCES.md: 5 413 state vectors
    assert res.meta["format"] == "oem_xml"
    # 2025-057T12:00:00.000Z (day of year) = 2025-02-26 12:00 UTC
    assert str(t.column("epoch_utc")[0].as_py().replace(tzinfo=None)) == "2025-02-26 12:00:00"
    assert t.column("object_id")[0].as_py() == "1998-067-A"
    # first state vector as written (units="km", "km/s"); stored GCRF, back to EME2000 with the frame bias
    tt = t.column("epoch_tt_s").to_numpy()[:1]
    r_e, v_e = frames.transform_state(tt, _state(t, 0, ("x_m", "y_m", "z_m"))[None],
                                      _state(t, 0, ("vx_mps", "vy_mps", "vz_mps"))[None], "GCRF", "EME2000")
    # 1 µm / 1 nm/s: the bias matrix is orthogonal to 1e-16, so only float rounding remains
    np.testing.assert_allclose(r_e[0], [236607.189722756, -5167452.5798095301, 4405822.3442860099], atol=1e-6)
    np.testing.assert_allclose(v_e[0], [6356.7712722254601, -2604.82660992353, -3386.2048965773899], atol=1e-9)
    steps = np.diff(t.column("epoch_tt_s").to_numpy())
    assert np.isclose(np.median(steps), 240.0, atol=1e-6)
    assert steps.min() == pytest.approx(30.6, abs=0.01)  # SOURCES.md: steps of 30.6 s occur
    assert any("uneven spacing" in w for w in res.warnings)
    assert any("MASS=454339.00" in c for c in res.meta["comments"])


def test_iss_kvn_and_leo_stk(oemdir):
    res = _parse("ISS.resampled.truncated.txt", (oemdir / "ISS.resampled.truncated.txt").read_bytes())
    assert res.rows == 25  # SOURCES.md: 25 states
    res = _parse("LEO_10s.oem", (oemdir / "LEO_10s.oem").read_bytes())
    t = res.tables["ephemeris"]
    assert t.num_rows == 361  # SOURCES.md: 361 states, 10 s
    assert t.column("orig_frame")[0].as_py() == "ICRF"
    # ICRF at the geocentre is GCRF: the stored state is the file's E-notation value in m
    np.testing.assert_allclose(_state(t, 0, ("x_m", "y_m", "z_m")),
                               [-4.706641952872011e6, -2.918623186846944e6, 3.932995817738559e6], atol=1e-6)
    assert np.allclose(np.diff(t.column("epoch_tt_s").to_numpy()), 10.0, atol=1e-6)


def test_blue_book_examples_refused_for_mars_centre(oemdir):
    for name in ("OEMExample1.txt", "OEMExample3.xml"):
        with pytest.raises(IngestError) as ei:
            _parse(name, (oemdir / name).read_bytes())
        assert "MARS BARYCENTER" in ei.value.reason and "Earth" in ei.value.reason
        assert ei.value.line > 0


def test_kvn_segments_covariance_repeats(oemdir):
    """OEMExample1 with its centre renamed EARTH: 3 segments, repeated epochs, 3 covariance matrices."""
    d = (oemdir / "OEMExample1.txt").read_bytes().replace(b"MARS BARYCENTER", b"EARTH")
    res = _parse("ex1.txt", d)
    t = res.tables["ephemeris"]
    # 4 + 4 + 5 data lines; segment 3 repeats segment 2's 4 epochs and its own last line → 8 unique
    assert t.num_rows == 8
    assert any("5 repeated epoch" in w for w in res.warnings)
    assert sorted(set(t.column("segment_index").to_pylist())) == [0, 2]  # the later segment wins
    # "-063.042" km read as -63042 m, in J2000=EME2000 (position is read back in EME2000)
    k = t.column("segment_index").to_pylist().index(2)
    tt = t.column("epoch_tt_s").to_numpy()[k:k + 1]
    r_e = frames.transform_position(tt, _state(t, k, ("x_m", "y_m", "z_m"))[None], "GCRF", "EME2000")
    np.testing.assert_allclose(r_e[0], [-2432166.0, -63042.0, 1742754.0], atol=1e-6)
    c = res.tables["oem_covariance"]
    assert c.num_rows == 3
    assert c.column("cov_ref_frame").to_pylist() == ["EME2000", "RTN", "EME2000"]
    assert c.column("cov_x_x_m2")[0].as_py() == pytest.approx(3.3313494e-04 * 1e6, rel=1e-12)
    assert c.column("cov_vz_vz_m2ps2")[2].as_py() == pytest.approx(6.2244443e-10 * 1e6, rel=1e-12)


def test_xml_accelerations_and_covariance(oemdir):
    d = (oemdir / "OEMExample3.xml").read_bytes().replace(b"MARS BARYCENTER", b"EARTH")
    res = _parse("ex3.xml", d)
    t = res.tables["ephemeris"]
    assert t.num_rows == 4
    # <Z_DDOT>-0.159</Z_DDOT> km/s**2 → m/s², kept in the segment frame (J2000)
    assert t.column("az_orig_mps2")[0].as_py() == pytest.approx(-159.0, abs=1e-9)
    assert t.column("ax_orig_mps2")[3].as_py() == pytest.approx(-3.0, abs=1e-9)
    c = res.tables["oem_covariance"]
    assert c.num_rows == 1 and c.column("cov_ref_frame")[0].as_py() == "ITRF1997"
    assert c.column("cov_y_x_m2")[0].as_py() == pytest.approx(0.722e6)
    assert c.column("cov_vz_vz_m2ps2")[0].as_py() == pytest.approx(0.991e6)


def test_bad_kvn_inputs_name_line(oemdir):
    d = (oemdir / "ISS.resampled.truncated.txt").read_bytes()
    lines = d.split(b"\n")
    k = next(i for i, ln in enumerate(lines) if ln.startswith(b"2022-01-17T12:00:00.000 "))
    short = b"\n".join(lines[:k] + [b" ".join(lines[k].split()[:5])] + lines[k + 1:])
    with pytest.raises(IngestError) as ei:
        _parse("x.txt", short)
    assert ei.value.line == k + 1 and "fields" in ei.value.reason
    with pytest.raises(IngestError, match="metadata"):
        _parse("x.txt", d[: d.index(b"META_STOP")])
    with pytest.raises(IngestError, match="TIME_SYSTEM"):
        _parse("x.txt", d.replace(b"TIME_SYSTEM          = UTC", b"TIME_SYSTEM          = MET"))
    with pytest.raises(IngestError, match="reference frame"):
        _parse("x.txt", d.replace(b"REF_FRAME            = EME2000", b"REF_FRAME            = MOONPA"))
    x = (oemdir / "OEMExample3.xml").read_bytes().replace(b"MARS BARYCENTER", b"EARTH")
    with pytest.raises(IngestError) as ei:
        _parse("x.xml", x.replace(b"</stateVector>", b"", 1))
    assert "malformed XML" in ei.value.reason and ei.value.line > 0
    with pytest.raises(IngestError, match="units"):
        _parse("x.xml", x.replace(b"<X>2789.6</X>", b'<X units="furlong">2789.6</X>'))


@pytest.mark.parametrize("frame", ["GCRF", "EME2000", "ITRF"])
def test_writer_round_trip(frame):
    """write_oem → parser: 1 µm and 1e-9 m/s (9 and 12 decimals in km, km/s), epochs to 1 µs."""
    t0 = float(timescales.utc_to_tt_s(np.array([np.datetime64("2019-01-01T00:00:00.250")]))[0])
    t = t0 + np.arange(0.0, 600.0, 37.5)
    ang = t / 900.0
    r = np.column_stack([7.0e6 * np.cos(ang), 7.0e6 * np.sin(ang), 1.0e5 + 0 * ang])
    v = np.column_stack([-7.5e3 * np.sin(ang), 7.5e3 * np.cos(ang), 0.5 + 0 * ang])
    text = write_oem(None, "TEST", "2099-001A", frame, t, r, v, creation_date="2026-01-01T00:00:00")
    res = _parse("w.oem", text.encode())
    tab = res.tables["ephemeris"]
    tt = tab.column("epoch_tt_s").to_numpy()
    assert np.abs(tt - t).max() < 2e-6
    rg = np.column_stack([tab.column(c).to_numpy() for c in ("x_m", "y_m", "z_m")])
    vg = np.column_stack([tab.column(c).to_numpy() for c in ("vx_mps", "vy_mps", "vz_mps")])
    r2, v2 = frames.transform_state(tt, rg, vg, "GCRF", frame)
    assert np.abs(r2 - r).max() < 1e-5  # 1 µm rounding + float64 rotation noise at 7000 km (~1e-9 rel)
    assert np.abs(v2 - v).max() < 1e-8
    assert text == write_oem(None, "TEST", "2099-001A", frame, t, r, v, creation_date="2026-01-01T00:00:00")


@pytest.mark.oracle
@pytest.mark.xdist_group("orekit")
@pytest.mark.parametrize("name", ["ISS.resampled.truncated.txt", "LEO_10s.oem", "OEMExample1.txt",
                                  "OEMExample3.xml"])
def test_parser_against_orekit_oem_parser(oemdir, tmp_path, name):
    """Orekit's own CCSDS OEM parser on the same bytes (Blue Book examples with their centre renamed EARTH):
    every epoch (TT) and state, taken by Orekit from the segment frame to GCRF, equals ours.
    (Orekit 13.1's NDM parser stops with a NullPointerException on the ISS <ndm> file's empty COMMENTs, so
    that file is checked against its own text in test_iss_xml_ndm_doy_units_uneven instead.)"""
    try:
        from oracle import orekit
    except ImportError:  # pragma: no cover
        from tests.oracle import orekit
    ok = orekit()
    from java.io import File
    from org.orekit.data import DataSource
    from org.orekit.files.ccsds.ndm import ParserBuilder

    d = (oemdir / name).read_bytes().replace(b"MARS BARYCENTER", b"EARTH")
    f = tmp_path / name
    f.write_bytes(d)
    ours = _parse(name, d).tables["ephemeris"]
    key = {round(t * 1e6): k for k, t in enumerate(ours.column("epoch_tt_s").to_pylist())}
    msg = ParserBuilder().buildOemParser().parseMessage(DataSource(File(str(f))))
    worst_t = worst_r = worst_v = 0.0
    seen = set()
    for seg in msg.getSegments():
        frame = seg.getMetadata().getFrame()
        for pv in seg.getData().getEphemeridesDataLines():
            t = pv.getDate().durationFrom(ok.date(0.0))
            k = key[round(t * 1e6)]
            seen.add(k)
            r, v = ok.pv(frame, ok.gcrf, t, ok.vec(pv.getPosition()), ok.vec(pv.getVelocity()))
            worst_t = max(worst_t, abs(ours.column("epoch_tt_s")[k].as_py() - t))
            worst_r = max(worst_r, np.linalg.norm(_state(ours, k, ("x_m", "y_m", "z_m")) - r))
            worst_v = max(worst_v, np.linalg.norm(_state(ours, k, ("vx_mps", "vy_mps", "vz_mps")) - v))
    print(f"{name}: {len(seen)} epochs vs Orekit OEM parser: epoch {worst_t * 1e9:.1f} ns, "
          f"position {worst_r * 1e6:.3f} µm, velocity {worst_v * 1e9:.3f} nm/s")
    assert len(seen) == ours.num_rows
    assert worst_t < 1e-6    # float64 TT seconds near 2e8-7e8 s resolve ~0.1 µs
    # same numbers, EME2000 bias applied by both (float rounding only): measured at most 0.003 µm and
    # 0.003 nm/s over the four files, limits 2x
    assert worst_r < 6e-9
    assert worst_v < 6e-12
