"""``rgtops export ephemeris`` of the ingested Sentinel-3A SP3 against Orekit (independent reference, tests only).

Orekit gets the file's own text (TAI epoch, ITRF km and dm/s) and transforms it with its IERS 2010 ITRF
(sub-daily tidal EOP terms included: ``simpleEOP=false``) to GCRF and EME2000; the exported CSV must agree
to better than 1 cm in position (issue 17; 5 cm and 0.1 mm/s before ops.frames had the IERS 2010 sub-daily
terms) — measured 1.6 mm, 2.1 μm/s (tests/test_frames_orekit.py says where the rest comes from).
"""
from __future__ import annotations

import csv

import numpy as np
import pytest

from pipeline.cli import main

STEP = 50  # every 50th epoch of 13 109: 263 epochs spread over the 9 days


def _raw_records(path):
    """(TAI calendar fields, r_km, v_dms) of every epoch, read straight from the text (cols per SP3-c)."""
    out, ep, p = [], None, None
    for ln in path.read_text().splitlines():
        if ln.startswith("*"):
            ep = (int(ln[3:7]), int(ln[8:10]), int(ln[11:13]), int(ln[14:16]), int(ln[17:19]), float(ln[19:31]))
        elif ln.startswith("PL74"):
            p = [float(ln[4:18]), float(ln[18:32]), float(ln[32:46])]
        elif ln.startswith("VL74"):
            out.append((ep, p, [float(ln[4:18]), float(ln[18:32]), float(ln[32:46])]))
    return out


def _export(wh, frame, path):
    assert main(["export", "ephemeris", "--warehouse", str(wh), "--satellite", "L74", "--frame", frame,
                 "--format", "csv", "--output", str(path)]) == 0
    lines = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
    rows = list(csv.reader(lines))
    assert rows[0] == ["epoch_utc", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"]
    return rows[1:]


@pytest.mark.oracle
@pytest.mark.slow
@pytest.mark.xdist_group("orekit")
def test_export_gcrf_eme2000_vs_orekit(data_dir, tmp_path):
    try:
        from oracle import orekit
    except ImportError:  # pragma: no cover
        from tests.oracle import orekit
    ok = orekit()
    from org.orekit.time import AbsoluteDate, TimeScalesFactory

    tai = TimeScalesFactory.getTAI()
    f = data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"
    wh = tmp_path / "wh"
    assert main(["ingest", "--warehouse", str(wh), str(f)]) == 0
    raw = _raw_records(f)
    assert len(raw) == 13109
    for frame, ofr in (("GCRF", ok.gcrf), ("EME2000", ok.eme2000)):
        rows = _export(wh, frame, tmp_path / f"{frame}.csv")
        assert len(rows) == 13109
        dr, dv, dt, dr0, dv0 = [], [], [], [], []
        for k in range(0, len(rows), STEP):
            (y, mo, d, h, mi, s), p_km, v_dms = raw[k]
            date = AbsoluteDate(y, mo, d, h, mi, s, tai)
            dt.append(abs(AbsoluteDate(rows[k][0][:-1], ok.utc).durationFrom(date)))
            tr = ok.itrf.getTransformTo(ofr, date)
            pv = tr.transformPVCoordinates(ok.PVCoordinates(ok.Vector3D(*[x * 1e3 for x in p_km]),
                                                            ok.Vector3D(*[x * 0.1 for x in v_dms])))
            r_ref, v_ref = ok.vec(pv.getPosition()), ok.vec(pv.getVelocity())
            got = np.array([float(x) for x in rows[k][1:]])
            dr.append(np.linalg.norm(got[:3] - r_ref))
            dv.append(np.linalg.norm(got[3:] - v_ref))
            if k % (4 * STEP) == 0:  # Orekit without the sub-daily tidal EOP terms (simpleEOP=true)
                pv0 = ok.itrf_simple.getTransformTo(ofr, date).transformPVCoordinates(
                    ok.PVCoordinates(ok.Vector3D(*[x * 1e3 for x in p_km]), ok.Vector3D(*[x * 0.1 for x in v_dms])))
                dr0.append(np.linalg.norm(got[:3] - ok.vec(pv0.getPosition())))
                dv0.append(np.linalg.norm(got[3:] - ok.vec(pv0.getVelocity())))
        dr, dv = np.array(dr), np.array(dv)
        print(f"  same vs Orekit ITRF without tidal EOP terms (simpleEOP=true), {len(dr0)} epochs: position max "
              f"{max(dr0) * 1e3:.3f} mm, velocity max {max(dv0) * 1e3:.5f} mm/s")
        # ops.frames applies the IERS 2010 sub-daily terms: against Orekit without them it must differ by
        # their size (3-4 cm on this file), which shows the comparison below sees them
        assert max(dr0) > 0.02
        print(f"export {frame} vs Orekit ITRF(IERS2010, tides)→{frame}, {dr.size} epochs: "
              f"position max {dr.max() * 1e3:.2f} mm (rms {np.sqrt(np.mean(dr ** 2)) * 1e3:.2f} mm), "
              f"velocity max {dv.max() * 1e3:.4f} mm/s, epoch label max {max(dt) * 1e6:.3f} µs")
        assert max(dt) < 1e-6     # UTC label written to the microsecond, TAI-UTC = 37 s
        assert dr.max() < 0.01    # issue 17 acceptance: 1 cm
        assert dr.max() < 3.2e-3  # measured 1.61 mm
        assert dv.max() < 5e-6    # measured 2.1 μm/s (issue 3 acceptance was 0.1 mm/s)


def test_export_itrf_returns_file_values_and_round_trip(data_dir, tmp_path):
    """ITRF export = the file's numbers (1 µm); GCRF export taken back to ITRF by ops.frames: 1 µm, 1 µm/s."""
    from ops import frames, timescales

    f = data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"
    wh = tmp_path / "wh"
    assert main(["ingest", "--warehouse", str(wh), str(f)]) == 0
    raw = _raw_records(f)
    it = _export(wh, "ITRF", tmp_path / "itrf.csv")
    gc = _export(wh, "GCRF", tmp_path / "gcrf.csv")
    idx = np.arange(0, len(raw), 97)
    ref = np.array([[x * 1e3 for x in raw[k][1]] + [x * 0.1 for x in raw[k][2]] for k in idx])
    got = np.array([[float(x) for x in it[k][1:]] for k in idx])
    assert np.abs(got - ref).max() < 1e-6
    g = np.array([[float(x) for x in gc[k][1:]] for k in idx])
    t = timescales.utc_to_tt_s(np.array([timescales.parse_iso(gc[k][0]) for k in idx]))
    r, v = frames.transform_state(t, g[:, :3], g[:, 3:], "GCRF", "ITRF")
    print(f"GCRF→ITRF round trip: {np.abs(r - ref[:, :3]).max() * 1e6:.3f} µm, "
          f"{np.abs(v - ref[:, 3:]).max() * 1e6:.4f} µm/s")
    assert np.abs(r - ref[:, :3]).max() < 1e-5   # float64 at 7000 km: ~1e-9 m relative per rotation
    assert np.abs(v - ref[:, 3:]).max() < 1e-6
    # --start/--end select an inclusive UTC window; the OEM export parses back
    out = tmp_path / "w.oem"
    assert main(["export", "ephemeris", "--warehouse", str(wh), "--satellite", "L74", "--frame", "EME2000",
                 "--start", "2018-12-25T00:00:23Z", "--end", "2018-12-25T00:10:23Z", "--format", "oem",
                 "--output", str(out)]) == 0
    from pipeline.ingest.service import read_ephemeris_file
    e = read_ephemeris_file(out)
    assert len(e) == 11 and e.object_id == "L74"
