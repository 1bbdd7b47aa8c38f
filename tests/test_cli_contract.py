"""The CLI contract of ../shared/DESIGN.md, checked the way an outside script would: exact leading columns
and the named JSON fields, on real or demo inputs. (Each verb's own tests check the numbers.)"""
from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EPH_COLS = ["epoch_utc", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"]


def rgtops(*args, cwd=ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pipeline.cli", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=600)


def _csv(out: str) -> tuple[list[str], list[list[str]]]:
    rows = [r for r in csv.reader(io.StringIO(out)) if r and not r[0].startswith("#")]
    return rows[0], rows[1:]


@pytest.fixture(scope="module")
def small_inputs(demo_ingested):
    src, cfg, dates = demo_ingested
    return src / "demo_inputs" / f"gps_{dates[0].replace('-', '')}.sp3", src / "demo_inputs" / "rgt" / "rgt_set.csv", src


def test_sql_and_export(small_inputs):
    sp3, _, wh = small_inputs
    out = rgtops("sql", "--warehouse", wh, "--format", "json", "SELECT count(*) AS n FROM ephemeris")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)[0]["n"] > 0
    for frame in ("GCRF", "EME2000", "ITRF"):
        out = rgtops("export", "ephemeris", "--warehouse", wh, "--satellite", "L99", "--frame", frame,
                     "--start", "2025-10-01T00:00:00Z", "--end", "2025-10-01T00:10:00Z", "--format", "csv")
        assert out.returncode == 0, out.stderr
        head, rows = _csv(out.stdout)
        assert head == EPH_COLS and rows and rows[0][0].endswith("Z")
    out = rgtops("export", "ephemeris", "--warehouse", wh, "--satellite", "L99", "--frame", "GCRF",
                 "--start", "2025-10-01T00:00:00Z", "--end", "2025-10-01T00:10:00Z", "--format", "oem")
    assert out.returncode == 0 and "CCSDS_OEM_VERS" in out.stdout


def test_propagate_csv(tmp_path):
    state = {"epoch_utc": "2025-10-01T00:00:00Z", "frame": "GCRF", "r_m": [6976470.0, 1165.9, -16700.1],
             "v_mps": [9.085, -527.035, 7542.078], "mass_kg": 970.0, "area_m2": 4.0, "cd": 2.2}
    model = {"gravity": {"model": "j2"}, "drag": {"model": "none"}, "third_body": []}
    (tmp_path / "s.json").write_text(json.dumps(state))
    (tmp_path / "m.json").write_text(json.dumps(model))
    out = rgtops("propagate", "--initial", tmp_path / "s.json", "--duration-s", 600, "--step-s", 60,
                 "--force-model", tmp_path / "m.json", "--format", "csv")
    assert out.returncode == 0, out.stderr
    head, rows = _csv(out.stdout)
    assert head == EPH_COLS and len(rows) == 11
    (tmp_path / "bad.json").write_text(json.dumps({"gravity": {"model": "j2", "colour": 1}}))
    bad = rgtops("propagate", "--initial", tmp_path / "s.json", "--duration-s", 60, "--step-s", 60,
                 "--force-model", tmp_path / "bad.json", "--format", "csv")
    assert bad.returncode != 0 and "colour" in bad.stderr and "Traceback" not in bad.stderr


def test_nodes_roll_attitude(small_inputs, tmp_path):
    sp3, ref, _ = small_inputs
    out = rgtops("nodes", "--ephemeris", sp3, "--format", "csv")
    assert out.returncode == 0, out.stderr
    head, rows = _csv(out.stdout)
    assert head[:4] == ["epoch_utc", "direction", "lon_deg", "alt_m"]
    assert {r[1] for r in rows} == {"ascending", "descending"} and len(rows) >= 28
    out = rgtops("roll", "profile", "--ephemeris", sp3, "--reference", ref, "--step-s", 10, "--format", "csv")
    assert out.returncode == 0, out.stderr
    head, rows = _csv(out.stdout)
    assert head[:4] == ["epoch_utc", "roll_arcsec", "target_lat_deg", "target_lon_deg"]
    prof = tmp_path / "roll.csv"
    prof.write_text(out.stdout)
    fit = rgtops("roll", "fit", "--profile", prof, "--segment-s", 4320, "--order", 7, "--format", "json")
    assert fit.returncode == 0, fit.stderr
    segs = json.loads(fit.stdout)
    segs = segs["segments"] if isinstance(segs, dict) else segs
    assert segs and {"start_utc", "end_utc", "order", "max_error_arcsec", "rms_error_arcsec"} <= set(segs[0])
    att = rgtops("attitude", "--ephemeris", sp3, "--roll", prof, "--step-s", 60, "--format", "csv")
    assert att.returncode == 0, att.stderr
    head, rows = _csv(att.stdout)
    assert head[:8] == ["epoch_utc", "q_x", "q_y", "q_z", "q_w", "roll_arcsec", "yaw_deg", "beta_prime_deg"]
    q = [list(map(float, r[1:5])) for r in rows[:50]]
    assert all(abs(sum(c * c for c in v) - 1.0) < 1e-9 for v in q)
    aem = rgtops("attitude", "--ephemeris", sp3, "--step-s", 600, "--format", "aem")
    assert aem.returncode == 0 and "CCSDS_AEM_VERS" in aem.stdout


def test_design_plan_simulate():
    out = rgtops("design", "repeat", "--swath-km", 6, "--overlap-km", 0.4, "--alt-km", "380:400", "--revs", "70:80",
                 "--format", "json")
    assert out.returncode == 0, out.stderr
    cands = json.loads(out.stdout)
    need = {"revs", "days", "direction", "dlong_deg", "spacing_km", "mean_sma_m", "inclination_deg", "n_min_orbits"}
    assert cands and all(need <= set(c) for c in cands)
    out = rgtops("plan", "burns", "--mission", ROOT / "examples/lee1997_acquisition.toml", "--delta-sma-m",
                 "1544,1381", "--format", "json")
    assert out.returncode == 0, out.stderr
    burns = json.loads(out.stdout)
    burns = burns["burns"] if isinstance(burns, dict) else burns
    assert len(burns) == 2 and all({"delta_sma_m", "dv_mps", "fuel_kg", "burn_s", "mass_after_kg"} <= set(b) for b in burns)
    out = rgtops("plan", "maintenance", "--mission", ROOT / "examples/lee1997_maintenance.toml", "--format", "json")
    assert out.returncode == 0, out.stderr
    m = json.loads(out.stdout)
    assert {"decay_m_per_day", "initial_drift_km_per_rev", "cycle_days", "delta_sma_m", "dv_mps"} <= set(m)
    out = rgtops("plan", "acquisition", "--mission", ROOT / "examples/lee1997_acquisition.toml", "--format", "json")
    assert out.returncode == 0, out.stderr
    out = rgtops("simulate", "control", "--mission", ROOT / "examples/tmla_run8.toml", "--format", "json")
    assert out.returncode == 0, out.stderr
    s = json.loads(out.stdout)
    assert {"coverage_percent", "dv_total_mps", "fuel_kg", "maneuver_orbit_fraction", "n_crossings"} <= set(s)


def test_sql_is_read_only(small_inputs):
    _, _, wh = small_inputs
    for q in ("DROP VIEW ephemeris", "COPY ephemeris TO '/tmp/x.csv'", "ATTACH '/tmp/y.db'", "INSTALL httpfs"):
        out = rgtops("sql", "--warehouse", wh, q)
        assert out.returncode != 0 and "Traceback" not in out.stderr, q
