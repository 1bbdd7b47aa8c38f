"""CSV ephemeris profiles (GRACE truth, rgtops_csv) and ILRS CPF on the staged real files."""
from __future__ import annotations

import hashlib

import numpy as np
import pytest

from pipeline.ingest import cpf, csv_ephem, sp3
from pipeline.ingest.base import IngestError, IngestOptions, SourceFile


def _src(name, data):
    return SourceFile(name, name, hashlib.sha256(data).hexdigest())


def _vec(t, cols):
    return np.column_stack([t.column(c).to_numpy() for c in cols])


@pytest.mark.parametrize("name,sat", [("grca_truth.csv", "GRACE-A"), ("grcb_truth.csv", "GRACE-B")])
def test_grace_truth_profile(data_dir, name, sat):
    f = data_dir / "ephemeris" / "leo_gps_pod" / name
    d = f.read_bytes()
    assert csv_ephem.detect(d[:8192], "anything.txt")  # by content, not by name
    res = csv_ephem.parse(d, _src(name, d), IngestOptions(satellite=sat))
    t = res.tables["ephemeris"]
    assert t.num_rows == 8641  # SOURCES.md: 8 641 rows, 10 s
    assert res.meta["profile"] == "grace_truth"
    first = d.decode().splitlines()[0].split(",")
    # km → m and dm/s → m/s, Earth-fixed as the profile declares
    np.testing.assert_allclose(_vec(t, ("x_itrf_m", "y_itrf_m", "z_itrf_m"))[0],
                               [float(x) * 1e3 for x in first[2:5]], atol=1e-6)
    np.testing.assert_allclose(_vec(t, ("vx_itrf_mps", "vy_itrf_mps", "vz_itrf_mps"))[0],
                               [float(x) / 10 for x in first[5:8]], atol=1e-9)
    # 27/7/2010 00:00:00 in GPS time (the profile's stated assumption) = 2010-07-26 23:59:45 UTC
    assert str(t.column("epoch_utc")[0].as_py().replace(tzinfo=None)) == "2010-07-26 23:59:45"
    # dm/s confirmed by the data: central differences of positions match v to < 0.1 %
    r = _vec(t, ("x_itrf_m", "y_itrf_m", "z_itrf_m"))
    v = _vec(t, ("vx_itrf_mps", "vy_itrf_mps", "vz_itrf_mps"))
    vd = (r[2:] - r[:-2]) / 20.0
    assert np.median(np.linalg.norm(vd - v[1:-1], axis=1) / np.linalg.norm(v[1:-1], axis=1)) < 1e-3


def test_grace_without_satellite_refused(data_dir):
    d = (data_dir / "ephemeris" / "leo_gps_pod" / "grca_truth.csv").read_bytes()
    with pytest.raises(IngestError, match="--satellite"):
        csv_ephem.parse(d, _src("g.csv", d), IngestOptions())


def test_csv_bad_rows():
    good = b"27/7/2010,00:00:00,1,2,3,4,5,6\n27/7/2010,00:00:10,1,2,3,4,5,6\n"
    with pytest.raises(IngestError) as ei:
        csv_ephem.parse(good + b"27/7/2010,00:00:20,1,2,3,4,5\n", _src("g.csv", good), IngestOptions(satellite="X"))
    assert ei.value.line == 3 and "fields" in ei.value.reason
    with pytest.raises(IngestError) as ei:
        csv_ephem.parse(good + b"27/7/2010,00:00:20,1,2,x3,4,5,6\n", _src("g.csv", good), IngestOptions(satellite="X"))
    assert ei.value.line == 3
    with pytest.raises(IngestError, match="increasing"):
        csv_ephem.parse(good + b"27/7/2010,00:00:05,1,2,3,4,5,6\n", _src("g.csv", good), IngestOptions(satellite="X"))


def test_rgtops_csv_frame_header():
    body = b"epoch_utc,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps\n2019-01-01T00:00:00.000000Z,7000000.0,0.0,0.0,0.0,7500.0,0.0\n"
    res = csv_ephem.parse(b"# frame: ITRF\n# object_id: SAT1\n" + body, _src("e.csv", body), IngestOptions())
    t = res.tables["ephemeris"]
    assert res.object_id == "SAT1" and t.column("x_itrf_m")[0].as_py() == 7000000.0
    res = csv_ephem.parse(body, _src("e.csv", body), IngestOptions(satellite="S"))
    assert res.tables["ephemeris"].column("x_m")[0].as_py() == 7000000.0  # GCRF by default
    assert any("GCRF assumed" in w for w in res.warnings)


def test_cpf_jason3(data_dir):
    f = data_dir / "ephemeris" / "cpf" / "jason3_cpf_180613_16401.cne"
    d = f.read_bytes()
    res = cpf.parse(d, _src(f.name, d), IngestOptions())
    t = res.tables["ephemeris"]
    assert t.num_rows == 1801  # SOURCES.md: 1 801 records, 240 s
    assert res.object_id == "jason3"
    # first record "10 0 58282      0.000000  0       6566174.663       2703003.220      -3022783.901"
    np.testing.assert_allclose(_vec(t, ("x_itrf_m", "y_itrf_m", "z_itrf_m"))[0],
                               [6566174.663, 2703003.220, -3022783.901], atol=1e-6)
    assert str(t.column("epoch_utc")[0].as_py().replace(tzinfo=None)) == "2018-06-13 00:00:00"  # MJD 58282 UTC
    assert all(t.column("velocity_derived").to_pylist())
    assert np.allclose(np.diff(t.column("epoch_tt_s").to_numpy()), 240.0, atol=1e-6)
    # derived inertial speed against vis-viva for Jason-3's near-circular orbit (e ≈ 0.0008): 0.2 %
    r = np.linalg.norm(_vec(t, ("x_m", "y_m", "z_m")), axis=1)
    v = np.linalg.norm(_vec(t, ("vx_mps", "vy_mps", "vz_mps")), axis=1)
    a = 0.5 * (r.min() + r.max())
    vv = np.sqrt(3.986004418e14 * (2 / r - 1 / a))
    print(f"CPF Jason-3: max |v - vis-viva| / v = {np.max(np.abs(v - vv) / vv):.2e}")
    assert np.max(np.abs(v - vv) / vv) < 2e-3


def test_lagrange_velocity_against_sp3_velocities(data_dir):
    """The CPF velocity method applied to Sentinel-3A SP3 positions thinned to CPF's 240 s: the file's own
    velocities are the reference. Interior nodes: median 0.9 mm/s, worst few mm/s (10th-order truncation
    at ωh = 0.24 rad); the end nodes, extrapolated one-sidedly, reach ~8 cm/s."""
    f = data_dir / "ephemeris" / "sp3" / "ssas3a20.b18358.e19003.DG_.sp3"
    d = f.read_bytes()
    t = sp3.parse(d, _src(f.name, d), IngestOptions()).tables["ephemeris"]
    tt = t.column("epoch_tt_s").to_numpy()[::4]
    r = _vec(t, ("x_itrf_m", "y_itrf_m", "z_itrf_m"))[::4]
    v = _vec(t, ("vx_itrf_mps", "vy_itrf_mps", "vz_itrf_mps"))[::4]
    e = np.linalg.norm(cpf.lagrange_derivative_at_nodes(tt - tt[0], r) - v, axis=1)
    inner = e[5:-5]
    print(f"Lagrange-10 at 240 s vs SP3 velocity: median {np.median(inner) * 1e3:.2f} mm/s, "
          f"max interior {inner.max() * 1e3:.2f} mm/s, ends {e[0] * 1e3:.1f} / {e[-1] * 1e3:.1f} mm/s")
    # measured median 0.93 mm/s, max interior 4.04 mm/s, ends 78.9 / 37.1 mm/s: limits ~2x
    assert np.median(inner) < 2e-3
    assert inner.max() < 8e-3
    assert e.max() < 0.16


def test_cpf_truncated_refused(data_dir):
    d = (data_dir / "ephemeris" / "cpf" / "jason3_cpf_180613_16401.cne").read_bytes()
    with pytest.raises(IngestError, match="end record"):
        cpf.parse(d[: d.rindex(b"\n99")], _src("c.cne", d), IngestOptions())
    with pytest.raises(IngestError) as ei:
        cpf.parse(d.replace(b"6566174.663", b"656x174.663"), _src("c.cne", d), IngestOptions())
    assert ei.value.line == 12
