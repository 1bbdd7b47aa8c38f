"""pipeline/api.py, the engineer's desk (issue 18): DataFrames with units from a read-only connection, a
table or date range, the batch through the runner, and products parsed back; and a warehouse that moves.

Truth here is independent of the code under test: partition files read with pyarrow directly, the roll
polynomials evaluated with numpy's own Chebyshev series (not ops.polyfit), quaternion angles with scipy.
"""
from __future__ import annotations

import datetime as dt
import hashlib
import shutil
from pathlib import Path

import duckdb
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from scipy.spatial.transform import Rotation

from pipeline import api
from pipeline.warehouse import Warehouse
from conftest import writable_copy
from schemas import base as schemas

ARCSEC_PER_RAD = 180.0 * 3600.0 / np.pi


def _tree(root: Path) -> dict:
    """{relative path: sha256} of every file under ``root`` (what a write would change)."""
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


# ---------------------------------------------------------------------------------- moving warehouse
def _runs_rows(date: str, n: int) -> pa.Table:
    t0 = dt.datetime(2025, 1, 1, tzinfo=dt.timezone.utc)
    rows = [dict(run_id=f"r{k}", stage="nodes", date=date, satellite="L99", status="ok", reason="first run",
                 message="", warnings_json="[]", inputs_json="[]", inputs_sha256="x", config_sha256="y",
                 outputs_json="[]", rows=k, started_utc=t0, ended_utc=t0, duration_s=0.5 * k) for k in range(n)]
    return pa.Table.from_pylist(rows, schema=schemas.get("runs").schema)


def test_moved_warehouse_answers_plain_duckdb(tmp_path, monkeypatch):
    """Copy a warehouse, delete the original, open the copy's catalog with plain DuckDB: from inside the
    folder it answers as is; from anywhere else after the one-line re-attach ``SET file_search_path``.
    (Before issue 18 the views named the original's absolute paths: "No files found".)"""
    a = Warehouse(tmp_path / "original")
    a.write("runs", _runs_rows("2025-01-01", 3), date="2025-01-01", part="stage-nodes")
    a.write("runs", _runs_rows("2025-01-02", 2), date="2025-01-02", part="stage-nodes")
    b = tmp_path / "elsewhere" / "moved"
    shutil.copytree(a.root, b)
    shutil.rmtree(a.root)
    monkeypatch.chdir(tmp_path)
    con = duckdb.connect(str(b / "catalog.duckdb"), read_only=True)
    with pytest.raises(duckdb.IOException):           # relative paths: not found from another folder ...
        con.execute("SELECT count(*) FROM runs").fetchall()
    con.execute(f"SET file_search_path='{b}'")        # ... until re-attached in one line
    assert con.execute("SELECT date, count(*), sum(duration_s) FROM runs GROUP BY date ORDER BY date").fetchall() \
        == [(dt.date(2025, 1, 1), 3, 1.5), (dt.date(2025, 1, 2), 2, 0.5)]
    con.close()
    monkeypatch.chdir(b)                              # `cd DIR && duckdb catalog.duckdb`
    con = duckdb.connect("catalog.duckdb", read_only=True)
    assert con.execute("SELECT count(*) FROM runs").fetchall() == [(5,)]
    con.close()
    monkeypatch.chdir(tmp_path)
    assert api.connect(b).sql("SELECT count(*) AS n FROM runs").df()["n"].tolist() == [5]
    from pipeline.sql import run_readonly_query

    assert run_readonly_query(str(b), "SELECT count(*) AS n FROM runs").column("n").to_pylist() == [5]


def test_catalog_with_absolute_paths_is_rebuilt(tmp_path):
    """A catalog written before the views were relative (absolute paths of its old folder) is rebuilt
    relative when the warehouse is opened through the project (``rgtops sql``, ``api.connect``)."""
    wh = Warehouse(tmp_path / "wh")
    p = wh.write("runs", _runs_rows("2025-01-01", 2), date="2025-01-01", part="stage-nodes")
    (wh.root / "catalog.duckdb").unlink()
    con = duckdb.connect(str(wh.root / "catalog.duckdb"))
    con.execute(f"CREATE VIEW runs AS SELECT * FROM read_parquet(['{p}'], hive_partitioning=true)")
    con.close()
    assert api.connect(wh.root).sql("SELECT count(*) AS n FROM runs").df()["n"].tolist() == [2]
    con = duckdb.connect(str(wh.root / "catalog.duckdb"), read_only=True)
    sql = con.execute("SELECT sql FROM duckdb_views() WHERE view_name = 'runs'").fetchall()[0][0]
    con.close()
    assert str(wh.root) not in sql and "'runs/date=*/[!.]*.parquet'" in sql      # relative (Warehouse.refresh_catalog)


def test_a_folder_that_is_not_a_warehouse_is_refused_and_left_alone(tmp_path):
    """``connect`` and ``table`` on an empty folder (a typo in a notebook) refuse it as ``rgtops sql``
    does, with the reason, and write nothing into it (before: a new catalog there, and 'no rows')."""
    folder = tmp_path / "not_a_warehouse"
    folder.mkdir()
    for call in (lambda: api.connect(folder), lambda: api.table(folder, "runs")):
        with pytest.raises(FileNotFoundError, match="is not an rgtops warehouse"):
            call()
    assert list(folder.iterdir()) == []
    with pytest.raises(FileNotFoundError, match="does not exist"):
        api.connect(tmp_path / "nowhere")


def test_connect_is_read_only(tmp_path):
    """No statement through the desk connection writes the catalog or any file, and nothing outside the
    warehouse is read: each is refused before it runs (the rules of ``rgtops sql``)."""
    wh = Warehouse(tmp_path / "wh")
    wh.write("runs", _runs_rows("2025-01-01", 2), date="2025-01-01", part="stage-nodes")
    outside = tmp_path / "outside.csv"
    outside.write_text("a\n1\n")
    before = _tree(wh.root)
    con = api.connect(wh.root)
    for q in (f"COPY (SELECT 1) TO '{wh.root}/x.csv'", "CREATE TABLE z AS SELECT 1", "DROP VIEW runs",
              "INSERT INTO runs SELECT * FROM runs", f"ATTACH '{wh.root}/z.duckdb' AS z", "SET enable_external_access=true",
              "SELECT 1; SELECT 2", f"SELECT * FROM read_csv('{outside}')", "SELECT * FROM read_csv('runs/../../outside.csv')",
              "INSTALL httpfs", "PRAGMA version"):
        with pytest.raises((ValueError, duckdb.Error)):
            con.sql(q).fetchall()
    assert con.execute("SELECT count(*) FROM runs WHERE status = ?", ["ok"]).fetchall() == [(2,)]
    con.close()
    assert _tree(wh.root) == before


def test_connect_refuses_a_corrupt_partition(tmp_path):
    """A partition whose bytes no longer match its recorded checksum is not served (as ``rgtops sql``)."""
    from pipeline.sql import CorruptTableError

    wh = Warehouse(tmp_path / "wh")
    p = wh.write("runs", _runs_rows("2025-01-01", 2), date="2025-01-01", part="stage-nodes")
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0xFF
    p.write_bytes(bytes(data))
    with pytest.raises(CorruptTableError, match="runs"):
        api.connect(wh.root).sql("SELECT * FROM runs").df()


# ---------------------------------------------------------------------------------- on a demo day
@pytest.mark.slow
def test_query_and_table_dataframes(demo_run):
    """A query's DataFrame equals the partition files read with pyarrow; ``table`` keeps the schema's
    units, frames and time scales and reads only the requested days."""
    root, cfg, dates = demo_run
    con = api.connect(root)
    df = con.sql("SELECT date, count(*) AS n, min(error_m) AS lo_m, max(error_m) AS hi_m FROM ground_track_error "
                 "GROUP BY date ORDER BY date").df()
    assert isinstance(df, pd.DataFrame) and df["date"].dt.strftime("%Y-%m-%d").tolist() == dates
    for d, row in zip(dates, df.itertuples()):
        ref = pa.concat_tables([pq.read_table(f) for f in sorted((root / "ground_track_error" / f"date={d}").glob("*.parquet"))])
        err = ref.column("error_m").to_numpy()
        assert row.n == ref.num_rows and row.lo_m == err.min() and row.hi_m == err.max()
        assert -1000.0 <= row.lo_m <= row.hi_m <= 1000.0          # the control band, [control] band_m
    con.close()

    rp = api.table(root, "roll_polynomials", start=dates[-1], end=dates[-1])
    assert len(rp) == 20                                          # 20 segments of 72 min (fixed scheme)
    assert rp.attrs["units"]["max_error_arcsec"] == "arcsec" and rp.attrs["units"]["duration_s"] == "s"
    assert rp.attrs["time_scales"]["start_tt_s"] == "TT" and rp.attrs["table"] == "roll_polynomials"
    eph = api.table(root, "ephemeris", start=dates[0], end=dates[0], columns=["epoch_tt_s", "x_m", "x_itrf_m"])
    assert eph.attrs["units"] == {"epoch_tt_s": "s", "x_m": "m", "x_itrf_m": "m"}
    assert eph.attrs["frames"] == {"x_m": "GCRF", "x_itrf_m": "ITRF"}
    assert np.abs(eph["x_m"]).max() < 7.2e6                      # a LEO: |x| below its orbit radius
    assert api.table(root, "roll_polynomials", start="2000-01-01", end="2000-01-02").empty
    runs = api.table(root, "runs", start=dates[0], end=dates[0])
    assert set(runs["date"].astype(str)) == {dates[0]} and set(runs["stage"]) >= {"nodes", "report"}


@pytest.mark.slow
def test_readme_api_example_prints_what_the_demo_gives(demo_run):
    """A documentation check, not an accuracy check: the README's Python-API example (section "The
    Python API") shows the demo's output — 15 nodes on each of 2025-10-01 / 02 with their error range, and
    the roll set's largest fit error 0.412 arcsec on the second day. The demo is seeded and deterministic,
    so the README's printed digits must be what the same queries return (to the last printed digit:
    1e-6 m, 0.0005 arcsec); the error values' accuracy is asserted elsewhere (nodes vs Orekit,
    test_propagator_orekit; the roll vs a ray intersection, test_roll)."""
    root, cfg, dates = demo_run
    assert dates[:2] == ["2025-10-01", "2025-10-02"]
    con = api.connect(root)
    gte = con.sql("""SELECT date, count(*) AS nodes, min(error_m) AS min_m, max(error_m) AS max_m
                     FROM ground_track_error GROUP BY date ORDER BY date""").df()
    con.close()
    print("\n" + gte.head(2).to_string())
    assert gte["nodes"].tolist()[:2] == [15, 15]
    np.testing.assert_allclose(gte[["min_m", "max_m"]].to_numpy()[:2],
                               [[-504.825981, -416.237111], [-500.541857, -319.082561]], atol=1e-6)
    roll = api.table(root, "roll_polynomials", start="2025-10-02", end="2025-10-02")
    print(f"roll_polynomials max_error_arcsec on 2025-10-02: {roll['max_error_arcsec'].max():.4f}")
    assert abs(roll["max_error_arcsec"].max() - 0.412) < 0.0005


@pytest.mark.slow
def test_products_load_back(demo_run):
    """Products parsed back by the project's parsers, as DataFrames, against independent arithmetic:
    the roll load's Chebyshev coefficients evaluated with numpy reproduce the 1 Hz truth within the
    tolerance (measured 0.315 arcsec on the demo's third day, limit 2x; GLAS requirement 5 arcsec); the quaternion load's
    records and the AEM's quaternions are the stored attitude (scipy angle, measured 0.0 arcsec: both
    formats carry 16-17 significant digits); the OEM's states are the predicted ephemeris to 1 µm."""
    from products.ccsds.oem import write_oem

    root, cfg, dates = demo_run
    d = dates[-1]
    folder = root / "products" / d
    roll = api.load_product(folder / f"roll_{d}.load")
    assert len(roll) == 20 and roll.attrs["header"]["load_type"] == "ROLL_POLYNOMIAL_SET"
    assert roll.attrs["units"]["c0_arcsec"] == "arcsec"
    truth = api.table(root, "roll_profile", start=d, end=d)
    t = truth["epoch_tt_s"].to_numpy()
    y = truth["roll_arcsec"].to_numpy()
    k = np.clip(np.searchsorted(roll["start_tt_s"].to_numpy(), t, side="right") - 1, 0, len(roll) - 1)
    seg = roll.iloc[k]
    tau = 2.0 * (t - seg["start_tt_s"].to_numpy()) / seg["duration_s"].to_numpy() - 1.0
    coef = seg[[c for c in roll.columns if c.startswith("c") and c.endswith("_arcsec")]].to_numpy()
    assert set(roll["basis"]) == {"CHEBYSHEV"}
    fit = np.array([np.polynomial.chebyshev.chebval(x, c) for x, c in zip(tau, coef)])
    dev = np.abs(fit - y)
    print(f"\nroll load vs 1 Hz truth: max {dev.max():.3f} arcsec over {dev.size} s")
    assert dev.size == 86400 and dev.max() < 0.63

    att = api.table(root, "attitude_quaternions", start=d, end=d).sort_values("epoch_tt_s")
    q_truth = att[["q_x", "q_y", "q_z", "q_w"]].to_numpy()
    for name, kind in ((f"quaternions_{cfg['mission']['satellite']}_{d}.load", "quaternion_load"),
                       (f"attitude_{cfg['mission']['satellite']}_{d}.aem", "aem")):
        q = api.load_product(folder / name)
        assert q.attrs["product"] == kind
        idx = np.searchsorted(att["epoch_tt_s"].to_numpy(), q["epoch_tt_s"].to_numpy())
        assert np.allclose(att["epoch_tt_s"].to_numpy()[idx], q["epoch_tt_s"].to_numpy(), atol=1e-6)
        rel = Rotation.from_quat(q[["q_x", "q_y", "q_z", "q_w"]].to_numpy()).inv() * Rotation.from_quat(q_truth[idx])
        ang = rel.magnitude() * ARCSEC_PER_RAD
        print(f"{kind}: {len(q)} records, max angle to the stored attitude {ang.max():.2e} arcsec")
        assert ang.max() < 1e-6                                  # measured 0: the text carries every bit
    pred = api.table(root, "predicted_ephemeris", start=d, end=d).sort_values("epoch_tt_s").iloc[:600:60]
    oem = root.parent / f"check_{d}.oem"
    write_oem(oem, "DEMO", cfg["mission"]["satellite"], "GCRF", pred["epoch_tt_s"].to_numpy(),
              pred[["x_m", "y_m", "z_m"]].to_numpy(), pred[["vx_mps", "vy_mps", "vz_mps"]].to_numpy(),
              creation_date="2025-01-01T00:00:00")
    back = api.load_product(oem)
    assert back.attrs["units"]["x_m"] == "m" and back.attrs["frames"]["x_m"] == "GCRF"
    assert np.abs(back[["x_m", "y_m", "z_m"]].to_numpy() - pred[["x_m", "y_m", "z_m"]].to_numpy()).max() < 1e-6
    oem.unlink()
    with pytest.raises(ValueError, match="load_product reads"):
        api.load_product(root / "reports" / d / "summary.html")


@pytest.mark.slow
def test_run_stage_is_rgtops_run(demo_run, tmp_path):
    """``run_stage`` goes through the runner: a forced stage is re-run and recorded in ``runs`` with the
    runner's reason; unforced and unchanged it is skipped (the fingerprint); an unknown stage is refused."""
    root, cfg, dates = demo_run
    wh = writable_copy(root, tmp_path / "wh")
    out = api.run_stage(wh, "coverage", dates[-1], cfg, force=True)
    assert out[["stage", "status", "reason"]].values.tolist() == [["coverage", "ok", "forced (--force)"]]
    runs = api.table(wh, "runs", start=dates[-1], end=dates[-1])
    assert runs[runs["stage"] == "coverage"]["reason"].iloc[-1] == "forced (--force)"
    again = api.run_stage(wh, "coverage", dates[-1], cfg)
    assert again["status"].tolist() == ["skipped"]
    day = api.run_day(wh, dates[-1], cfg)
    from pipeline import runner

    assert len(day) == len(runner.STAGES) and set(day["status"]) <= {"ok", "skipped"}
    with pytest.raises(ValueError, match="unknown stage"):
        api.run_stage(wh, "roll", dates[-1], cfg)
