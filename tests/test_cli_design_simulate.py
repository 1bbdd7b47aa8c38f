"""CLI contract of `rgtops design repeat`, `rgtops simulate control` and `rgtops coverage` (DESIGN.md)."""
import json
from pathlib import Path

import pytest

from pipeline.cli import main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "tmla_run8.toml"
COVERAGE_FIELDS = ["n_crossings", "coverage_percent", "uncovered_km", "n_gaps", "gap_mean_km", "gap_max_km",
                   "overlap_mean_km", "spacing_mean_km", "spacing_std_km"]


def _json(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr()
    assert rc == 0, out.err
    return json.loads(out.out)


def test_design_repeat_json_table5(capsys):
    rows = _json(capsys, ["design", "repeat", "--swath-km", "6", "--overlap-km", "0.4", "--alt-km", "300:400",
                          "--revs", "50:600", "--format", "json"])
    for key in ("revs", "days", "direction", "dlong_deg", "spacing_km", "mean_sma_m", "inclination_deg",
                "n_min_orbits", "n_min_crossings", "efficiency"):
        assert key in rows[0]
    r78 = [r for r in rows if r["revs"] == 78 and r["direction"] == "westward"]
    # TMLA Table 5 runs 6-9: DLONG 23.0775680 (printed to 1e-7 deg)
    assert len(r78) == 1 and abs(r78[0]["dlong_deg"] - 23.0775680) < 0.5e-7
    assert r78[0]["n_min_orbits"] == 3579 and r78[0]["n_min_crossings"] == 7157
    assert [r["revs"] for r in rows] == sorted(r["revs"] for r in rows)
    rows58 = _json(capsys, ["design", "repeat", "--swath-km", "6", "--overlap-km", "0.2", "--alt-km", "300:400",
                            "--revs", "70:150", "--sort", "dlong_deg", "--direction", "eastward", "--format", "json"])
    got = {r["revs"]: r["dlong_deg"] for r in rows58 if r["revs"] in (78, 142)}
    assert abs(got[78] - 23.0762551) < 0.5e-7 and abs(got[142] - 22.8165345) < 0.5e-7   # Table 5 runs 3-5, 1-2
    assert all(r["direction"] == "eastward" for r in rows58)
    assert [r["dlong_deg"] for r in rows58] == sorted(r["dlong_deg"] for r in rows58)
    assert rows58[0]["n_min_orbits"] == 3455 and rows58[0]["n_min_crossings"] == 6910


def test_design_repeat_csv_and_errors(capsys):
    assert main(["design", "repeat", "--swath-km", "6", "--overlap-km", "0.4", "--alt-km", "380:390",
                 "--revs", "78:78", "--format", "csv"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("revs,days,direction,dlong_deg,spacing_km,mean_sma_m")
    assert len(lines) == 3     # eastward and westward R = 78
    assert main(["design", "repeat", "--swath-km", "6", "--overlap-km", "7", "--alt-km", "300:400",
                 "--revs", "50:60"]) == 1
    assert "overlap" in capsys.readouterr().err
    assert main(["design", "repeat", "--swath-km", "6", "--overlap-km", "0.4", "--alt-km", "300-400",
                 "--revs", "50:60"]) == 1


@pytest.mark.slow
def test_simulate_control_run8_and_run11(capsys):
    out = _json(capsys, ["simulate", "control", "--mission", str(EXAMPLE), "--format", "json"])
    for key in ["coverage_percent", "dv_total_mps", "fuel_kg", "maneuver_orbit_fraction", "n_crossings",
                "fidelity", "n_gaps", "n_maneuvers", "max_abs_error_m"] + COVERAGE_FIELDS:
        assert key in out, key
    assert out["fidelity"] == "pc" and out["n_crossings"] == 7157
    assert out["coverage_percent"] > 99.0      # TMLA Table 5 run 8: 99.051 %
    r11 = _json(capsys, ["simulate", "control", "--mission", str(EXAMPLE), "--set", "control.dlong_deg=23.0766006",
                         "--format", "json"])
    with capsys.disabled():
        print(f"\nCLI run 8: {out['coverage_percent']:.3f} % (paper 99.051 %), dV {out['dv_total_mps']:.2f} m/s; "
              f"run 11: {r11['coverage_percent']:.3f} % (paper 52.173 %)")
    assert 45.0 < r11["coverage_percent"] < 56.0
    assert main(["simulate", "control", "--mission", str(EXAMPLE), "--set", "control.fidelity=warp"]) == 1
    assert "fidelity" in capsys.readouterr().err


def test_simulate_monte_carlo(capsys):
    out = _json(capsys, ["simulate", "control", "--mission", str(EXAMPLE), "--set", "control.n_orbits=300",
                         "--set", "coverage.n_crossings=599", "--monte-carlo", "3", "--format", "json"])
    assert len(out["runs"]) == 3 and [r["seed"] for r in out["runs"]] == [0, 1, 2]
    assert out["summary"]["n_runs"] == 3
    assert out["summary"]["dv_total_mps"]["min"] <= out["summary"]["dv_total_mps"]["max"]


def test_coverage_ephemeris_same_fields(capsys, data_dir):
    sp3 = data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"
    out = _json(capsys, ["coverage", "--ephemeris", str(sp3), "--format", "json"])
    for key in COVERAGE_FIELDS + ["n_min_crossings", "complete_cycle", "histogram_counts", "first_epoch_utc"]:
        assert key in out, key
    assert out["satellite"] == "L74" and out["n_crossings"] == 259 and out["complete_cycle"] is False
    assert out["first_epoch_utc"].endswith("Z")
    # 259 swaths of 6 km: at most 1554 km covered of 40075
    assert out["coverage_percent"] < 259 * 6.0 / 40075.0 * 100 + 1e-9
    # latitude bands: at 60 deg the tracks are half as far apart; with no swath overlapping another,
    # the covered fraction doubles exactly
    bands = _json(capsys, ["coverage", "--ephemeris", str(sp3), "--lat-bands-deg", "0,60,80", "--format", "json"])["bands"]
    assert bands[1]["coverage_percent"] == pytest.approx(2 * out["coverage_percent"], rel=1e-9)
    assert main(["coverage", "--ephemeris", str(sp3), "--lat-bands-deg", "0,x"]) == 1
    assert main(["coverage", "--ephemeris", str(data_dir / "flux/SW-All.csv")]) == 1
    assert "error" in capsys.readouterr().err


def test_coverage_satellite_from_warehouse(capsys, data_dir, tmp_path):
    wh = tmp_path / "wh"
    sp3 = data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"
    assert main(["ingest", str(sp3), "--warehouse", str(wh)]) == 0
    capsys.readouterr()
    out = _json(capsys, ["coverage", "--satellite", "L74", "--warehouse", str(wh), "--format", "json"])
    assert out["n_crossings"] == 259
    assert main(["coverage", "--satellite", "NOPE", "--warehouse", str(wh)]) == 1
