"""Hostile content: inputs written to attack the reader, not merely broken ones.

- XML readers (CCSDS OEM XML, RGT KML) refuse external entities, external DTDs and entity-expansion
  bombs (defusedxml), at the DTD and without reading the referenced file;
- a KML track of 10^6 vertices is parsed in memory linear in its size (a child process, measured; its
  time is printed, not asserted), and
  more than ``MAX_COORDINATES`` is refused with a limit message;
- no ``eval``/``exec``/``pickle``/``marshal``/``shelve``/YAML object loading in the project's code (a token
  scan, so strings and comments do not count);
- names taken from inputs never become paths outside the warehouse: partition names, quarantine names,
  spacecraft ids used in product names, and names in a tampered release manifest;
- every HTML field is autoescaped: a ``<script>`` in an OEM OBJECT_NAME/OBJECT_ID, in a comment line and in
  a file name reaches the daily page only as text;
- ``rgtops sql`` is read-only: DDL/DML, ``COPY ... TO``, ``ATTACH``, ``INSTALL``, ``LOAD``, ``PRAGMA``,
  ``SET``, several statements and reading files outside the warehouse are refused.
"""
from __future__ import annotations

import io
import json
import re
import subprocess
import sys
import time
import tokenize
from pathlib import Path

import numpy as np
import pytest

from fuzz.targets import kml_slice
from pipeline.ingest.base import IngestError, IngestOptions, SourceFile

ROOT = Path(__file__).resolve().parents[1]


def _src(name):
    return SourceFile(name, name, "0" * 64)


# ----------------------------------------------------------------------------------------------- XML
XXE_FILE = '<!DOCTYPE {root} [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>\n'
XXE_DTD = '<!DOCTYPE {root} SYSTEM "http://evil.example/x.dtd">\n'
BOMB = ('<!DOCTYPE {root} [\n <!ENTITY a "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa">\n'
        + "".join(f' <!ENTITY {chr(98 + k)} "{("&" + chr(97 + k) + ";") * 10}">\n' for k in range(9))
        + ']>\n')
QUADRATIC = '<!DOCTYPE {root} [<!ENTITY big "' + "x" * 50_000 + '">]>\n'


def _oem_xml(data_dir) -> bytes:
    return (data_dir / "ephemeris/oem/OEMExample3.xml").read_bytes().replace(b"MARS BARYCENTER", b"EARTH")


def _kml(data_dir) -> bytes:
    return kml_slice((data_dir / "reftrack/IS2_RGT_0001_cycle33_12-Sep-2026.kml").read_bytes())


def _inject(doc: bytes, root: str, decl: str, use: str, where: bytes) -> bytes:
    """Put ``decl`` after the XML declaration and the entity reference ``use`` in place of ``where``."""
    i = doc.index(b"?>") + 2 if doc.lstrip().startswith(b"<?xml") else 0
    doc = doc[:i] + b"\n" + decl.format(root=root).encode() + doc[i:]
    return doc.replace(where, use.encode(), 1) if use else doc


ATTACKS = [("external entity", XXE_FILE, "&xxe;"), ("external DTD", XXE_DTD, ""),
           ("billion laughs", BOMB, "&j;"), ("quadratic blowup", QUADRATIC, "&big;" * 200)]


@pytest.mark.parametrize("name, decl, use", ATTACKS, ids=[a[0] for a in ATTACKS])
@pytest.mark.parametrize("reader", ["oem_xml", "kml"])
def test_xml_readers_refuse_entities_and_dtds(data_dir, reader, name, decl, use):
    from pipeline.ingest import kml_rgt, oem

    if reader == "oem_xml":
        doc = _inject(_oem_xml(data_dir), "ndm" if b"<ndm" in _oem_xml(data_dir) else "oem", decl, use,
                      b"EARTH")
        mod, fname = oem, "hostile.xml"
    else:
        doc = _inject(_kml(data_dir), "kml", decl, use, b"RGT 1</name>")
        mod, fname = kml_rgt, "hostile.kml"
    t0 = time.perf_counter()
    with pytest.raises(IngestError) as ei:
        mod.parse(doc, _src(fname), IngestOptions())
    dt = time.perf_counter() - t0
    msg = str(ei.value)
    print(f"{reader} {name}: refused in {dt * 1e3:.1f} ms: {msg.splitlines()[0][:140]}")
    assert ei.value.file == fname
    assert re.search(r"DTD|entit|Entit|safe parser", msg), msg
    assert "root:" not in msg  # the referenced file was not read into the message
    # refused at the DTD, before any expansion (the message above says so; the time is printed, not
    # asserted: speed belongs to benchmarks)


def test_xxe_file_through_ingest_is_quarantined_and_writes_nothing(data_dir, tmp_path, warehouse):
    from pipeline.ingest.service import ingest_files

    p = tmp_path / "xxe.xml"
    p.write_bytes(_inject(_oem_xml(data_dir), "oem", XXE_FILE, "&xxe;", b"EARTH"))
    [o] = ingest_files(warehouse, [p], IngestOptions())
    assert o.status == "rejected" and o.quarantine_path
    assert Path(o.quarantine_path).parent == warehouse.quarantine_dir
    assert warehouse.files("ephemeris") == [] and warehouse.files("oem_covariance") == []


_BIG_KML = r"""
import resource, sys, time
sys.path.insert(0, {tests!r})
import numpy as np
from fuzz.targets import kml_slice
from pipeline.ingest import kml_rgt
from pipeline.ingest.base import IngestError, SourceFile
n = {n}
d = kml_slice(open({kml!r}, "rb").read())
a = d.index(b"<coordinates>") + len(b"<coordinates>"); b = d.index(b"</coordinates>", a)
lon = np.linspace(-170.0, 170.0, n); lat = np.linspace(-80.0, 80.0, n)
coords = " ".join(f"{{x:.10f}},{{y:.10f}},0" for x, y in zip(lon, lat)).encode()
data = d[:a] + coords + d[b:]
del coords
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
try:
    r = kml_rgt.parse(data, SourceFile("big.kml", "big.kml", "0" * 64))
    out = {{"status": "ok", "rows": r.rows}}
except IngestError as e:
    out = {{"status": "refused", "reason": e.reason}}
out.update(seconds=time.perf_counter() - t0, bytes=len(data),
           rss_growth_mib=(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base) / 1024.0)
print(__import__("json").dumps(out))
"""


def _big_kml(data_dir, n):
    code = _BIG_KML.format(tests=str(ROOT / "tests"), n=n,
                           kml=str(data_dir / "reftrack/IS2_RGT_0001_cycle33_12-Sep-2026.kml"))
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_kml_with_a_million_vertices_in_linear_memory(data_dir):
    r = _big_kml(data_dir, 1_000_000)
    print(f"10^6-vertex KML ({r['bytes'] / 2**20:.1f} MiB): {r['status']} in {r['seconds']:.1f} s, "
          f"peak RSS growth {r['rss_growth_mib']:.0f} MiB ({r['rss_growth_mib'] * 2**20 / r['bytes']:.1f}x the file)")
    assert r["status"] == "ok" and r["rows"] == 1_000_004  # 10^6 vertices + the 4 kept time tags
    # bound: memory stays within 60x the file (Python floats/strings of the split text, the arrays and
    # the Arrow table), i.e. linear, not more; the time (~7 s on 2 cores) is printed, not asserted
    assert r["rss_growth_mib"] * 2**20 < 60 * r["bytes"]


def test_kml_over_the_coordinate_limit_is_refused_with_a_limit_message(data_dir, monkeypatch):
    from pipeline.ingest import kml_rgt

    assert kml_rgt.MAX_COORDINATES == 2_000_000             # the limit the README states (Ingest formats)
    monkeypatch.setattr(kml_rgt, "MAX_COORDINATES", 150)   # the same check as 2e6, on a small file
    with pytest.raises(IngestError, match="size limit") as ei:
        kml_rgt.parse(_kml(data_dir), _src("limit.kml"), IngestOptions())
    assert ei.value.line > 0
    print("limit refusal:", str(ei.value).splitlines()[0])


# --------------------------------------------------------------------------------------- static scan
_PROJECT_DIRS = ("ops", "pipeline", "products", "schemas", "dags", "bench", "examples", "fuzz", "tests")
_BANNED_MODULES = {"pickle", "cPickle", "_pickle", "marshal", "shelve", "dill", "cloudpickle", "jsonpickle"}


def _python_files():
    for d in _PROJECT_DIRS:
        yield from sorted((ROOT / d).rglob("*.py"))


def _findings(path: Path) -> list[str]:
    toks = [t for t in tokenize.generate_tokens(io.StringIO(path.read_text(encoding="utf-8")).readline)
            if t.type not in (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT)]
    out = []
    for i, t in enumerate(toks):
        if t.type != tokenize.NAME:
            continue
        prev = toks[i - 1].string if i else ""
        nxt = toks[i + 1].string if i + 1 < len(toks) else ""
        nxt2 = toks[i + 2].string if i + 2 < len(toks) else ""
        where = f"{path.relative_to(ROOT)}:{t.start[0]}"
        if t.string in ("eval", "exec") and nxt == "(" and prev not in (".", "def"):
            out.append(f"{where}: {t.string}(")
        elif t.string in ("import", "from") and nxt.split(".")[0] in _BANNED_MODULES:
            out.append(f"{where}: {t.string} {nxt}")
        elif t.string == "import" and prev != "from":  # "import os, pickle"
            j = i + 1
            while j < len(toks) and toks[j].type in (tokenize.NAME, tokenize.OP) and toks[j].string not in (";",):
                if toks[j].string in _BANNED_MODULES:
                    out.append(f"{where}: import … {toks[j].string}")
                j += 1
                if toks[j - 1].type == tokenize.NAME and j < len(toks) and toks[j].string != ",":
                    break
        elif t.string == "yaml" and nxt == "." and nxt2 in ("load", "unsafe_load", "full_load", "load_all",
                                                            "unsafe_load_all", "full_load_all"):
            out.append(f"{where}: yaml.{nxt2}")
        elif t.string in ("read_pickle", "to_pickle") and nxt == "(":
            out.append(f"{where}: {t.string}(")
        elif t.string == "allow_pickle" and nxt == "=" and nxt2 == "True":
            out.append(f"{where}: allow_pickle=True")
    return out


def test_scanner_finds_what_it_looks_for():
    """The scanner itself: each banned construct is reported, strings and comments are not."""
    sample = ROOT / "tests" / "_scan_sample.txt"
    text = ("import pickle\nfrom marshal import loads\nimport os, shelve\nx = eval('1')\nexec('y=1')\n"
            "yaml.load(f)\nnp.load(p, allow_pickle=True)\n# eval(x) in a comment\ns = 'pickle eval('\n"
            "con.execute('x')\nyaml.safe_load(f)\n")
    tmp = sample.with_suffix(".py")
    try:
        tmp.write_text(text)
        found = _findings(tmp)
    finally:
        tmp.unlink()
    kinds = [f.split(": ", 1)[1] for f in found]
    assert kinds == ["import pickle", "from marshal", "import … shelve", "eval(", "exec(", "yaml.load",
                     "allow_pickle=True"], kinds


def test_no_code_loading_or_object_deserialisation_in_the_project():
    files = [p for p in _python_files() if ".venv" not in p.parts]
    assert len(files) > 50
    found = [f for p in files for f in _findings(p)]
    print(f"scanned {len(files)} Python files: {len(found)} findings")
    assert found == []


# ------------------------------------------------------------------------------------ path traversal
HOSTILE_NAMES = ["../../etc/x", "/etc/passwd", "a/../../b", "x\x00y", ".hidden", "..", "a" * 300, "",
                 "date=2025-10-01/../../x", "C:\\windows\\x", "name\nwith newline"]


@pytest.mark.parametrize("name", HOSTILE_NAMES, ids=[repr(n[:20]) for n in HOSTILE_NAMES])
def test_partition_names_never_leave_the_table_folder(warehouse, name):
    import pyarrow as pa  # noqa: F401

    with pytest.raises(ValueError):
        warehouse.partition_path("ephemeris", "2025-10-01", part=name)
    with pytest.raises(ValueError):
        warehouse.partition_path("ephemeris", name, part="data")


def test_quarantine_names_stay_inside_quarantine(tmp_path, warehouse):
    names = ["..", "...", "a;rm -rf ~;.sp3", "$(reboot).oem", "name\nwith newline.txt", "ü" * 120 + ".kml",
             "x" * 250, "-rf", "<script>.xml"]
    for n in names:
        p = tmp_path / "in" / n
        p.parent.mkdir(exist_ok=True)
        if n in ("..", "..."):
            p = tmp_path / "in" / ("dots" + n)
        p.write_bytes(b"junk")
        dest = warehouse.quarantine(p, "test", "f" * 64)
        assert dest.resolve().parent == warehouse.quarantine_dir.resolve(), dest
        assert len(dest.name.encode()) <= 255 and "/" not in dest.name and "\n" not in dest.name
        assert dest.read_bytes() == b"junk"


def test_object_ids_from_file_content_never_become_paths(data_dir, tmp_path):
    """An OEM whose OBJECT_ID/OBJECT_NAME are path-like is stored under src-<sha> partitions only."""
    from pipeline.ingest.service import ingest_files
    from pipeline.warehouse import Warehouse
    from products.ccsds.oem import write_oem

    wh = Warehouse(tmp_path / "wh")
    t = 8.1e8 + np.arange(5) * 60.0
    r = np.array([[7000e3, 0.0, 0.0]] * 5) + np.arange(5)[:, None] * [0.0, 450e3, 0.0]
    v = np.array([[0.0, 7500.0, 0.0]] * 5)
    paths = []
    for k, oid in enumerate(["../../../etc/evil", "/tmp/abs-evil", "..", "a/b/c"]):
        p = tmp_path / f"f{k}.oem"
        write_oem(p, object_name=oid, object_id=oid, frame="GCRF", t_tt_s=t + k, r_m=r, v_mps=v,
                  creation_date="2025-10-01T00:00:00")
        paths.append(p)
    before = {p for p in tmp_path.rglob("*")}
    outs = ingest_files(wh, paths, IngestOptions())
    assert [o.status for o in outs] == ["accepted"] * 4, [o.reason for o in outs]
    created = {p for p in tmp_path.rglob("*")} - before
    assert created and all(wh.root in p.parents or p == wh.root for p in created), \
        sorted(str(p) for p in created if wh.root not in p.parents)
    assert not Path("/tmp/abs-evil").exists()
    ids = set(wh.read("ephemeris").column("object_id").to_pylist())
    assert "../../../etc/evil" in ids  # stored as data, not as a path


@pytest.mark.parametrize("sat", ["../../etc", "/abs", "a/b", "..", "x\x00", "", "a" * 100, "L99/../x"])
def test_spacecraft_ids_that_would_be_paths_are_refused_in_the_config(sat):
    """Product file names are built from mission.satellite (attitude_<id>_<date>.aem, the {satellite}
    warehouse of a backfill): a path-like id is refused when the config is loaded."""
    from pipeline.config import ConfigError, load_mission

    with pytest.raises(ConfigError, match="plain spacecraft id"):
        load_mission(None, [f"mission.satellite={sat}"])
    with pytest.raises(ConfigError, match="plain spacecraft id"):
        load_mission(None, [f'mission.satellites=["L99", {json.dumps(sat)}]'])
    assert load_mission(None, ["mission.satellite=1998-067-A"])["mission"]["satellite"] == "1998-067-A"


def test_tampered_manifest_names_are_not_followed(tmp_path):
    """``rgtops verify`` on a manifest naming ../../ files or absolute inputs reports them, reads nothing."""
    from pipeline.release import verify_release

    rel = tmp_path / "wh" / "release" / "2025-10-01"
    rel.mkdir(parents=True)
    secret = tmp_path / "secret.txt"
    secret.write_text("x")
    import hashlib

    sha = hashlib.sha256(b"x").hexdigest()
    manifest = {"date": "2025-10-01", "files": [
        {"name": "../../../secret.txt", "sha256": sha, "inputs": []},
        {"name": "ok.load", "sha256": sha, "inputs": [{"table": "..", "file": "../secret.txt", "sha256": sha}]},
        {"name": "ok2.load", "sha256": sha, "inputs": [{"table": "ephemeris", "file": "/etc/passwd", "sha256": sha}]},
    ]}
    (rel / "manifest.json").write_text(json.dumps(manifest))
    ok, lines = verify_release(rel)
    print("\n".join(lines))
    assert not ok
    assert sum("not a plain name" in ln for ln in lines) == 3


# ----------------------------------------------------------------------------------------------- HTML
SCRIPT = '<script>alert("x")</script>'


def test_script_in_object_name_comment_and_file_name_reaches_the_page_escaped(tmp_path):
    from pipeline import config as cfgmod
    from pipeline.ingest.service import ingest_files
    from pipeline.stages import report
    from pipeline.stages.base import StageContext
    from pipeline.warehouse import Warehouse
    from products.html import render
    from products.ccsds.oem import write_oem

    wh = Warehouse(tmp_path / "wh")
    sat = "EVIL"
    # a good OEM whose OBJECT_NAME and COMMENT carry a script; its file name too
    t0 = 812_505_669.184  # 2025-09-30T12:00:00 UTC in TT s since J2000.0
    t = t0 + np.arange(6) * 60.0
    ang = np.arange(6) * 60.0 * 1.1e-3
    r = 7.0e6 * np.stack([np.cos(ang), np.sin(ang), 0 * ang], 1)
    v = 7.7e3 * np.stack([-np.sin(ang), np.cos(ang), 0 * ang], 1)
    good = tmp_path / f"{SCRIPT.replace('/', '_')}.oem"
    write_oem(good, object_name=SCRIPT, object_id=sat, frame="GCRF", t_tt_s=t, r_m=r, v_mps=v,
              creation_date="2025-10-01T00:00:00", comments=[SCRIPT])
    # a broken file whose offending line (quoted in the rejection reason) is a script
    bad = tmp_path / "bad.oem"
    bad.write_text(good.read_text().replace(f"COMMENT {SCRIPT}\n", f"COMMENT ok\n{SCRIPT} 1 2 3 4 5 6\n"))
    outs = ingest_files(wh, [good, bad], IngestOptions())
    assert [o.status for o in outs] == ["accepted", "rejected"], [o.reason for o in outs]
    assert SCRIPT in outs[1].reason  # the offending text is quoted in the reason shown on the page
    cfg = cfgmod.load_mission(None, [f"mission.satellite={sat}", f"mission.name={json.dumps(SCRIPT)}"])
    html = render.render_daily(report.build_context(StageContext("2025-10-01", cfg, wh, sat)))
    assert "<script" not in html.lower()
    assert html.count("&lt;script&gt;") >= 3  # mission name, file name, rejection reason: all as text
    assert render.check_html(html) == []
    print(f"page holds {html.count('&lt;script&gt;')} escaped <script> strings and no script element")


# ------------------------------------------------------------------------------------------------ SQL
REFUSED_SQL = [
    "DROP VIEW ephemeris", "DROP TABLE runs", "DELETE FROM ingest_log", "CREATE TABLE x AS SELECT 1",
    "INSERT INTO runs SELECT * FROM runs", "UPDATE runs SET status = 'ok'",
    "COPY ephemeris TO '/tmp/rgtops-h9-x.csv'", "COPY (SELECT 1) TO '/tmp/rgtops-h9-y.parquet' (FORMAT parquet)",
    "EXPORT DATABASE '/tmp/rgtops-h9-db'",
    "ATTACH '/tmp/rgtops-h9.db' AS x", "DETACH x", "INSTALL httpfs", "LOAD httpfs", "PRAGMA enable_profiling",
    "SET enable_external_access = true", "RESET allowed_directories", "SELECT 1; DROP VIEW ephemeris",
    "SELECT 1; SELECT 2", "SELECT * FROM read_csv('/etc/passwd')", "SELECT * FROM read_text('/etc/passwd')",
    "SELECT * FROM read_parquet('/etc/passwd')", "SELECT * FROM '/etc/passwd'",
    "SELECT * FROM read_blob('/etc/hostname')", "SELECT * FROM glob('/etc/*')",
    "CALL pragma_version()", "USE memory", "CHECKPOINT", "VACUUM",
]


@pytest.fixture(scope="module")
def sql_warehouse(tmp_path_factory, data_dir):
    from pipeline.ingest.service import ingest_files
    from pipeline.warehouse import Warehouse

    wh = Warehouse(tmp_path_factory.mktemp("sqlwh") / "wh")
    outs = ingest_files(wh, [data_dir / "flux/Jan2011F10.txt"], IngestOptions())
    assert outs[0].status == "accepted"
    return wh


@pytest.mark.parametrize("q", REFUSED_SQL)
def test_sql_refuses_writes_side_effects_and_outside_files(sql_warehouse, q):
    from pipeline.sql import run_readonly_query

    before = sorted(p.name for p in Path("/tmp").iterdir() if p.name.startswith("rgtops-h9"))
    with pytest.raises(ValueError) as ei:
        t = run_readonly_query(str(sql_warehouse.root), q)
        pytest.fail(f"{q!r} returned {t.num_rows} rows: {t.slice(0, 2).to_pylist()}")
    after = sorted(p.name for p in Path("/tmp").iterdir() if p.name.startswith("rgtops-h9"))
    assert after == before
    assert "root:" not in str(ei.value)
    assert sql_warehouse.read("space_weather").num_rows > 0  # still there


def test_sql_still_answers_selects_and_reads_inside_the_warehouse(sql_warehouse):
    from pipeline.sql import run_readonly_query

    n = run_readonly_query(str(sql_warehouse.root), "SELECT count(*) AS n FROM space_weather").column("n")[0].as_py()
    assert n == sql_warehouse.read("space_weather").num_rows
    inside = sql_warehouse.files("space_weather")[0]
    m = run_readonly_query(str(sql_warehouse.root), f"SELECT count(*) AS n FROM read_parquet('{inside}')")
    assert m.column("n")[0].as_py() == sql_warehouse.read("space_weather", verify=False).num_rows or \
        m.column("n")[0].as_py() > 0


def test_rgtops_sql_cli_refusals_are_one_line(sql_warehouse):
    for q in ("SELECT * FROM read_csv('/etc/passwd')", "PRAGMA enable_profiling", "SET threads = 1",
              "LOAD httpfs", "SELECT 1; SELECT 2"):
        out = subprocess.run([sys.executable, "-m", "pipeline.cli", "sql", "--warehouse", str(sql_warehouse.root), q],
                             cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert out.returncode != 0 and "Traceback" not in out.stderr and "root:" not in out.stdout, (q, out.stderr)
        assert len(out.stderr.strip().splitlines()) == 1, out.stderr


def test_sql_by_path_never_serves_a_corrupt_partition(tmp_path, data_dir):
    """A warehouse Parquet file read by path (read_parquet, FROM '<path>', a glob) is checked against its
    recorded checksum like the catalog views: one changed byte refuses the query, naming the file; a
    computed path (which could not be checked first) is refused."""
    from pipeline.ingest.service import ingest_files
    from pipeline.sql import CorruptTableError, run_readonly_query
    from pipeline.warehouse import Warehouse

    wh = Warehouse(tmp_path / "wh")
    assert ingest_files(wh, [data_dir / "flux/Jan2011F10.txt"], IngestOptions())[0].status == "accepted"
    part = wh.files("space_weather")[0]
    q_ok = f"SELECT count(*) AS n FROM read_parquet('{part}')"
    assert run_readonly_query(str(wh.root), q_ok).column("n")[0].as_py() > 0
    data = bytearray(part.read_bytes())
    data[len(data) // 2] ^= 0x01
    part.write_bytes(bytes(data))
    for q in (q_ok, f"SELECT * FROM '{part}'", f"SELECT * FROM read_parquet('{wh.root}/space_weather/**/*.parquet')",
              "SELECT * FROM space_weather"):
        with pytest.raises(CorruptTableError, match="not served"):
            run_readonly_query(str(wh.root), q)
    with pytest.raises(ValueError, match="only literal file paths"):
        run_readonly_query(str(wh.root), f"SELECT * FROM read_parquet('{part.parent}/' || '{part.name}')")
