"""``rgtops roll profile|fit|onboard`` end to end: contract columns, agreement with ops.roll on the in-memory
states, the load written by ``fit --load`` verified, the real ICESat-2 RGT KML accepted, the stages."""
from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from ops import timescales as ts
from ops.roll import roll_profile
from ops.scenarios import glas_scenario
from pipeline.cli import main
from products.ccsds.oem import write_oem
from pipeline.ingest.reftrack_csv import write_csv


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("roll")
    t0, _ = ts.utc_day_bounds_tt_s("2025-10-01")
    sc = glas_scenario(t0, 3 * 4320.0, 1.0)
    k = slice(0, None, 30)       # a 30 s OEM of the current orbit (Hermite back to 1 s)
    write_oem(d / "cur.oem", "CUR", "L99", "GCRF", sc.t_tt_s[k], sc.r_cur_gcrf_m[k], sc.v_cur_gcrf_mps[k],
              creation_date="2025-09-30T00:00:00")
    write_oem(d / "ref.oem", "REF", "L99", "GCRF", sc.t_tt_s[k], sc.r_ref_gcrf_m[k], sc.v_ref_gcrf_mps[k],
              creation_date="2025-09-30T00:00:00")
    (d / "ref.csv").write_bytes(write_csv(np.ones(sc.t_tt_s.size, int), sc.track_lat_deg, sc.track_lon_deg,
                                          sc.track_h_m, ts.tt_s_to_utc(sc.t_tt_s)))
    return d, sc


@pytest.fixture(scope="module")
def profile(files):
    """``rgtops roll profile`` of the scenario at 1 s as CSV text (written to profile.csv for the fit tests;
    a module fixture so the fit test does not depend on which worker ran the profile test)."""
    import contextlib

    d, _ = files
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["roll", "profile", "--ephemeris", str(d / "cur.oem"), "--reference", str(d / "ref.csv"),
                   "--step-s", "1", "--format", "csv"])
    assert rc == 0, err.getvalue()
    (d / "profile.csv").write_text(out.getvalue())
    return out.getvalue()


def _run(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_profile_contract_columns_and_agreement(files, profile):
    d, sc = files
    out = profile
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[0] == ["epoch_utc", "roll_arcsec", "target_lat_deg", "target_lon_deg"]
    assert rows[1][0] == "2025-10-01T00:00:00.000000Z"
    roll = np.array([float(r[1]) if r[1] else np.nan for r in rows[1:]])
    # the OEM spans 3 x 4320 s inclusive; the last epoch(s) may lie past the track's end (no_track: empty)
    assert roll.size == 3 * 4320 + 1 and np.isfinite(roll[:-5]).all()
    # the same roll from the in-memory 1 s states (the OEM is 30 s, Hermite-interpolated; the CSV track
    # is lat/lon in repr precision): 0.01 arcsec = 3 cm on the ground covers the Hermite error
    ref = roll_profile(sc.t_tt_s[:roll.size], sc.r_cur_gcrf_m[:roll.size], sc.v_cur_gcrf_mps[:roll.size],
                       sc.track_itrf_m, gcrf_to_itrf=sc.gcrf_to_itrf[:roll.size]).roll_arcsec
    d_ = np.abs(roll - ref)[:-5]
    print(f"\nCLI profile vs in-memory roll: max |diff| {np.max(d_):.2e} arcsec")
    assert np.max(d_) < 0.01


def test_fit_json_and_verified_load(files, profile, capsys):
    d, _ = files
    rc, out, err = _run(capsys, ["roll", "fit", "--profile", str(d / "profile.csv"), "--segment-s", "4320",
                                 "--order", "7", "--load", str(d / "roll.load"), "--format", "json"])
    assert rc == 0, err
    segs = json.loads(out)
    assert [s["segment"] for s in segs] == [0, 1, 2]
    for s in segs:
        assert set(["start_utc", "end_utc", "order", "max_error_arcsec", "rms_error_arcsec"]) <= set(s)
        assert s["order"] == 7 and s["max_error_arcsec"] < 5.0
    assert segs[0]["start_utc"] == "2025-10-01T00:00:00.000000Z" and segs[1]["start_utc"] == "2025-10-01T01:12:00.000000Z"
    assert "released" in err and (d / "roll.load").read_text().startswith("FORMAT RGTOPS-UPLINK-1\n")
    # an order-1 set misses the 5 arcsec tolerance: the load is refused (exit 1, reason on stderr)
    rc, out, err = _run(capsys, ["roll", "fit", "--profile", str(d / "profile.csv"), "--order", "1",
                                 "--load", str(d / "bad.load"), "--format", "json"])
    assert rc == 1 and "NOT released" in err and "tolerance" in err
    # adaptive
    rc, out, err = _run(capsys, ["roll", "fit", "--profile", str(d / "profile.csv"), "--adaptive",
                                 "--tolerance-arcsec", "1", "--format", "json"])
    assert rc == 0 and max(s["max_error_arcsec"] for s in json.loads(out)) < 1.0
    rc, out, err = _run(capsys, ["roll", "fit", "--profile", str(d / "profile.csv"), "--adaptive", "--order", "7"])
    assert rc == 1 and "adaptive" in err


def test_real_icesat2_kml_reference(data_dir, tmp_path, capsys):
    """The real RGT 1 of cycle 33 (KML, 2026-09-12 21:40 UTC). A spacecraft placed 500 km above the
    KML's own time-tagged vertices (one a minute) along the ellipsoid normal has the track at its geodetic
    nadir, so the roll plane (which contains the nadir) meets the track below it: roll ~ 0 whatever the
    velocity direction."""
    from scipy.interpolate import CubicSpline

    from ops import frames
    from ops.geodesy import geodetic_to_ecef
    from pipeline.cli.cmd_roll import read_reference_files
    from pipeline.stages.roll_profile import track_points

    kml = data_dir / "reftrack" / "IS2_RGT_0001_cycle33_12-Sep-2026.kml"
    ref = read_reference_files([str(kml)])
    xyz, lat, lon, h, et = track_points(ref)
    assert xyz.shape[0] > 5000
    tagged = np.isfinite(et)
    tt = et[tagged]
    r_itrf = geodetic_to_ecef(np.deg2rad(lat[tagged]), np.deg2rad(lon[tagged]), np.full(tt.size, 500e3))
    v_itrf = CubicSpline(tt, r_itrf, axis=0).derivative()(tt)
    r_g, v_g = frames.transform_state(tt, r_itrf, v_itrf, "ITRF", "GCRF")
    write_oem(tmp_path / "above.oem", "SAT", "X", "GCRF", tt, r_g, v_g, creation_date="2026-09-12T00:00:00")
    rc, out, err = _run(capsys, ["roll", "profile", "--ephemeris", str(tmp_path / "above.oem"), "--reference",
                                 str(kml), "--step-s", "60", "--format", "csv"])
    assert rc == 0, err
    rows = list(csv.reader(io.StringIO(out)))[1:]
    roll = np.array([float(r[1]) for r in rows if r[1]])
    # at the tagged epochs the spacecraft is exactly above a KML vertex: |roll| is the KML's own
    # rounding/vertex geometry, well under 1 arcsec (3 m at 500 km)
    print(f"\nICESat-2 RGT 1 KML: {roll.size}/{len(rows)} epochs with roll, |roll| max "
          f"{np.max(np.abs(roll)):.3f} arcsec")
    assert roll.size >= len(rows) - 2 and np.max(np.abs(roll)) < 1.0


def test_onboard_table(capsys):
    rc, out, err = _run(capsys, ["roll", "onboard", "--spacing-s", "60", "--hours", "2", "--format", "json"])
    assert rc == 0, err
    tab = {r["method"]: r for r in json.loads(out)}
    assert set(tab) == {"time", "pointer", "geodetic_latitude", "argument_of_latitude", "linear_crossover"}
    assert tab["argument_of_latitude"]["max_error_arcsec"] < 3.0


def test_onboard_from_two_orbit_files(files, capsys):
    d, _ = files
    rc, out, err = _run(capsys, ["roll", "onboard", "--ephemeris", str(d / "cur.oem"), "--reference-ephemeris",
                                 str(d / "ref.oem"), "--spacing-s", "60", "--hours", "3", "--format", "json"])
    assert rc == 0, err
    tab = {r["method"]: r for r in json.loads(out)}
    assert tab["argument_of_latitude"]["max_error_arcsec"] < 3.0 and tab["pointer"]["n_epochs"] > 10000
    rc, out, err = _run(capsys, ["roll", "onboard", "--ephemeris", str(d / "cur.oem")])
    assert rc == 1 and "go together" in err


def test_profile_errors(files, tmp_path, capsys):
    d, _ = files
    (tmp_path / "junk.txt").write_text("not a track\n")
    rc, out, err = _run(capsys, ["roll", "profile", "--ephemeris", str(d / "cur.oem"), "--reference",
                                 str(tmp_path / "junk.txt")])
    assert rc == 1 and err.startswith("rgtops: error:") and "junk.txt" in err
    (tmp_path / "p.csv").write_text("epoch_utc,roll_arcsec,target_lat_deg,target_lon_deg\n2025-10-01T00:00:00Z,x,,\n")
    rc, out, err = _run(capsys, ["roll", "fit", "--profile", str(tmp_path / "p.csv")])
    assert rc == 1 and "p.csv:2" in err
