"""Attitude products: CCSDS AEM (KVN) round trip through our parser and Orekit's, and the quaternion
table uplink load (writer → parser → verifier against the stored quaternions).

Orekit's ``ParserBuilder().buildAemParser()`` is the independent reader (CCSDS 504.0-B-1/-B-2).
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ops import attitude as A
from ops import timescales as ts
from products.ccsds.aem import AemFormatError, parse_aem, write_aem
from products.uplink import quaternion as QL
from products.uplink.format import LoadFormatError

EP0 = np.datetime64("2025-10-01T00:00:00", "ns")


def _data(n=600, seed=5):
    ep = EP0 + np.arange(n) * np.timedelta64(1, "s")
    q = A.quat_normalize(Rotation.random(n, random_state=seed).as_quat())
    return ep, q


@pytest.mark.parametrize("version", ["1.0", "2.0"])
def test_aem_round_trip_own_parser(version):
    ep, q = _data()
    txt = write_aem(ep, q, object_name="RGTOPS-DEMO", object_id="L99", version=version,
                    creation_utc=np.datetime64("2025-09-30T12:00:00"), comments=["test"])
    for key in ("CCSDS_AEM_VERS", "CREATION_DATE", "ORIGINATOR", "META_START", "OBJECT_NAME", "OBJECT_ID",
                "CENTER_NAME", "REF_FRAME_A", "REF_FRAME_B", "ATTITUDE_DIR", "TIME_SYSTEM", "START_TIME",
                "STOP_TIME", "ATTITUDE_TYPE = QUATERNION", "META_STOP", "DATA_START", "DATA_STOP"):
        assert key in txt
    assert ("QUATERNION_TYPE = LAST" in txt) == (version == "1.0")
    f = parse_aem(txt)
    seg = f.segments[0]
    assert f.header["CCSDS_AEM_VERS"] == version
    assert np.array_equal(seg.epochs_utc, ep)
    err = np.abs(seg.quaternions_a2b() - q).max()
    print(f"\nAEM {version} round trip: max |dq| {err:.1e}")
    assert err < 1e-12  # issue 5 acceptance (17 significant digits: exact)


@pytest.mark.xdist_group("orekit")
@pytest.mark.parametrize("version", ["1.0", "2.0"])
def test_orekit_reads_our_aem(tmp_path, version):
    from oracle import orekit

    ok = orekit()
    from java.io import File
    from org.orekit.data import DataSource
    from org.orekit.files.ccsds.ndm import ParserBuilder

    ep, q = _data(120)
    path = tmp_path / f"att_{version}.aem"
    path.write_text(write_aem(ep, q, object_name="RGTOPS-DEMO", object_id="L99", version=version))
    aem = ParserBuilder().buildAemParser().parseMessage(DataSource(File(str(path))))
    seg = aem.getSegments().get(0)
    md = seg.getMetadata()
    assert str(md.getObjectName()) == "RGTOPS-DEMO"
    assert str(md.getEndpoints().getFrameA().getName()) == "GCRF"
    coords = seg.getData().getAngularCoordinates()
    assert coords.size() == ep.size
    t_tt = ts.utc_to_tt_s(ep)
    dq, dt = 0.0, 0.0
    for k in range(coords.size()):
        c = coords.get(k)
        rot = c.getRotation()
        qk = np.array([rot.getQ1(), rot.getQ2(), rot.getQ3(), rot.getQ0()])
        dq = max(dq, abs(abs(np.dot(qk, q[k])) - 1.0), np.abs(np.abs(qk) - np.abs(q[k])).max())
        dt = max(dt, abs(c.getDate().durationFrom(ok.date(t_tt[k]))))
    print(f"\nOrekit reads AEM {version}: {coords.size()} quaternions, max |dq| {dq:.1e}, max |dt| {dt:.1e} s")
    assert dq < 1e-12  # same numbers (Orekit scalar first; GCRF -> SC_BODY_1 A2B)
    assert dt < 1e-6   # microsecond epochs


def test_aem_parser_refuses_bad_files():
    ep, q = _data(5)
    good = write_aem(ep, q, object_name="X", object_id="Y", creation_utc=EP0)
    bad_cases = {
        "ATTITUDE_TYPE = QUATERNION": ("ATTITUDE_TYPE = EULER_ANGLE", "QUATERNION only"),
        "QUATERNION_TYPE = LAST\n": ("", "needs QUATERNION_TYPE"),
        "DATA_STOP": ("", "ends inside"),
        "OBJECT_ID = Y": ("OBJECT_IDENT = Y", "not an AEM metadata keyword"),
    }
    for old, (new, msg) in bad_cases.items():
        with pytest.raises(AemFormatError, match=msg):
            parse_aem(good.replace(old, new, 1), "bad.aem")
    lines = good.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("2025-10-01T00:00:02"))
    lines[i] = lines[i].rsplit(" ", 1)[0] + " 0.9"
    with pytest.raises(AemFormatError, match=rf"bad.aem:{i + 1}: quaternion norm"):
        parse_aem("\n".join(lines), "bad.aem")


def test_aem_first_and_b2a_are_normalised():
    ep, q = _data(4)
    txt = write_aem(ep, q, object_name="X", object_id="Y", creation_utc=EP0)
    lines = txt.splitlines()
    out = []
    for ln in lines:
        if ln.startswith("2025-"):
            e, a, b, c, d = ln.split()
            ln = f"{e} {d} {-float(a)!r} {-float(b)!r} {-float(c)!r}"  # scalar first, inverse rotation
        out.append(ln.replace("QUATERNION_TYPE = LAST", "QUATERNION_TYPE = FIRST").replace("A2B", "B2A"))
    back = parse_aem("\n".join(out)).segments[0].quaternions_a2b()
    assert np.abs(back - q).max() < 1e-15


# ------------------------------------------------------------------ the daily product's compact AEM
ARCSEC = 180.0 * 3600.0 / np.pi


def _day_case(n=7200, slew=(3000, 3360)):
    """A smooth attitude at 1 Hz (orbital rate about a slowly turning axis, a 20 arcsec roll wobble at
    twice the orbital rate — the shape of a nominal day) with a 180-degree yaw slew at 0.5 deg/s about
    the boresight in rows ``slew`` (the rate jumps at both ends). Returns (t_tt_s, q, smooth)."""
    t, _ = _load_case(n)
    k = np.arange(n)
    w = np.deg2rad(0.064)
    axis = np.stack([np.sin(1e-4 * k), np.cos(1e-4 * k), 0.1 + 0 * k], 1)
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    base = Rotation.from_rotvec(axis * (w * k)[:, None])
    roll = Rotation.from_euler("x", (20.0 / ARCSEC * np.sin(2 * w * k))[:, None])
    yaw = np.clip((k - slew[0]) * 0.5, 0.0, 180.0)
    q = (Rotation.from_euler("z", yaw[:, None], degrees=True) * roll * base).as_quat()
    smooth = (k < slew[0]) | (k > slew[1])
    return t, A.quat_normalize(q), smooth


def test_compact_aem_gives_the_one_hertz_attitude_back_in_orekit(tmp_path):
    """The daily AEM (``compact_segments``: LAGRANGE 7 every 60 s where the attitude is smooth, LINEAR at
    every second across the slew) read by Orekit's AEM parser and interpolated by Orekit's own attitude
    provider of each segment (independent code: its Hermite interpolation of the rotation) at all 7200
    one-second epochs. Measured: 4.4e-5 arcsec through Orekit's interpolation, 9.9e-8 through ours (the
    published method, LAGRANGE 7 per component): the 60 s records hold the 1 Hz attitude. Limits ~2x:
    1e-4 and 2e-7 arcsec (the release tolerance, 0.01 arcsec, is 100x above Orekit's figure)."""
    from oracle import orekit
    from products.ccsds.aem import AemBlock, check_against, compact_segments, write_aem_segments

    ok_ = orekit()
    from java.io import File
    from org.orekit.data import DataSource
    from org.orekit.files.ccsds.ndm import ParserBuilder
    from org.orekit.frames import FramesFactory

    t, q, smooth = _day_case()
    segs = compact_segments(t, q, smooth, step_s=60.0, degree=7, tolerance_rad=0.005 / ARCSEC)
    assert [(m, d) for _, m, d in segs] == [("LAGRANGE", 7), ("LINEAR", 1), ("LAGRANGE", 7)]
    assert segs[0][0][-1] == 2999 and segs[1][0][0] == 2999 and segs[1][0][-1] == 3361 and segs[2][0][0] == 3361
    n_rec = sum(len(i) for i, _, _ in segs)
    assert n_rec == 51 + 363 + 65           # 7200 epochs -> 479 records
    ep = ts.tt_s_to_utc(t)
    path = tmp_path / "day.aem"
    path.write_text(write_aem_segments([AemBlock(ep[i], q[i], m, d) for i, m, d in segs],
                                       object_name="RGTOPS-DEMO", object_id="L99", creation_utc=EP0))
    ok, msg, figs = check_against(parse_aem(path.read_text()), ep, q, 0.01)
    print(f"\nown check: {msg}")
    assert ok and figs["epochs_checked"] == t.size and figs["max_interpolation_error_arcsec"] < 2e-7

    aem = ParserBuilder().buildAemParser().parseMessage(DataSource(File(str(path))))
    gcrf = FramesFactory.getGCRF()
    worst, checked = 0.0, 0
    for k, (idx, method, degree) in enumerate(segs):
        seg = aem.getSegments().get(k)
        assert str(seg.getMetadata().getInterpolationMethod()) == method
        assert seg.getInterpolationSamples() == degree + 1
        prov = seg.getAttitudeProvider()
        d0 = seg.getData().getAngularCoordinates().get(0).getDate()   # the first record's own epoch
        assert abs(d0.durationFrom(ok_.date(t[idx[0]]))) < 1e-6
        for j in range(int(idx[0]), int(idx[-1]) + 1):
            att = prov.getAttitude(_FixedPV(gcrf), d0.shiftedBy(float(t[j] - t[idx[0]])), gcrf)
            r = att.getRotation()
            qo = np.array([r.getQ1(), r.getQ2(), r.getQ3(), r.getQ0()])
            worst = max(worst, float(A.quat_angle_rad(qo[None], q[j][None])[0]) * ARCSEC)
            checked += 1
    print(f"Orekit's interpolation of {n_rec} records at {checked} epochs: max {worst:.1e} arcsec")
    assert checked >= t.size and worst < 1e-4


def test_demo_days_aem_gives_its_stored_attitude_back_in_orekit(demo_day):
    """The AEM the batch released for the demo's first day, read by Orekit's parser and interpolated by
    Orekit's attitude provider at every 7th second of the day (12 343 epochs), against the stored
    ``attitude_quaternions`` (pyarrow). Measured: 1441 records in one LAGRANGE 7 segment; 1.6e-4 arcsec,
    the floor the stored quaternions themselves hold (our interpolation gives 1.5-2e-4 on demo days at
    60 s, 30 s and 10 s steps alike: it is not the interpolation); limit 4e-4 (~2x)."""
    import pyarrow.parquet as pq
    from oracle import orekit

    ok_ = orekit()
    from java.io import File
    from org.orekit.data import DataSource
    from org.orekit.files.ccsds.ndm import ParserBuilder
    from org.orekit.frames import FramesFactory

    root, cfg, dates, _, _ = demo_day
    d, sat = dates[0], cfg["mission"]["satellite"]
    path = root / "release" / d / f"attitude_{sat}_{d}.aem"
    tab = pq.read_table(next((root / "attitude_quaternions" / f"date={d}").glob("*.parquet"))).sort_by("epoch_tt_s")
    t = tab.column("epoch_tt_s").to_numpy()
    q = np.stack([tab.column(c).to_numpy() for c in ("q_x", "q_y", "q_z", "q_w")], axis=1)
    aem = ParserBuilder().buildAemParser().parseMessage(DataSource(File(str(path))))
    assert aem.getSegments().size() == 1
    seg = aem.getSegments().get(0)
    assert str(seg.getMetadata().getInterpolationMethod()) == "LAGRANGE" and seg.getInterpolationSamples() == 8
    assert seg.getData().getAngularCoordinates().size() == 1441
    prov = seg.getAttitudeProvider()
    d0 = seg.getData().getAngularCoordinates().get(0).getDate()
    gcrf = FramesFactory.getGCRF()
    worst = 0.0
    for j in range(0, t.size, 7):
        r = prov.getAttitude(_FixedPV(gcrf), d0.shiftedBy(float(t[j] - t[0])), gcrf).getRotation()
        qo = np.array([r.getQ1(), r.getQ2(), r.getQ3(), r.getQ0()])
        worst = max(worst, float(A.quat_angle_rad(qo[None], q[j][None])[0]) * ARCSEC)
    print(f"\nOrekit's interpolation of the demo day's AEM at {len(range(0, t.size, 7))} epochs: max {worst:.1e} arcsec")
    assert worst < 4e-4


class _FixedPV:
    """Stand-in for the PVCoordinatesProvider Orekit's tabulated attitude provider is given (it does not
    use it): built lazily as a JPype proxy of the interface."""

    def __new__(cls, frame):
        from jpype import JImplements, JOverride
        from org.orekit.utils import PVCoordinatesProvider, TimeStampedPVCoordinates
        from org.hipparchus.geometry.euclidean.threed import Vector3D

        @JImplements(PVCoordinatesProvider)
        class P:
            @JOverride
            def getPVCoordinates(self, date, fr):
                return TimeStampedPVCoordinates(date, Vector3D(7.0e6, 0.0, 0.0), Vector3D(0.0, 7.5e3, 0.0))

            @JOverride
            def getPosition(self, date, fr):
                return Vector3D(7.0e6, 0.0, 0.0)

        return P()


def test_compact_aem_splits_at_a_kink_the_flags_do_not_know():
    """An impulsive burn turns the orbit frame with the velocity: the commanded attitude jumps between
    two epochs flagged smooth (here by 3 arcsec about the boresight axis between rows 3699 and 3700 —
    a 0.1 m/s radial Δv turns the 7.5 km/s velocity by 2.7 arcsec). The first LAGRANGE run fails, is
    split at its worst epoch until the jump sits in a 1 Hz LINEAR piece, and the rest stays at 60 s; the
    whole-run fallback this replaces wrote all 7200 epochs (a burn day's AEM was 10.4 MB)."""
    from products.ccsds.aem import AemBlock, check_against, compact_segments, write_aem_segments

    t, q, _ = _day_case(slew=(8000, 8000))          # no slew
    step = Rotation.from_rotvec(np.where((np.arange(t.size) >= 3700)[:, None], [0.0, 0.0, 3.0 / ARCSEC], 0.0))
    q = A.quat_normalize((Rotation.from_quat(q) * step).as_quat())
    segs = compact_segments(t, q, np.ones(t.size, bool), step_s=60.0, degree=7, tolerance_rad=0.005 / ARCSEC)
    methods = [m for _, m, _ in segs]
    n_rec = sum(len(i) for i, _, _ in segs)
    lin = [i for i, m, _ in segs if m == "LINEAR"]
    assert methods[0] == "LAGRANGE" and methods[-1] == "LAGRANGE" and lin
    assert any(i[0] <= 3699 and 3700 <= i[-1] for i in lin)     # the jump is inside a 1 Hz piece
    ep = ts.tt_s_to_utc(t)
    f = parse_aem(write_aem_segments([AemBlock(ep[i], q[i], m, d) for i, m, d in segs], object_name="X",
                                     object_id="Y", creation_utc=EP0))
    ok, msg, figs = check_against(f, ep, q, 0.01)
    print(f"\njump: {len(segs)} segments ({methods}), {n_rec} records; {msg}")
    assert ok and n_rec < 800


def test_compact_aem_writes_every_epoch_where_interpolation_cannot_hold_the_tolerance():
    """A 1-arcsec jitter on the smooth rows (e.g. a roll from a rough topography grid): LAGRANGE over 60 s
    cannot give it back, so those runs are written at every epoch (LINEAR), and the product still checks."""
    from products.ccsds.aem import AemBlock, check_against, compact_segments, write_aem_segments

    t, q, smooth = _day_case(n=1200, slew=(500, 560))
    rng = np.random.default_rng(3)
    q = A.quat_normalize((Rotation.from_rotvec(rng.normal(0, 1.0 / ARCSEC, (t.size, 3))) * Rotation.from_quat(q)).as_quat())
    segs = compact_segments(t, q, smooth, step_s=60.0, degree=7, tolerance_rad=0.005 / ARCSEC)
    assert {m for _, m, _ in segs} == {"LINEAR"}               # split max_splits times, then every epoch
    ep = ts.tt_s_to_utc(t)
    txt = write_aem_segments([AemBlock(ep[i], q[i], m, d) for i, m, d in segs], object_name="X", object_id="Y",
                             creation_utc=EP0)
    ok, msg, figs = check_against(parse_aem(txt), ep, q, 0.01)
    assert ok and figs["epochs_checked"] == t.size             # every epoch a record: exact


def test_aem_check_catches_a_changed_attitude_between_records():
    """The release check compares the interpolation with every stored epoch, not only the records: a
    0.1-arcsec change of one stored quaternion between two 60 s records fails it (tolerance 0.01); a record
    whose epoch is not stored fails it too."""
    from products.ccsds.aem import AemBlock, check_against, compact_segments, write_aem_segments

    t, q, smooth = _day_case(n=1200, slew=(500, 560))
    segs = compact_segments(t, q, smooth, step_s=60.0, degree=7, tolerance_rad=0.005 / ARCSEC)
    ep = ts.tt_s_to_utc(t)
    f = parse_aem(write_aem_segments([AemBlock(ep[i], q[i], m, d) for i, m, d in segs], object_name="X",
                                     object_id="Y", creation_utc=EP0))
    assert check_against(f, ep, q, 0.01)[0]
    q2 = q.copy()
    q2[130] = (Rotation.from_rotvec([0.1 / ARCSEC, 0, 0]) * Rotation.from_quat(q[130])).as_quat()
    ok, msg, figs = check_against(f, ep, q2, 0.01)
    assert not ok and 0.09 < figs["max_interpolation_error_arcsec"] < 0.11, msg
    ok, msg, _ = check_against(f, np.delete(ep, 120), np.delete(q, 120, axis=0), 0.01)
    assert not ok and "no stored quaternion" in msg


def test_aem_parser_refuses_a_bad_interpolation():
    ep, q = _data(5)
    good = write_aem(ep, q, object_name="X", object_id="Y", creation_utc=EP0)
    for old, new, msg in (("INTERPOLATION_DEGREE = 1", "INTERPOLATION_DEGREE = 1.5", "not a positive integer"),
                          ("INTERPOLATION_METHOD = LINEAR", "INTERPOLATION_METHOD = SPLINE", "LINEAR, LAGRANGE or HERMITE")):
        with pytest.raises(AemFormatError, match=msg):
            parse_aem(good.replace(old, new, 1), "bad.aem")


# ----------------------------------------------------------------------------------- quaternion load
def _load_case(n=3600):
    t = ts.utc_to_tt_s(EP0) + np.arange(0.0, float(n), 1.0)
    w = np.deg2rad(0.064)  # orbital rate about a slowly turning axis: smooth like a nominal day
    axis = np.stack([np.sin(1e-4 * np.arange(t.size)), np.cos(1e-4 * np.arange(t.size)), 0.1 + 0 * t], 1)
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    q = A.quat_normalize(Rotation.from_rotvec(axis * (w * np.arange(t.size))[:, None]).as_quat())
    return t, q


def test_quaternion_load_round_trip_and_verification():
    t, q = _load_case()
    mode = np.array(["nominal"] * t.size, dtype=object)
    mode[1000:1030] = "target"
    idx = QL.select_records(t, mode, np.zeros(t.size), np.zeros(t.size), 10.0)
    assert set(range(1000, 1030)) <= set(idx.tolist()) and 999 in idx and 1030 in idx
    ep = ts.tt_s_to_utc(t[idx])
    text = QL.write_quaternion_load(ep, q[idx], mode[idx], mission="RGTOPS-DEMO", spacecraft="L99",
                                    load_id="Q20251001", creation_utc=EP0)
    d = QL.parse_quaternion_load(text)
    assert np.abs(d["q"] - q[idx]).max() == 0.0  # sci16: float64 exact
    ok, msg, figs = QL.verify_quaternion_load(text, t, q, tolerance_arcsec=5.0)
    print(f"\nquaternion load: {msg}")
    assert ok and figs["max_record_error_arcsec"] < 1e-9
    assert figs["max_boresight_error_arcsec"] < 5.0
    # a changed quaternion in the stored truth is caught
    q2 = q.copy()
    q2[idx[3]] = A.quat_normalize(q2[idx[3]] + np.array([1e-6, 0, 0, 0]))
    ok2, msg2, _ = QL.verify_quaternion_load(text, t, q2, tolerance_arcsec=5.0)
    assert not ok2
    # a corrupted byte is refused by the CRC
    bad = text.replace("nominal", "nominaL", 1)
    with pytest.raises(LoadFormatError, match="CRC mismatch"):
        QL.parse_quaternion_load(bad)
    ok3, msg3, _ = QL.verify_quaternion_load(bad, t, q, tolerance_arcsec=5.0)
    assert not ok3 and "parse failed" in msg3


def test_sparse_load_fails_tolerance():
    t, q = _load_case()
    # a fast tumble sampled every 300 s cannot be reconstructed by SLERP within 5 arcsec
    q = A.quat_normalize(Rotation.from_rotvec(np.stack([np.sin(t / 50), np.cos(t / 70), 0 * t + 0.3], 1)).as_quat())
    idx = QL.select_records(t, np.array(["nominal"] * t.size, dtype=object), np.zeros(t.size), np.zeros(t.size), 300.0)
    text = QL.write_quaternion_load(ts.tt_s_to_utc(t[idx]), q[idx], ["nominal"] * idx.size, mission="M",
                                    spacecraft="S", load_id="L", creation_utc=EP0)
    ok, msg, figs = QL.verify_quaternion_load(text, t, q, tolerance_arcsec=5.0)
    assert not ok and figs["max_boresight_error_arcsec"] > 5.0


def _lagrange_quaternions_numpy(t_rec, q_rec, t, degree):
    """The vectorised numpy form of the AEM LAGRANGE interpolation (the project's implementation before
    the compiled kernel), kept as the reference of the kernel."""
    n = t_rec.size
    m = int(min(max(int(degree), 1), n - 1)) + 1
    if m == 2:
        start = np.clip(np.searchsorted(t_rec, t, side="right") - 1, 0, n - 2)
    else:
        start = np.clip(np.searchsorted(t_rec, t) - m // 2, 0, n - m)
    idx = start[:, None] + np.arange(m)
    x, qs = t_rec[idx], q_rec[idx]
    sign = np.where(np.einsum("nmk,nk->nm", qs, qs[:, 0]) < 0.0, -1.0, 1.0)
    w = np.ones_like(x)
    for j in range(m):
        for i in range(m):
            if i != j:
                w[:, j] *= (t - x[:, i]) / (x[:, j] - x[:, i])
    out = np.einsum("nm,nmk->nk", w * sign, qs)
    return out / np.linalg.norm(out, axis=1)[:, None]


@pytest.mark.parametrize("degree", [1, 3, 7, 40])
def test_compiled_lagrange_quaternions_equal_the_numpy_form(degree):
    """ops.pointing.lagrange_quaternions (compiled) against the numpy form on a tumbling attitude whose
    records change sign at random (q and −q are one attitude), unevenly spaced, queried at every second
    including both ends: the same arithmetic summed in another order, so equal to round-off (limit
    1e-12 rad = 2e-7 arcsec); degree 40 > records − 1 takes every record."""
    from ops.pointing import lagrange_quaternions, quat_angle_rad

    rng = np.random.default_rng(7)
    n = 30 if degree == 40 else 400
    t_rec = np.cumsum(rng.uniform(40.0, 80.0, n))
    ang = 1e-3 * t_rec
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    q = np.column_stack([axis[0] * np.sin(ang / 2), axis[1] * np.sin(ang / 2), axis[2] * np.sin(ang / 2),
                         np.cos(ang / 2)])
    q *= rng.choice([-1.0, 1.0], n)[:, None]
    t = np.arange(t_rec[0], t_rec[-1], 1.0)
    t[-1] = t_rec[-1]
    got = lagrange_quaternions(t_rec, q, t, degree)
    ref = _lagrange_quaternions_numpy(t_rec, q, t, degree)
    assert np.max(quat_angle_rad(got, ref)) < 1e-12
    assert np.max(np.abs(np.abs(np.einsum("ij,ij->i", got, ref)) - 1.0)) < 1e-14
    # and it is an interpolation: the records come back (to round-off) where queried
    back = lagrange_quaternions(t_rec, q, t_rec, degree)
    assert np.max(quat_angle_rad(back, q)) < 1e-12
