"""The ingest service on the real files: every ephemeris file accepted or refused for its stated reason,
re-ingest no-op, all-or-nothing with quarantine, most-recent-wins reads, and ``rgtops sql`` answers."""
from __future__ import annotations

import hashlib
import io
import json
import shutil
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.ingest.base import IngestOptions
from pipeline.ingest.service import ingest_files, load_ephemeris, read_ephemeris_file

# file → (status, format, rows (SOURCES.md), reason fragment)   — without --satellite
EXPECTED = {
    "sp3/ssas3a20.b18358.e19003.DG_.sp3": ("accepted", "sp3", 13109, None),
    "sp3/ssasp501.b10170.e10181.D__.sp3": ("accepted", "sp3", 14429, None),
    "sp3/grgja203.b08243.e08247.D_S.sp3": ("accepted", "sp3", 5406, None),
    "sp3/SW_OPER_SP3ACOM_2_L47_2022001_3h.sp3": ("accepted", "sp3", 181, None),
    "sp3/COD0MGXFIN_20181260000_01D_05M_ORB.SP3": ("rejected", "sp3", 0, "81 satellites"),
    "sp3/esa11802.eph": ("rejected", "sp3", 0, "26 satellites"),
    "sp3/example-d-1.sp3": ("rejected", "sp3", 0, "140 satellites"),
    "oem/ISS.OEM_J2K_EPH_2025-057.xml": ("accepted", "oem_xml", 5413, None),
    "oem/ISS.resampled.truncated.txt": ("accepted", "oem_kvn", 25, None),
    "oem/LEO_10s.oem": ("accepted", "oem_kvn", 361, None),
    "oem/OEMExample1.txt": ("rejected", "oem", 0, "MARS BARYCENTER"),
    "oem/OEMExample3.xml": ("rejected", "oem", 0, "MARS BARYCENTER"),
    "cpf/jason3_cpf_180613_16401.cne": ("accepted", "cpf", 1801, None),
    "leo_gps_pod/GRCB2080.10D": ("rejected", "rinex_obs", 0, "not an ephemeris"),
    "leo_gps_pod/grca_truth.csv": ("rejected", "csv_ephem", 0, "--satellite"),
    "leo_gps_pod/grcb_truth.csv": ("rejected", "csv_ephem", 0, "--satellite"),
}


def _tree_bytes(root: Path, skip=("ingest_log", "quarantine", "catalog.duckdb", ".write.lock")) -> dict:
    out = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root)
        if p.is_file() and rel.parts[0] not in skip:
            out[str(rel)] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


@pytest.mark.slow
def test_every_ephemeris_file_has_a_stated_outcome(data_dir, warehouse):
    eph = data_dir / "ephemeris"
    staged = sorted(str(p.relative_to(eph)) for p in eph.rglob("*") if p.is_file())
    assert staged == sorted(EXPECTED), "a staged file has no expected outcome in this test"
    outs = ingest_files(warehouse, [eph / k for k in staged])
    for k, o in zip(staged, outs):
        status, fmt, rows, reason = EXPECTED[k]
        assert (o.status, o.format, o.rows) == (status, fmt, rows), (k, o.reason)
        if reason:
            assert reason in o.reason and o.quarantine_path and Path(o.quarantine_path).exists()
            assert Path(o.quarantine_path + ".reason.txt").read_text().strip() == o.reason
    # the refused ones go in when told which object to take
    more = ingest_files(warehouse, [eph / "sp3/esa11802.eph", eph / "sp3/COD0MGXFIN_20181260000_01D_05M_ORB.SP3"],
                        IngestOptions(satellite="G05"))
    assert [o.rows for o in more] == [96, 289]
    g = ingest_files(warehouse, [eph / "leo_gps_pod/grca_truth.csv"], IngestOptions(satellite="GRACE-A"))
    assert g[0].status == "accepted" and g[0].rows == 8641
    log = warehouse.read("ingest_log")
    assert log.num_rows == len(staged) + 3
    acc = [json.loads(w) for w, s in zip(log.column("warnings").to_pylist(), log.column("status").to_pylist())
           if s == "accepted"]
    assert any(any("m/s, not dm/s" in x for x in w) for w in acc)  # Jason-2's decision is recorded
    # the daily page's "last 20" read from the end of the log: the same rows as the whole log's tail
    from pipeline.ingest.service import ingest_log_tail

    for n in (1, 3, 20, log.num_rows, log.num_rows + 4):
        assert ingest_log_tail(warehouse, n).equals(log.slice(max(0, log.num_rows - n))), n


def test_reingest_is_noop_and_sql_answers(data_dir, warehouse):
    f = data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"
    assert ingest_files(warehouse, [f])[0].status == "accepted"
    before = _tree_bytes(warehouse.root)
    o = ingest_files(warehouse, [f])[0]
    assert o.status == "duplicate" and o.rows == 0
    assert _tree_bytes(warehouse.root) == before
    out = io.StringIO()
    with redirect_stdout(out):
        rc = main(["sql", "--warehouse", str(warehouse.root), "--format", "json",
                   "SELECT object_id, CAST(epoch_utc AS DATE) AS day, count(*) AS epochs FROM ephemeris "
                   "GROUP BY ALL ORDER BY day"])
    assert rc == 0
    rows = json.loads(out.getvalue())
    # 60 s epochs at hh:mm:23 UTC: a full UTC day has 1440; the first day starts 21:55:23 (125 epochs)
    assert rows[0] == {"object_id": "L74", "day": "2018-12-24", "epochs": 125}
    assert rows[1]["epochs"] == 1440 and sum(r["epochs"] for r in rows) == 13109


@pytest.mark.slow
def test_corrupt_file_mid_ingest_changes_nothing_but_log(data_dir, tmp_path):
    """A corrupted file between two good ones: the warehouse equals, byte for byte, the one where only the
    good files were given (ingest_log and quarantine aside); the command exits 1; the others go in."""
    sp = data_dir / "ephemeris/sp3"
    good1, good2 = sp / "SW_OPER_SP3ACOM_2_L47_2022001_3h.sp3", sp / "grgja203.b08243.e08247.D_S.sp3"
    d = (sp / "ssas3a20.b18358.e19003.DG_.sp3").read_bytes()
    k = d.index(b"PL74", len(d) * 3 // 4)           # late in the file: the parser has done most of the work
    bad = tmp_path / "ssas3a20_corrupt.sp3"
    bad.write_bytes(d[:k + 10] + b"#" + d[k + 11:])
    base = sp / "ssasp501.b10170.e10181.D__.sp3"   # already stored before the command
    wa, wb = tmp_path / "a", tmp_path / "b"
    for w in (wa, wb):
        assert main(["ingest", "--warehouse", str(w), str(base)]) == 0
    before = _tree_bytes(wa)
    rc = main(["ingest", "--warehouse", str(wa), str(good1), str(bad), str(good2)])
    assert rc == 1
    assert main(["ingest", "--warehouse", str(wb), str(good1), str(good2)]) == 0
    after = _tree_bytes(wa)
    assert after == _tree_bytes(wb)
    # nothing stored before changed: every earlier file is byte-identical, its checksum entry kept
    records = ("_checksums.json", "_schemas.json")      # the per-table records gain the new partitions
    assert {k: v for k, v in after.items() if k in before and not k.endswith(records)} == \
        {k: v for k, v in before.items() if not k.endswith(records)}
    old = json.loads((wb / "ephemeris/_checksums.json").read_text())
    sums_before = {k: v for k, v in old.items() if "date=2010" in k}
    now = json.loads((wa / "ephemeris/_checksums.json").read_text())
    assert sums_before and all(now[k] == v for k, v in sums_before.items())
    q = sorted(p.name for p in (wa / "quarantine").iterdir())
    assert len(q) == 2 and q[0].endswith("ssas3a20_corrupt.sp3")
    from pipeline.warehouse import Warehouse
    log = Warehouse(wa).read("ingest_log")
    rej = [i for i, s in enumerate(log.column("status").to_pylist()) if s == "rejected"]
    assert len(rej) == 1
    line = d[:k].count(b"\n") + 1
    assert log.column("line")[rej[0]].as_py() == line
    assert f"ssas3a20_corrupt.sp3:{line}:" in log.column("reason")[rej[0]].as_py()


def test_failed_write_is_rolled_back(data_dir, warehouse, monkeypatch):
    """A write error after some partitions were written removes them again: all or nothing."""
    f = data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"
    real = type(warehouse).write
    calls = {"n": 0}

    def flaky(self, table, data, date=None, part="data", refresh=True):
        if table == "ephemeris":
            calls["n"] += 1
            if calls["n"] == 4:
                raise OSError(28, "No space left on device")
        return real(self, table, data, date=date, part=part, refresh=refresh)

    monkeypatch.setattr(type(warehouse), "write", flaky)
    o = ingest_files(warehouse, [f])[0]
    assert o.status == "rejected" and "No space left" in o.reason
    assert warehouse.files("ephemeris") == []
    monkeypatch.setattr(type(warehouse), "write", real)
    assert ingest_files(warehouse, [f])[0].status == "accepted"  # a rejected sha may be retried


def test_unrecognised_and_mislabelled(tmp_path, warehouse, data_dir):
    junk = tmp_path / "orbit.sp3"
    junk.write_text("this is not an orbit file\n")
    oem_named_sp3 = tmp_path / "really_an_oem.sp3"
    shutil.copy(data_dir / "ephemeris/oem/LEO_10s.oem", oem_named_sp3)
    outs = ingest_files(warehouse, [junk, oem_named_sp3])
    assert outs[0].status == "rejected" and "not recognised" in outs[0].reason
    assert outs[1].status == "accepted" and outs[1].format == "oem_kvn"  # content, not name


def test_most_recent_file_wins(data_dir, warehouse, tmp_path):
    f = data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3"
    ingest_files(warehouse, [f])
    full = load_ephemeris(warehouse, "L74")
    assert len(full) == 13109 and np.all(np.diff(full.t_tt_s) > 0)
    # a later file with the same 5 epochs, positions moved 1 m in x (ITRF)
    lines = ["# frame: ITRF", "# object_id: L74", "epoch_utc,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps"]
    from products.ccsds.oem import format_epochs
    ep = format_epochs(full.t_tt_s[100:105], "UTC", z=True)
    for k in range(5):
        r, v = full.r_itrf_m[100 + k], full.v_itrf_mps[100 + k]
        lines.append(",".join([ep[k]] + [repr(float(x)) for x in (r[0] + 1.0, r[1], r[2], *v)]))
    p = tmp_path / "patch.csv"
    p.write_text("\n".join(lines) + "\n")
    assert ingest_files(warehouse, [p])[0].status == "accepted"
    new = load_ephemeris(warehouse, "L74")
    assert len(new) == 13109
    dx = new.r_itrf_m[:, 0] - full.r_itrf_m[:, 0]
    assert np.allclose(dx[100:105], 1.0, atol=1e-6) and np.abs(np.delete(dx, range(100, 105))).max() == 0
    sub = load_ephemeris(warehouse, "L74", full.t_tt_s[10], full.t_tt_s[19])
    assert len(sub) == 10
    with pytest.raises(ValueError, match="no ephemeris"):
        load_ephemeris(warehouse, "L99")


def test_read_ephemeris_file(data_dir):
    e = read_ephemeris_file(data_dir / "ephemeris/oem/LEO_10s.oem")
    assert len(e) == 361 and e.object_id == "0000-000A"
    e = read_ephemeris_file(data_dir / "ephemeris/sp3/esa11802.eph", satellite="G05")
    assert len(e) == 96


def test_mutated_files_fail_only_with_ingest_error(data_dir):
    """Random byte edits, deletions and truncations of real files (fixed seed): each parser either parses
    the result or raises IngestError (file + line + reason) — never another exception."""
    import random

    from pipeline.ingest import cpf, csv_ephem, oem, sp3
    from pipeline.ingest.base import IngestError, SourceFile

    e = data_dir / "ephemeris"
    cases = [(sp3, e / "sp3/example-d-1.sp3", {"satellite": "G01"}),
             (sp3, e / "sp3/SW_OPER_SP3ACOM_2_L47_2022001_3h.sp3", {}),
             (oem, e / "oem/ISS.resampled.truncated.txt", {}), (oem, e / "oem/OEMExample3.xml", {}),
             (oem, e / "oem/OEMExample1.txt", {}), (cpf, e / "cpf/jason3_cpf_180613_16401.cne", {}),
             (csv_ephem, e / "leo_gps_pod/grca_truth.csv", {"satellite": "A"})]
    rng = random.Random(20261212)
    refused = 0
    for mod, f, opt in cases:
        d0 = f.read_bytes().replace(b"MARS BARYCENTER", b"EARTH")
        if len(d0) > 40000:
            d0 = d0[:20000] + d0[-2000:]
        for _ in range(60):
            d = bytearray(d0)
            for _ in range(rng.randint(1, 4)):
                i, op = rng.randrange(len(d)), rng.random()
                if op < 0.4:
                    d[i] = rng.choice(b"0123456789 -.+eE\nXZ:/*T,#<>")
                elif op < 0.6:
                    del d[i:i + rng.randint(1, 50)]
                elif op < 0.8:
                    d = d[:i]
                else:
                    d[i:i] = bytes(rng.choice(b"0123456789 -.\n") for _ in range(rng.randint(1, 8)))
            try:
                mod.parse(bytes(d), SourceFile(f.name, str(f), "x"), IngestOptions(**opt))
            except IngestError as exc:
                refused += 1
                assert exc.file == f.name and exc.reason
    assert refused > 100  # the mutations do break files (the test exercises the error paths)


def test_cli_lines_and_exit_status(data_dir, tmp_path, capsys):
    """One line per file: status, format, rows, name, reason; exit 1 when any file is rejected, else 0."""
    e = data_dir / "ephemeris"
    wh = str(tmp_path / "wh")
    rc = main(["ingest", "--warehouse", wh, str(e / "oem/LEO_10s.oem"), str(e / "leo_gps_pod/GRCB2080.10D")])
    lines = capsys.readouterr().out.splitlines()
    assert rc == 1 and len(lines) == 2
    assert lines[0].split()[:4] == ["accepted", "oem_kvn", "361", "LEO_10s.oem"]
    assert lines[1].split()[:4] == ["rejected", "rinex_obs", "0", "GRCB2080.10D"]
    assert "GRCB2080.10D:1: " in lines[1] and "not an ephemeris" in lines[1]
    rc = main(["ingest", "--warehouse", wh, "--format", "json", str(e / "oem/LEO_10s.oem")])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out[0]["status"] == "duplicate" and out[0]["rows"] == 0
