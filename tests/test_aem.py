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


# ----------------------------------------------------------------------------------- quaternion load
def _load_case():
    t = ts.utc_to_tt_s(EP0) + np.arange(0.0, 3600.0, 1.0)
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
