"""``rgtops nodes``: the DESIGN.md column contract on the real Sentinel-3A SP3, from a file and from the
warehouse, and one-line errors."""
from __future__ import annotations

import csv
import io

import numpy as np

from pipeline.cli import main

S3A = "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"


def _run(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_nodes_csv_from_file_and_warehouse(capsys, data_dir, warehouse):
    rc, out, _ = _run(capsys, ["nodes", "--ephemeris", str(data_dir / S3A), "--format", "csv"])
    assert rc == 0
    lines = out.splitlines()
    assert lines[0].startswith("epoch_utc,direction,lon_deg,alt_m")      # the contract, in order
    rows = list(csv.DictReader(io.StringIO(out)))
    assert len(rows) == 259                                               # 9.1 days, 14.28 rev/day
    assert {r["direction"] for r in rows} == {"ascending", "descending"}
    assert all(r["epoch_utc"].endswith("Z") for r in rows)
    lon = np.array([float(r["lon_deg"]) for r in rows])
    alt = np.array([float(r["alt_m"]) for r in rows])
    assert lon.min() >= -180 and lon.max() < 180
    # Sentinel-3A flies at ~805 km over the equator (measured 805.4-805.8 km)
    assert np.all(np.abs(alt - 805.6e3) < 2e3)
    from pipeline.ingest.service import ingest_files

    ingest_files(warehouse, [data_dir / S3A])
    rc, out2, _ = _run(capsys, ["nodes", "--warehouse", str(warehouse.root), "--satellite", "L74",
                                "--format", "csv"])
    assert rc == 0 and out2 == out          # same states, same crossings, byte for byte


def test_nodes_errors_are_short_messages(capsys, tmp_path):
    rc, _, err = _run(capsys, ["nodes", "--format", "csv"])
    assert rc == 1 and err.count("\n") == 1 and "--satellite" in err
    bad = tmp_path / "bad.sp3"
    bad.write_text("not an sp3 file\n")
    rc, _, err = _run(capsys, ["nodes", "--ephemeris", str(bad), "--format", "csv"])
    # the IngestError names the file and what was expected; no traceback
    assert rc == 1 and err.startswith("rgtops: error: bad.sp3") and "expected" in err and "Traceback" not in err
    rc, _, err = _run(capsys, ["nodes", "--warehouse", str(tmp_path / "wh"), "--satellite", "L00",
                               "--format", "csv"])
    assert rc == 1 and err.startswith("rgtops: error:")
