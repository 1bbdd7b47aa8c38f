"""Campaigns (pipeline/campaign.py, rgtops campaign): a 2-worker Dask LocalCluster writes the same
campaign_results bytes as the serial run; resume skips finished members and reruns changed or
corrupted ones; spec errors name the file and key; members are `simulate control` runs; the TMLA
DLONG sensitivity (Table 5 runs 8, 11, 12) from the example spec."""
from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from pipeline import campaign
from pipeline.cli import main as cli_main
from pipeline.warehouse import Warehouse

ROOT = Path(__file__).resolve().parents[1]
RUN8 = ROOT / "examples" / "tmla_run8.toml"


def _spec(tmp_path: Path, body: str, name: str = "spec.toml") -> Path:
    p = tmp_path / name
    p.write_text(body)
    return p


SMALL = f"""
[campaign]
id = "small"
mission = "{RUN8}"
seeds = [0, 1]
set = ["control.n_orbits=200"]
[grid]
"control.dlong_deg" = [23.0775680, 23.0772455]
[random]
n = 2
seed = 3
"spacecraft.area_m2" = {{uniform = [0.8, 1.2]}}
[[point]]
label = "light"
"spacecraft.mass_kg" = 200.0
"""


def _parts(wh: Path) -> dict[str, bytes]:
    d = wh / "campaign_results"
    return {p.name: p.read_bytes() for p in sorted(d.glob("*.parquet"))}


@pytest.mark.slow
def test_local_cluster_equals_serial_byte_for_byte(tmp_path):
    spec = campaign.load_spec(_spec(tmp_path, SMALL))
    assert len(spec.members) == (2 * 2 + 1) * 2           # grid x draws + point, x seeds
    a = campaign.run_campaign(spec, tmp_path / "serial", workers=0)
    b = campaign.run_campaign(spec, tmp_path / "dask", workers=2)
    print(f"\nserial {a.wall_s:.1f} s, LocalCluster(2) {b.wall_s:.1f} s for {a.members} members")
    assert (a.ran, a.failed, b.ran, b.failed) == (10, 0, 10, 0)
    assert b.engine == "LocalCluster 2 workers" and a.engine == "serial"
    pa_, pb = _parts(tmp_path / "serial"), _parts(tmp_path / "dask")
    assert list(pa_) == [f"small-m{k:05d}.parquet" for k in range(10)]
    assert pa_ == pb                                       # the bytes, not only the values
    # --scheduler ADDRESS: an existing cluster (here a 1-worker one started apart from the client)
    from distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        c = campaign.run_campaign(spec, tmp_path / "remote", scheduler=cl.scheduler_address)
    assert c.engine.startswith("scheduler tcp://") and _parts(tmp_path / "remote") == pa_
    ca = json.loads((tmp_path / "serial" / "campaign_results" / "_checksums.json").read_text())
    cb = json.loads((tmp_path / "dask" / "campaign_results" / "_checksums.json").read_text())
    assert ca == cb
    rows = campaign.read_results(Warehouse(tmp_path / "dask"), "small").to_pylist()
    # the members differ where their inputs differ (the test can fail if members collapse to one run)
    assert rows[0]["coverage_percent"] != rows[4]["coverage_percent"]          # DLONG
    assert rows[0]["max_abs_error_m"] != rows[1]["max_abs_error_m"]            # seed
    assert rows[0]["area_m2"] != rows[2]["area_m2"] and 0.8 <= rows[2]["area_m2"] <= 1.2
    assert rows[8]["label"] == "light" and rows[8]["mass_kg"] == 200.0
    # wall times are kept out of the deterministic rows, in campaign_timings
    t = Warehouse(tmp_path / "dask").read("campaign_timings").to_pylist()
    assert len(t) == 10 and all(r["wall_s"] > 0 for r in t)
    assert all(r["worker"].startswith("tcp://") for r in t)
    # and the catalog answers SQL over the member partitions
    from pipeline.sql import run_readonly_query
    res = run_readonly_query(str(tmp_path / "dask"), "SELECT count(*) AS n FROM campaign_results "
                             "WHERE campaign_id = 'small' AND status = 'ok'")
    n = res.column("n")[0].as_py() if hasattr(res, "column") else res
    assert n == 10


def test_member_is_a_simulate_control_run(tmp_path, capsys):
    # the member row equals `rgtops simulate control` with the same overrides and seed
    spec = campaign.load_spec(_spec(tmp_path, f"""
[campaign]
id = "one"
mission = "{RUN8}"
seeds = [4]
set = ["control.n_orbits=150"]
[[point]]
"control.noise_sigma_m" = 10.0
"""))
    res = campaign.run_member(spec.members[0])
    rc = cli_main(["simulate", "control", "--mission", str(RUN8), "--set", "control.n_orbits=150",
                   "--set", "control.noise_sigma_m=10.0", "--set", "control.seed=4", "--format", "json"])
    assert rc == 0
    ref = json.loads(capsys.readouterr().out)
    row = res["row"]
    assert row["status"] == "ok" and row["seed"] == 4 and row["noise_sigma_m"] == 10.0
    for k in ("coverage_percent", "dv_total_mps", "fuel_kg", "n_maneuvers", "max_abs_error_m", "n_crossings"):
        assert row[k] == ref[k], k
    assert row["params_json"] == '{"control.noise_sigma_m":10.0}'


def test_resume_skips_finished_and_reruns_changed(tmp_path):
    body = f"""
[campaign]
id = "res"
mission = "{RUN8}"
seeds = [0]
set = ["control.n_orbits=100"]
[grid]
"control.noise_sigma_m" = {{start = 10.0, stop = 30.0, step = 10.0}}
"""
    wh = tmp_path / "wh"
    spec = campaign.load_spec(_spec(tmp_path, body))
    assert [dict(m.overrides)["control.noise_sigma_m"] for m in spec.members] == [10.0, 20.0, 30.0]
    first = campaign.run_campaign(spec, wh, workers=0)
    assert (first.ran, first.skipped) == (3, 0)
    before = _parts(wh)
    mtimes = {p.name: p.stat().st_mtime_ns for p in (wh / "campaign_results").glob("*.parquet")}
    again = campaign.run_campaign(campaign.load_spec(_spec(tmp_path, body)), wh, workers=0)
    assert (again.ran, again.skipped) == (0, 3)
    assert {p.name: p.stat().st_mtime_ns for p in (wh / "campaign_results").glob("*.parquet")} == mtimes
    # one value changed: only that member reruns (same member id, different parameter hash)
    changed = body.replace("stop = 30.0", "stop = 20.0").replace("[grid]", "[[point]]\n\"control.noise_sigma_m\" = 35.0\n[grid]")
    spec2 = campaign.load_spec(_spec(tmp_path, changed))
    out = campaign.run_campaign(spec2, wh, workers=0)
    assert (out.ran, out.skipped, out.stale_removed) == (1, 2, 0)
    after = _parts(wh)
    assert after["res-m00000.parquet"] == before["res-m00000.parquet"]
    assert after["res-m00002.parquet"] != before["res-m00002.parquet"]
    # a shorter spec removes the parts of members it no longer has
    short = campaign.load_spec(_spec(tmp_path, body.replace("stop = 30.0", "stop = 10.0")))
    out = campaign.run_campaign(short, wh, workers=0)
    assert (out.ran, out.skipped, out.stale_removed) == (0, 1, 2)
    assert list(_parts(wh)) == ["res-m00000.parquet"]
    # a corrupted part fails its checksum and is recomputed to the same bytes
    p = wh / "campaign_results" / "res-m00000.parquet"
    good = p.read_bytes()
    p.write_bytes(good[:-10] + b"0123456789")
    out = campaign.run_campaign(short, wh, workers=0)
    assert out.ran == 1 and p.read_bytes() == good
    # the page exists, is self-contained, and escapes text from the spec
    from products.html.render import check_html
    html = (wh / "reports" / "campaigns" / "res.html").read_text()
    assert check_html(html) == []


@pytest.mark.parametrize("body,needle", [
    ('[campaign]\nid = "a b"\n', "campaign.id"),
    ('[campaign]\nid = "x"\nmission = "nope.toml"\n', "not found"),
    ('[campaign]\nid = "x"\n[grid]\n"control.no_such_key" = [1.0]\n', "control.no_such_key"),
    ('[campaign]\nid = "x"\n[grid]\n"control.gain" = {start = 1.0, stop = 0.0, step = 0.1}\n', "stop >= start"),
    ('[campaign]\nid = "x"\n[grid]\n"control.gain" = {start = 0.0, stop = 1.0}\n', "exactly one of step, num"),
    ('[campaign]\nid = "x"\n[grid]\n"control.gain" = ["high"]\n', "control.gain: expected a number"),
    ('[campaign]\nid = "x"\n[random]\nn = 3\n"control.gain" = {beta = [1, 2]}\n', "uniform | normal"),
    ('[campaign]\nid = "x"\nseeds = [0]\nn_seeds = 2\n', "not both"),
    ('[campaign]\nid = "x"\nfidelity = "exact"\n', "pc | numerical"),
    ('[campaign]\nid = "x"\nset = ["control.gain=abc"]\n', "control.gain"),
    ('[campagne]\nid = "x"\n', "unknown section"),
    ('[campaign]\nid = "x"\n[[reference]]\nkey = "control.dlong_deg"\nvalue = 23.0\npoint = "nope"\n',
     "not the label of a [[point]]"),
    ('[campaign\n', "not valid TOML"),
])
def test_spec_errors_name_file_and_key(tmp_path, capsys, body, needle):
    path = _spec(tmp_path, body)
    with pytest.raises(campaign.SpecError) as ei:
        campaign.load_spec(path)
    assert str(path) in str(ei.value) and needle in str(ei.value)
    rc = cli_main(["campaign", "--spec", str(path), "--warehouse", str(tmp_path / "wh"), "--workers", "0"])
    err = capsys.readouterr().err.strip()
    assert rc == 1 and err.startswith("rgtops: error: ") and needle in err and "\n" not in err


def test_failed_member_is_recorded_not_raised(tmp_path):
    # a member whose flux history does not cover its start epoch fails with a one-line message
    spec = campaign.load_spec(_spec(tmp_path, f"""
[campaign]
id = "bad"
mission = "{RUN8}"
set = ["control.n_orbits=20"]
[[point]]
"control.start_epoch_utc" = "2150-01-01T00:00:00Z"
[[point]]
"control.noise_sigma_m" = 5.0
"""))
    out = campaign.run_campaign(spec, tmp_path / "wh", workers=0)
    rows = campaign.read_results(Warehouse(tmp_path / "wh"), "bad").to_pylist()
    assert out.failed == 1 and [r["status"] for r in rows] == ["failed", "ok"]
    assert "F10.7" in rows[0]["message"] and rows[0]["coverage_percent"] is None
    # failed members are retried on resume; ok ones are not
    again = campaign.run_campaign(spec, tmp_path / "wh", workers=0)
    assert (again.ran, again.skipped) == (1, 1)


@pytest.mark.slow
def test_tmla_dlong_sensitivity_table5(tmp_path):
    # examples/campaign_tmla_dlong.toml reduced to seed 0 and five DLONG values (full 3579-orbit cycles):
    # the nominal (run 8), offsets -/+0.0006 deg, and the Table 5 values of runs 11 and 12.
    spec = campaign.load_spec(ROOT / "examples" / "campaign_tmla_dlong.toml")
    assert len(spec.members) == (25 + 3) * 3
    keep = {23.0775680, 23.0775680 - 0.0006, 23.0775680 + 0.0006, 23.0766006, 23.0772455}
    spec.members = [m for m in spec.members if m.seed == 0 and not dict(m.overrides).get("control.flux_source")
                    and any(abs(dict(m.overrides)["control.dlong_deg"] - k) < 1e-9 for k in keep)]
    assert len(spec.members) == 5
    out = campaign.run_campaign(spec, tmp_path / "wh", workers=0)
    assert out.failed == 0
    rows = campaign.read_results(Warehouse(tmp_path / "wh"), "tmla-dlong").to_pylist()
    cov = {round(json.loads(r["params_json"])["control.dlong_deg"], 7): r["coverage_percent"] for r in rows}
    print("\nDLONG -> coverage %:", {k: round(v, 3) for k, v in sorted(cov.items())},
          "(Table 5: run 8 99.051, run 11 52.173, run 12 50.987)")
    # Table 5 row 8 (99.051 %): the nominal DLONG keeps the 5.6 km grid, coverage above 98.5 %
    assert cov[23.077568] > 98.5
    # rows 11 (52.173 %) and 12 (50.987 %): holding a DLONG off by 1e-3 / 3.2e-4 deg halves the coverage;
    # our flux history and noise draws are not the paper's (test_tmla_sim: run 11): measured 51.264 %
    # (0.91 points off) and 51.219 % (0.23 points off); limit 1.8 points = 2x the larger difference
    assert abs(cov[23.0766006] - 52.173) < 1.8
    assert abs(cov[23.0772455] - 50.987) < 1.8
    # the curve peaks at the nominal DLONG (a sensitivity curve, not a single point)
    assert cov[23.077568] > cov[round(23.0775680 - 0.0006, 7)] and cov[23.077568] > cov[round(23.0775680 + 0.0006, 7)]
    html = Path(out.page).read_text()
    assert "coverage vs control.dlong_deg" in html and "TMLA Table 5 run 12" in html


def test_keys_simulate_control_ignores_are_flagged(tmp_path):
    # control.band_m is not an input of the TMLA law: the spec loads, with a warning naming the key
    spec = campaign.load_spec(_spec(tmp_path, '[campaign]\nid = "w"\n[grid]\n"control.band_m" = [500.0, 1000.0]\n'
                                               '"control.gain" = [0.02, 0.03]\n'))
    assert spec.warnings == ["control.band_m is not read by simulate control: members will not differ by it"]
    assert spec.axes == ["control.band_m", "control.gain"] and len(spec.members) == 4


def test_resume_key_is_the_parsed_config_not_the_file_bytes(tmp_path):
    # a comment added to the base mission does not invalidate finished members; a changed value does
    m = tmp_path / "m.toml"
    m.write_text(RUN8.read_text())
    body = f'[campaign]\nid = "k"\nmission = "{m}"\nset = ["control.n_orbits=50"]\n'
    a = campaign.load_spec(_spec(tmp_path, body)).members[0]
    m.write_text("# a comment\n" + RUN8.read_text())
    assert campaign.load_spec(_spec(tmp_path, body)).members[0].params_sha256() == a.params_sha256()
    m.write_text(RUN8.read_text().replace("mass_kg = 230.0", "mass_kg = 231.0"))
    assert campaign.load_spec(_spec(tmp_path, body)).members[0].params_sha256() != a.params_sha256()


@pytest.mark.slow
def test_numerical_fidelity_member(tmp_path):
    # fidelity = "numerical" runs ops.propagator orbit to orbit (8x8, NRLMSISE-00, Sun/Moon): 8 orbits
    spec = campaign.load_spec(_spec(tmp_path, f"""
[campaign]
id = "num"
mission = "{RUN8}"
fidelity = "numerical"
set = ["control.n_orbits=8"]
"""))
    out = campaign.run_campaign(spec, tmp_path / "wh", workers=0)
    row = campaign.read_results(Warehouse(tmp_path / "wh"), "num").to_pylist()[0]
    assert out.failed == 0 and row["fidelity"] == "numerical" and row["n_orbits"] == 8
    # 8 orbits x 2 crossings of a 6 km swath: 96 km of the 40 075 km equator at most
    assert 0.0 < row["coverage_percent"] <= 16 * 6.0 / 40075.0 * 100 + 1e-9
    assert row["n_crossings"] == 16 and row["dv_total_mps"] >= 0.0


def test_example_specs_expand():
    # the documented examples load, with the member counts their headers state
    mc = campaign.load_spec(ROOT / "examples" / "campaign_montecarlo.toml")
    assert len(mc.members) == 2 * 20 * 5 and mc.warnings == []
    assert {m.seed for m in mc.members} == set(range(100, 105))
    dl = campaign.load_spec(ROOT / "examples" / "campaign_tmla_dlong.toml")
    grid = sorted({dict(m.overrides)["control.dlong_deg"] for m in dl.members if not m.label})
    assert len(grid) == 25 and grid[0] == pytest.approx(23.0763680, abs=1e-10)
    assert grid[12] == 23.077568 and grid[-1] == pytest.approx(23.0787680, abs=1e-10)
