"""`rgtops plan burns|maintenance|acquisition` with the shipped Lee et al. 1997 examples (JSON contract
names of issue 6; numbers against Lee Tables 2 and 4, ../shared/reference/seed_tables.md)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline.cli import main

ROOT = Path(__file__).resolve().parents[1]
ACQ = str(ROOT / "examples" / "lee1997_acquisition.toml")
MNT = str(ROOT / "examples" / "lee1997_maintenance.toml")


def _run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_plan_burns_lee_table2(capsys):
    """Lee Table 2 rows 1-5 through the CLI: ΔV within 0.0012 m/s, Δm 0.0008 kg, burn time 0.08 s (2x the measured worst)."""
    rc, out, _ = _run(capsys, "plan", "burns", "--mission", ACQ, "--delta-sma-m", "1544,1381,2918,1209,322",
                      "--format", "json")
    assert rc == 0
    rows = json.loads(out)
    want = [(0.823, 0.233, 24.6), (0.735, 0.208, 22.0), (1.553, 0.439, 46.4), (0.643, 0.182, 19.2),
            (0.171, 0.048, 5.1)]
    assert len(rows) == 5
    for r, (dv, dm, bt) in zip(rows, want):
        assert set(["delta_sma_m", "dv_mps", "fuel_kg", "burn_s", "mass_after_kg"]) <= set(r)
        # Lee Table 2 prints 3 decimals / 0.1 s; measured worst 0.00062 m/s, 0.00040 kg, 0.043 s: 2x
        assert r["dv_mps"] == pytest.approx(dv, abs=0.0012)
        assert r["fuel_kg"] == pytest.approx(dm, abs=0.0008)
        assert r["burn_s"] == pytest.approx(bt, abs=0.08)
    assert rows[-1]["mass_after_kg"] == pytest.approx(498.889, abs=0.0008)   # Table 1 final mass (0.00037)


@pytest.mark.parametrize("rho,decay,cycle,dv", [(2.63e-14, -5.5, 41, 0.116), (1.0e-13, -20.8, 21, 0.221),
                                                (2.69e-13, -56.0, 13, 0.357)])
def test_plan_maintenance_lee_table4(capsys, rho, decay, cycle, dv):
    """Lee Table 4 minimum / nominal / maximum columns via --set atmosphere.density_kgpm3."""
    rc, out, _ = _run(capsys, "plan", "maintenance", "--mission", MNT, "--set", f"atmosphere.density_kgpm3={rho}",
                      "--format", "json")
    assert rc == 0
    o = json.loads(out)
    for k in ("decay_m_per_day", "initial_drift_km_per_rev", "cycle_days", "delta_sma_m", "dv_mps", "burns"):
        assert k in o
    # measured worst 0.53 % / 2.5 % / 5.6 % (test_maneuvers_lee.test_lee_table4_maintenance says why 1/5/8 %)
    assert o["decay_m_per_day"] == pytest.approx(decay, rel=0.01)
    assert o["cycle_days"] == pytest.approx(cycle, rel=0.05)
    assert o["dv_mps"] == pytest.approx(dv, rel=0.08)
    assert o["initial_drift_km_per_rev"] < 0          # westward first (east positive convention)
    assert len(o["burns"]) == 1 and o["burns"][0]["note"] in ("perigee", "apogee")


def test_plan_acquisition_sequence(capsys):
    rc, out, _ = _run(capsys, "plan", "acquisition", "--mission", ACQ, "--format", "json")
    assert rc == 0
    rows = json.loads(out)
    assert len(rows) == 5 and [r["rev"] for r in rows] == [0, 28, 56, 84, 112]
    # Σ Δa: ideal - initial SMA (7.51 km, Table 1) plus the decay over 140 revs
    assert 7510.0 < sum(r["delta_sma_m"] for r in rows) < 7510.0 + 400.0
    assert rows[-1]["mass_after_kg"] == pytest.approx(500.0 - sum(r["fuel_kg"] for r in rows), abs=1e-9)


def test_plan_errors_are_one_line(capsys):
    rc, _, err = _run(capsys, "plan", "maintenance", "--set", "atmosphere.model=tmla_exponential", "--format", "json")
    assert rc == 1 and err.startswith("rgtops: error:") and "atmosphere.model" in err
    rc, _, err = _run(capsys, "plan", "burns", "--mission", ACQ, "--delta-sma-m", "1,x")
    assert rc == 1 and "--delta-sma-m" in err
    rc, _, err = _run(capsys, "plan", "maintenance", "--mission", MNT, "--set", "maneuver.bogus=1")
    assert rc == 1 and "maneuver.bogus" in err
    # an explicit decay works with any atmosphere model
    rc, out, _ = _run(capsys, "plan", "maintenance", "--decay-m-per-day", "-20.8", "--format", "json")
    assert rc == 0 and json.loads(out)["decay_m_per_day"] == pytest.approx(-20.8)


def test_console_script_runs():
    exe = Path(sys.executable).with_name("rgtops")
    if not exe.exists():
        from ci import missing

        missing("console script not installed in this environment")   # fails under CI=true
    p = subprocess.run([str(exe), "plan", "maintenance", "--mission", MNT, "--format", "json"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["cycle_days"] == pytest.approx(21, rel=0.05)   # measured 20.78 (Lee Table 4)


def test_plan_maintenance_demo_orbit_averaged_density(capsys):
    """The demo mission (nrlmsise00 with constant flux) gets its eq. 14 density averaged over a revolution:
    at ~590 km and F10.7 = 150 the NRLMSISE-00 mean density lies in 1e-13..2e-12 kg/m³ (textbook range),
    so the decay of the 970 kg / 4 m² spacecraft is 2..60 m/day."""
    rc, out, _ = _run(capsys, "plan", "maintenance", "--format", "json")
    assert rc == 0
    o = json.loads(out)
    assert -60.0 < o["decay_m_per_day"] < -2.0
    assert o["burn_mode"] == "hohmann_pair" and [b["arg_lat_deg"] for b in o["burns"]] == [0.0, 180.0]
