"""``rgtops propagate``: the DESIGN.md contract (STATE.json, MODEL.json, csv columns, OEM), checked
against Kepler's equation (two-body, solved here independently) and round-tripped through the OEM reader."""
from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest

from pipeline.cli import main

MU = 3.986004415e14   # EGM2008 GM: the two_body model's default (the packaged gravity file's)


def _kepler(r0, v0, dt):
    """Two-body state after dt by Kepler's equation in difference form (Vallado 2013, alg. 8, f and g)."""
    r0n = np.linalg.norm(r0)
    a = 1.0 / (2.0 / r0n - v0 @ v0 / MU)
    n = math.sqrt(MU / a ** 3)
    sig = r0 @ v0 / math.sqrt(MU * a)
    dE = n * dt
    for _ in range(50):
        fE = dE + sig * (1 - math.cos(dE)) - (1 - r0n / a) * math.sin(dE) - n * dt
        dE -= fE / (1 + sig * math.sin(dE) - (1 - r0n / a) * math.cos(dE))
    f = 1 - a / r0n * (1 - math.cos(dE))
    g = dt - (dE - math.sin(dE)) / n
    r = f * r0 + g * v0
    rn = np.linalg.norm(r)
    fd = -math.sqrt(MU * a) / (rn * r0n) * math.sin(dE)
    gd = 1 - a / rn * (1 - math.cos(dE))
    return r, fd * r0 + gd * v0


def _write(tmp_path, name, obj):
    p = tmp_path / name
    p.write_text(json.dumps(obj))
    return str(p)


STATE = {"epoch_utc": "2025-10-01T00:00:00Z", "frame": "GCRF", "r_m": [6968137.0, 1200.0, -3400.0],
         "v_mps": [10.0, -525.0, 7543.0], "mass_kg": 970.0, "area_m2": 4.0, "cd": 2.2}


def _run(capsys, args):
    rc = main(args)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_csv_two_body_matches_kepler(tmp_path, capsys):
    st = _write(tmp_path, "state.json", STATE)
    model = _write(tmp_path, "model.json", {"gravity": {"model": "two_body"}, "drag": {"model": "none"}})
    rc, out, err = _run(capsys, ["propagate", "--initial", st, "--duration-s", "6000", "--step-s", "600",
                                 "--force-model", model, "--format", "csv"])
    assert rc == 0, err
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[0] == ["epoch_utc", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"]
    assert len(rows) == 12 and rows[1][0] == "2025-10-01T00:00:00.000000Z" and rows[-1][0] == "2025-10-01T01:40:00.000000Z"
    r0, v0 = np.array(STATE["r_m"]), np.array(STATE["v_mps"])
    worst = 0.0
    for k, row in enumerate(rows[1:]):
        r_ref, v_ref = _kepler(r0, v0, 600.0 * k)
        worst = max(worst, np.linalg.norm(np.array(row[1:4], float) - r_ref))
    print(f"rgtops propagate two_body vs Kepler's equation over 6000 s: {worst*1e3:.3f} mm")
    assert worst < 1e-3   # rtol 1e-11 integration, ~50 steps


@pytest.mark.xdist_group("orekit")
def test_itrf_input_and_oem_round_trip(tmp_path, capsys):
    """An ITRF initial state: the ITRF state is made by Orekit (GCRF -> ITRF, IERS 2010 with the tidal
    EOP terms; tests/oracle.py), not ops.frames, so the CLI's ITRF -> GCRF is checked against an
    independent transform: epoch 0 comes back as the original GCRF state within the frames' measured
    agreement with Orekit (measured 12.9 mm, 9.2 µm/s; README frames row 1.4 cm)."""
    from oracle import orekit

    from ops import timescales as ts
    from pipeline.ingest import oem as oem_reader
    from pipeline.ingest.base import IngestOptions, SourceFile

    ok = orekit()
    t0 = float(ts.utc_to_tt_s(np.datetime64("2025-10-01T00:00:00"))[0])
    r_i, v_i = ok.pv(ok.gcrf, ok.itrf, t0, STATE["r_m"], STATE["v_mps"])
    st = _write(tmp_path, "state_itrf.json", {**STATE, "frame": "ITRF", "r_m": r_i.tolist(),
                                               "v_mps": v_i.tolist()})
    rc, out_csv, err = _run(capsys, ["propagate", "--initial", st, "--duration-s", "1200", "--step-s", "300"])
    assert rc == 0, err
    rows = list(csv.reader(io.StringIO(out_csv)))[1:]
    # epoch 0 in GCRF is the original GCRF state (Orekit GCRF -> ITRF, rgtops ITRF -> GCRF)
    dr = np.linalg.norm(np.array(rows[0][1:4], float) - STATE["r_m"])
    dv = np.linalg.norm(np.array(rows[0][4:7], float) - STATE["v_mps"])
    with capsys.disabled():
        print(f"\nITRF input (Orekit) back to GCRF: {dr * 1e3:.2f} mm, {dv * 1e6:.2f} µm/s")
    assert dr < 0.026 and dv < 2e-5     # measured 12.9 mm, 9.2 µm/s: 2x
    oem_path = tmp_path / "out.oem"
    rc, _, err = _run(capsys, ["propagate", "--initial", st, "--duration-s", "1200", "--step-s", "300",
                               "--format", "oem", "--output", str(oem_path)])
    assert rc == 0, err
    data = oem_path.read_bytes()
    res = oem_reader.parse(data, SourceFile("out.oem", str(oem_path), "0" * 64), IngestOptions())
    eph = res.tables["ephemeris"]
    xs = np.array(eph.column("x_m").to_pylist())
    assert len(xs) == len(rows)
    assert np.abs(xs - np.array([float(r[1]) for r in rows])).max() < 1e-5   # OEM km with 9 decimals


def test_unknown_model_key_and_bad_json_are_one_line_errors(tmp_path, capsys):
    st = _write(tmp_path, "state.json", STATE)
    bad = _write(tmp_path, "bad.json", {"gravity": {"model": "field", "degre": 8}})
    rc, out, err = _run(capsys, ["propagate", "--initial", st, "--duration-s", "60", "--step-s", "60",
                                 "--force-model", bad])
    assert rc == 1 and "gravity.degre" in err and err.count("\n") == 1
    broken = tmp_path / "broken.json"
    broken.write_text('{"epoch_utc": "2025-10-01T00:00:00Z",\n "r_m": [1, 2,\n')
    rc, out, err = _run(capsys, ["propagate", "--initial", str(broken), "--duration-s", "60", "--step-s", "60"])
    assert rc == 1 and "line 3" in err
    rc, out, err = _run(capsys, ["propagate", "--initial", _write(tmp_path, "s2.json", {**STATE, "speed": 1}),
                                 "--duration-s", "60", "--step-s", "60"])
    assert rc == 1 and "speed" in err


def test_design_example_model_runs(tmp_path, capsys):
    """DESIGN.md's MODEL.json example (EGM2008_120.gfc name at degree 20 → the packaged 20×20 records)."""
    st = _write(tmp_path, "state.json", STATE)
    model = _write(tmp_path, "model.json", {"gravity": {"model": "field", "file": "EGM2008_120.gfc", "degree": 20,
                                                          "order": 20},
                                              "drag": {"model": "harris_priester", "hp_n": 6},
                                              "third_body": ["sun", "moon"]})
    rc, out, err = _run(capsys, ["propagate", "--initial", st, "--duration-s", "600", "--step-s", "600",
                                 "--force-model", model, "--format", "json"])
    assert rc == 0, err
    res = json.loads(out)
    assert len(res) == 2 and set(res[0]) == {"epoch_utc", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"}


def test_force_model_from_mission_defaults():
    from ops.propagator import ForceModel
    from pipeline.config import load_mission

    fm = ForceModel.from_mission(load_mission(None))
    assert fm.gravity_model == "field" and fm.degree == 20 and fm.drag_model == "nrlmsise00"
    assert fm.third_body == ("sun", "moon")
    with pytest.raises(ValueError, match="drag.hp"):
        ForceModel.from_dict({"drag": {"hp": 6}})
