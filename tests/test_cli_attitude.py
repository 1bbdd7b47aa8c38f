"""``rgtops attitude`` (the CLI contract of DESIGN.md) and the attitude stage.

Input: the LEO_10s.oem sample of ../shared/data (ICRF/UTC, 1 h at 10 s; SOURCES.md: synthetic test
object, fine for geometry). Independent checks written here: the geodetic nadir from ERFA ``gc2gd``
(SOFA) and Orekit's GCRF→ITRF for the zero-roll boresight, the memo roll sign for a non-zero roll.
"""
from __future__ import annotations

import csv
import io
import json

import erfa
import numpy as np
import pytest

from ops import attitude as A
from ops import timescales as ts
from pipeline.cli import main

COLUMNS = "epoch_utc,q_x,q_y,q_z,q_w,roll_arcsec,yaw_deg,beta_prime_deg"


@pytest.fixture
def oem(data_dir):
    return str(data_dir / "ephemeris" / "oem" / "LEO_10s.oem")


def _run(capsys, argv):
    rc = main(argv)
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def _csv(text):
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], rows[1:]


@pytest.mark.xdist_group("orekit")
def test_csv_columns_and_zero_roll_boresight_is_geodetic_nadir(capsys, oem):
    rc, out, _ = _run(capsys, ["attitude", "--ephemeris", oem, "--step-s", "5", "--format", "csv"])
    assert rc == 0
    head, rows = _csv(out)
    assert ",".join(head) == COLUMNS
    assert len(rows) == 721  # 1 h at 5 s, both ends
    q = np.array([[float(x) for x in r[1:5]] for r in rows])
    assert np.abs(np.linalg.norm(q, axis=1) - 1).max() < 1e-15 * 10
    assert all(float(r[5]) == 0.0 for r in rows)
    # boresight (body +Z rotated to GCRF by M(q)^T) vs the geodetic nadir built here
    from pipeline.ingest.service import read_ephemeris_file
    from ops.interpolation import hermite

    eph = read_ephemeris_file(oem)
    t = ts.utc_to_tt_s(np.array([ts.parse_iso(r[0]) for r in rows], dtype="datetime64[ns]"))
    r_g, _ = hermite(eph.t_tt_s, eph.r_gcrf_m, eph.v_gcrf_mps, t, 6)
    from oracle import orekit

    ok = orekit()
    worst = 0.0
    for k in range(0, len(rows), 60):
        m = ok.gcrf.getTransformTo(ok.itrf, ok.date(t[k]))
        ri = ok.vec(m.transformPosition(ok.Vector3D(*map(float, r_g[k]))))
        lon, lat, _ = erfa.gc2gd(1, ri)
        down = -np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])
        down_g = ok.vec(m.getInverse().transformVector(ok.Vector3D(*map(float, down))))
        b = A.boresight_gcrf(q[k:k + 1])[0]
        worst = max(worst, np.degrees(np.arctan2(np.linalg.norm(np.cross(b, down_g)), np.dot(b, down_g))) * 3600)
    print(f"\nCLI zero roll: boresight vs geodetic nadir (Orekit ITRF + ERFA gc2gd) max {worst:.2e} arcsec")
    assert worst < 0.01  # same bound as the orbit-frame acceptance


def test_roll_csv_is_interpolated_and_applied(capsys, oem, tmp_path):
    # a roll profile CSV exactly as `rgtops roll profile` prints it: 1 s, one gap (empty roll)
    from pipeline.ingest.service import read_ephemeris_file

    eph = read_ephemeris_file(oem)
    t0 = eph.t_tt_s[0]
    t_roll = t0 + np.arange(0.0, 3600.0, 1.0)
    roll = 100.0 + 200.0 * np.sin((t_roll - t0) / 600.0)
    lines = ["epoch_utc,roll_arcsec,target_lat_deg,target_lon_deg"]
    for k, (tk, rk) in enumerate(zip(t_roll, roll)):
        iso = ts.format_iso_utc(ts.tt_s_to_utc(np.array([tk])))[0]
        lines.append(f"{iso},{'' if 1000 <= k < 1100 else repr(float(rk))},10.0,20.0")
    p = tmp_path / "roll.csv"
    p.write_text("\n".join(lines) + "\n")
    rc, out, _ = _run(capsys, ["attitude", "--ephemeris", oem, "--roll", str(p), "--step-s", "2.5",
                               "--format", "csv"])
    assert rc == 0
    _, rows = _csv(out)
    t = ts.utc_to_tt_s(np.array([ts.parse_iso(r[0]) for r in rows], dtype="datetime64[ns]"))
    got = np.array([float(r[5]) for r in rows])
    expect = 100.0 + 200.0 * np.sin((t - t0) / 600.0)
    in_gap = (t - t0 > 999.0) & (t - t0 < 1100.0)
    valid = (t - t0 <= 3599.0) & ~in_gap
    # linear interpolation of a 200-arcsec sine between 1 s samples: error < 200 (1/600)^2 / 8 arcsec
    assert np.abs(got[valid] - expect[valid]).max() < 200.0 / 600.0**2 / 8 + 1e-9
    assert np.all(got[in_gap] == 0.0)  # no roll in the gap: zero (mode no_roll in the table)
    # the roll acts as DESIGN.md says: boresight = cos β n − sin β Y_o
    from ops.interpolation import hermite

    r_g, v_g = hermite(eph.t_tt_s, eph.r_gcrf_m, eph.v_gcrf_mps, t, 6)
    m_o = A.orbit_frame_dcm(t, r_g, v_g)
    q = np.array([[float(x) for x in r[1:5]] for r in rows])
    beta = np.deg2rad(got / 3600.0)
    want = np.cos(beta)[:, None] * m_o[:, 2] - np.sin(beta)[:, None] * m_o[:, 1]
    assert np.abs(A.boresight_gcrf(q) - want).max() < 1e-12


def test_aem_and_json_outputs_agree_with_csv(capsys, oem):
    _, out_csv, _ = _run(capsys, ["attitude", "--ephemeris", oem, "--step-s", "30", "--format", "csv"])
    rc, out_aem, _ = _run(capsys, ["attitude", "--ephemeris", oem, "--step-s", "30", "--format", "aem"])
    assert rc == 0
    from products.ccsds.aem import parse_aem

    seg = parse_aem(out_aem).segments[0]
    _, rows = _csv(out_csv)
    q = np.array([[float(x) for x in r[1:5]] for r in rows])
    assert np.abs(seg.quaternions_a2b() - q).max() < 1e-12
    rc, out_json, _ = _run(capsys, ["attitude", "--ephemeris", oem, "--step-s", "30", "--format", "json"])
    doc = json.loads(out_json)
    assert len(doc["rows"]) == len(rows) and doc["rows"][0]["regime"] in A.REGIMES
    assert doc["rows"][0]["mode"] == "nominal"


def test_bad_roll_file_is_one_line_error(capsys, oem, tmp_path):
    p = tmp_path / "roll.csv"
    p.write_text("epoch_utc,roll_arcsec,target_lat_deg,target_lon_deg\n2020-06-01T12:00:00Z,abc,1,2\n")
    rc, _, err = _run(capsys, ["attitude", "--ephemeris", oem, "--roll", str(p)])
    assert rc == 1 and f"{p}:2: roll_arcsec 'abc' is not a number" in err
    p.write_text("time,roll\n")
    rc, _, err = _run(capsys, ["attitude", "--ephemeris", oem, "--roll", str(p)])
    assert rc == 1 and ":1: header must be" in err


def test_targets_option_reports_passes(capsys, oem, tmp_path):
    from pipeline.ingest.service import read_ephemeris_file

    eph = read_ephemeris_file(oem)
    k = len(eph) // 2
    g = A.gcrf_to_itrf_matrices(eph.t_tt_s[k:k + 1])[0]
    lon, lat, _ = erfa.gc2gd(1, g @ eph.r_gcrf_m[k])
    p = tmp_path / "targets.csv"
    p.write_text("name,lat_deg,lon_deg,h_m,earliest_utc,latest_utc\n"
                 f"UNDER,{float(np.degrees(lat))!r},{float(np.degrees(lon))!r},0.0,2020-06-01T00:00:00Z,2020-06-02T00:00:00Z\n")
    rc, out, err = _run(capsys, ["attitude", "--ephemeris", oem, "--targets", str(p), "--format", "json"])
    assert rc == 0
    doc = json.loads(out)
    assert "target UNDER: closest approach" in err and "accepted" in err
    modes = {r["mode"] for r in doc["rows"]}
    assert {"nominal", "target", "slew"} <= modes
    bad = tmp_path / "bad.csv"
    bad.write_text("name,lat_deg,lon_deg,h_m,earliest_utc,latest_utc\nX,95,0,0,2020-06-01T00:00:00Z,2020-06-02T00:00:00Z\n")
    rc, _, err = _run(capsys, ["attitude", "--ephemeris", oem, "--targets", str(bad)])
    assert rc == 1 and "bad.csv:2: lat_deg 95.0 outside [-90, 90]" in err


# ------------------------------------------------------------------------------------------------ stage
def test_stage_history_continues_regime_across_days():
    import pyarrow as pa

    from pipeline.stages.attitude import history_from_table

    t = 8.1e8 + np.arange(0.0, 10.0)
    prev = pa.table({"epoch_tt_s": t, "regime": ["pos_low"] * 4 + ["pos_high"] * 6})
    assert history_from_table(prev) == {"regime": "pos_high", "last_switch_tt_s": t[4]}
    assert history_from_table(pa.table({"epoch_tt_s": t, "regime": ["neg_low"] * 10})) == \
        {"regime": "neg_low", "last_switch_tt_s": None}


def test_stage_run_writes_table_and_verified_products(warehouse, oem):
    from schemas import base as schemas

    from pipeline.config import load_mission
    from pipeline.ingest.service import read_ephemeris_file
    from pipeline.stages import attitude as stage
    from pipeline.stages.base import StageContext
    from products.verify import verify_product

    eph = read_ephemeris_file(oem)
    spec = schemas.get("predicted_ephemeris")
    cols = {"epoch_utc": ts.tt_s_to_utc(eph.t_tt_s), "epoch_tt_s": eph.t_tt_s}
    for i, c in enumerate(("x_m", "y_m", "z_m")):
        cols[c] = eph.r_gcrf_m[:, i]
    for i, c in enumerate(("vx_mps", "vy_mps", "vz_mps")):
        cols[c] = eph.v_gcrf_mps[:, i]
    import pyarrow as pa

    if "object_id" in spec.schema.names:
        cols["object_id"] = ["L99"] * len(eph)
    if "satellite" in spec.schema.names:
        cols["satellite"] = ["L99"] * len(eph)
    tab = pa.table({k: v for k, v in cols.items() if k in spec.schema.names})
    warehouse.write("predicted_ephemeris", tab, date="2020-06-01")
    ctx = StageContext("2020-06-01", load_mission(), warehouse, "L99")
    res = stage.run(ctx)
    assert res.status == "ok", res.message
    assert res.rows == 3601
    for path in res.outputs[1:]:
        v = verify_product(__import__("pathlib").Path(path), warehouse, "2020-06-01")
        assert v.ok, v.message
