"""Faults during the daily batch: after each, the next run completes with outputs byte-identical to an
undisturbed run, or stops with a clear one-line message — and the catalog never serves a corrupt table.

- SIGKILL of ``rgtops run`` (a child process) at **every stage boundary** (each child records one stage
  and is killed right after its ``runs`` row is durable; the next child resumes) and **mid-write** (temp
  file written and fsynced but not yet renamed; file renamed but checksum not yet recorded; a
  ``_checksums.json`` temp; a product file). The kill hook wraps ``pipeline.warehouse.atomic_write_bytes``
  in the child before the stages are imported (no hook in the production code).
- Disk full: ``os.fsync`` raises ``ENOSPC`` (where a full disk surfaces with delayed allocation) — both a
  transient full disk (one write fails) and a full disk that stays full.
- Read-only warehouse: creating the temporary file raises ``EROFS`` / ``PermissionError`` (tests run as
  root, so chmod would not stop writes; the error is injected).
- One corrupted Parquet file (one byte flipped): ``Warehouse.read`` and ``rgtops sql`` refuse it, the
  runner re-makes it, downstream stages stay skipped.
"""
from __future__ import annotations

import errno
import json
import os
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from conftest import snapshot, writable_copy
from pipeline import runner
from pipeline.warehouse import CorruptPartitionError, Warehouse
from schemas import base as schemas

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]

# the child: wrap atomic_write_bytes, then run the CLI. H9_KILL = "mode:pattern:n"
#   after_runs:-:n        SIGKILL after the n-th durable write of runs/_checksums.json (= stage boundary)
#   mid_write:GLOB:n      the n-th write whose warehouse-relative path matches GLOB: temp file written and
#                         fsynced, SIGKILL before os.replace
#   before_sum:GLOB:n     the n-th such .parquet write renamed into place, SIGKILL before its checksum
CHILD = r"""
import fnmatch, os, signal, sys, tempfile
from pathlib import Path
import pipeline.warehouse as W
mode, pat, n = os.environ["H9_KILL"].split(":")
n = int(n)
root = Path(os.environ["H9_ROOT"]).resolve()
orig = W.atomic_write_bytes
seen = [0]
def die():
    sys.stdout.flush(); os.kill(os.getpid(), signal.SIGKILL)
def hooked(path, data, *args, **kw):
    path = Path(path)
    try:
        rel = str(path.resolve().relative_to(root))
    except ValueError:
        rel = str(path)
    if mode == "after_runs":
        orig(path, data, *args, **kw)
        if rel == "runs/_checksums.json":
            seen[0] += 1
            if seen[0] >= n:
                die()
        return
    if not fnmatch.fnmatch(rel, pat):
        return orig(path, data, *args, **kw)
    seen[0] += 1
    if seen[0] < n:
        return orig(path, data, *args, **kw)
    if mode == "mid_write":
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data[: max(1, len(data) // 2)]); fh.flush(); os.fsync(fh.fileno())
        print("KILLED mid-write of", rel); die()
    orig(path, data, *args, **kw)
    print("KILLED after rename, before checksum of", rel); die()
W.atomic_write_bytes = hooked
from pipeline.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _copy(src: Path, dst: Path) -> Path:
    return writable_copy(src, dst)    # the reference is read-only (conftest demo_day)


def _child(root: Path, date: str, cfg: dict, kill: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, H9_KILL=kill, H9_ROOT=str(root))
    cmd = [sys.executable, "-c", CHILD, "run", "--warehouse", str(root), "--date", date,
           "--set", f"mission.days={cfg['mission']['days']}", "--quiet"]
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)


def _assert_all_partitions_verify(root: Path) -> int:
    wh = Warehouse(root)
    n = 0
    for t in schemas.all_tables():
        for p in wh.files(t):
            wh.verify_file(t, p)
            n += 1
    return n


@pytest.fixture(scope="session")
def reference(demo_day):
    """One undisturbed day of the demo batch (the bytes every faulted run must reproduce): the
    session's shared, read-only demo day (conftest ``demo_day``)."""
    ref, _, _, outs, snap = demo_day
    return ref, snap, [o.stage for o in outs]


def _same_as_reference(reference, root: Path) -> None:
    _, ref_snap, _ = reference
    snap = snapshot(root)
    assert sorted(snap) == sorted(ref_snap), (sorted(set(snap) ^ set(ref_snap)))[:10]
    changed = [k for k in ref_snap if ref_snap[k] != snap[k]]
    assert changed == [], f"differs from the undisturbed run: {changed[:10]}"


def test_sigkill_at_every_stage_boundary(demo_ingested, reference, tmp_path):
    src, cfg, dates = demo_ingested
    _, _, ran = reference
    victim = _copy(src, tmp_path / "victim")
    killed_after = []
    for _ in range(len(ran) + 2):
        res = _child(victim, dates[0], cfg, "after_runs:-:1")
        if res.returncode != -9:
            assert res.returncode in (0, 3), res.stderr[-2000:]
            break
        rows = Warehouse(victim).read("runs", [dates[0]]).to_pylist()
        killed_after.append(max(rows, key=lambda r: r["ended_utc"])["stage"])
    print(f"SIGKILL right after each stage's runs record: {killed_after}")
    assert killed_after == ran  # one kill at each boundary, in stage order
    final = runner.run_batch(victim, dates[:1], cfg)
    assert {o.status for o in final} == {"skipped"}, [(o.stage, o.status, o.reason) for o in final]
    _same_as_reference(reference, victim)
    assert _assert_all_partitions_verify(victim) > 10


MID_WRITE = [  # in stage order: each child resumes where the previous one was killed
    ("mid_write:predicted_ephemeris/_checksums.json:1", "a checksum file temp (prediction)"),
    ("mid_write:roll_profile/*.parquet:1", "an output partition, temp written, not renamed (roll_profile)"),
    ("before_sum:attitude_quaternions/*.parquet:1", "an output partition renamed, checksum not recorded (attitude)"),
    ("mid_write:runs/*.parquet:1", "the runs record of the re-run stage (attitude)"),
    ("mid_write:products/*:1", "a product file (attitude AEM)"),
]


def test_sigkill_mid_write(demo_ingested, reference, tmp_path):
    """Each kill in the same warehouse, one after the other; then a normal run: identical bytes."""
    src, cfg, dates = demo_ingested
    victim = _copy(src, tmp_path / "victim")
    for kill, what in MID_WRITE:
        res = _child(victim, dates[0], cfg, kill)
        print(f"{what}: exit {res.returncode}; {res.stdout.strip()[-120:]}")
        assert res.returncode == -9, (kill, res.returncode, res.stderr[-1500:])
        # nothing half-written is visible: every listed partition still matches its checksum or is the
        # one renamed without a checksum (which the runner sees as not intact and re-makes)
        wh = Warehouse(victim)
        for t in schemas.all_tables():
            for p in wh.files(t):
                assert not p.name.startswith(".tmp-")
    leftovers = sorted(victim.rglob(".tmp-*"))
    assert leftovers, "a kill between the temp write and the rename leaves its temp file"
    for p in leftovers:                    # as if the killed run ended 11 minutes ago (README: swept
        os.utime(p, (p.stat().st_atime - 660, p.stat().st_mtime - 660))   # once older than 10 minutes)
    fresh = victim / "runs" / ".tmp-live-writer"      # a temp file of a write in flight, 9 minutes old:
    fresh.write_bytes(b"x")                           # not swept
    os.utime(fresh, (fresh.stat().st_atime - 540, fresh.stat().st_mtime - 540))
    final = runner.run_batch(victim, dates[:1], cfg)
    assert all(o.status != "failed" for o in final), [(o.stage, o.message) for o in final]
    assert not any(p.exists() for p in leftovers), "the next run (holding the batch lock) sweeps old temp files"
    assert fresh.exists()
    fresh.unlink()
    print(f"resumed: {[(o.stage, o.status) for o in final]}; orphan temp files swept: {len(leftovers)}")
    _same_as_reference(reference, victim)
    _assert_all_partitions_verify(victim)


def _fsync_enospc(monkeypatch, fail_from: int, fail_until: int | None = None):
    real = os.fsync
    calls = [0]

    def fsync(fd):
        if not stat.S_ISREG(os.fstat(fd).st_mode):  # directory fsyncs are best-effort in the warehouse
            return real(fd)
        calls[0] += 1
        if calls[0] >= fail_from and (fail_until is None or calls[0] < fail_until):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    return calls


@pytest.mark.parametrize("kind, nth", [("transient", 9), ("stays_full", 5)])
def test_disk_full(demo_ingested, reference, tmp_path, monkeypatch, kind, nth):
    """ENOSPC from the nth file fsync on (``stays_full``) or for that one write only (``transient``).
    A failed stage write is recorded as the stage failing; a failed write of the run record (or a disk
    that stays full) stops the batch with the error. Either way nothing half-written is visible."""
    src, cfg, dates = demo_ingested
    victim = _copy(src, tmp_path / "victim")
    _fsync_enospc(monkeypatch, nth, nth + 1 if kind == "transient" else None)
    try:
        outs = runner.run_batch(victim, dates[:1], cfg)
        stopped = None
    except OSError as exc:
        outs, stopped = [], exc
    monkeypatch.undo()
    failed = [o for o in outs if o.status == "failed"]
    if stopped is None:
        assert failed and "No space left" in failed[0].message, [(o.stage, o.status, o.message) for o in outs]
        print(f"{kind} ENOSPC at file fsync {nth}: stage {failed[0].stage} recorded failed: {failed[0].message}")
    else:
        assert stopped.errno == errno.ENOSPC
        print(f"{kind} ENOSPC at file fsync {nth}: batch stopped with {stopped!r}")
    if kind == "stays_full":
        assert stopped is not None  # the run record cannot be written either: the batch stops
    assert list(victim.rglob(".tmp-*")) == []  # the failed write removed its temp file
    _assert_all_partitions_verify(victim)       # and left no partition that fails its checksum
    again = runner.run_batch(victim, dates[:1], cfg)
    assert all(o.status != "failed" for o in again), [(o.stage, o.message) for o in again]
    _same_as_reference(reference, victim)


@pytest.mark.parametrize("err", [errno.EROFS, errno.EACCES])
def test_read_only_warehouse(demo_ingested, reference, tmp_path, monkeypatch, err):
    src, cfg, dates = demo_ingested
    victim = _copy(src, tmp_path / "victim")
    before = snapshot(victim)
    real = tempfile.mkstemp

    def mkstemp(*a, dir=None, **k):
        if dir is not None and Path(dir).resolve().is_relative_to(victim.resolve()):
            raise (PermissionError if err == errno.EACCES else OSError)(err, os.strerror(err), str(dir))
        return real(*a, dir=dir, **k)

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
    with pytest.raises(OSError) as ei:
        runner.run_batch(victim, dates[:1], cfg)
    monkeypatch.undo()
    assert ei.value.errno == err
    print(f"read-only ({errno.errorcode[err]}): batch stopped with {ei.value}")
    assert snapshot(victim) == before  # nothing was changed
    if err == errno.EROFS:  # once writable again (one errno is enough to show it: a full batch run)
        runner.run_batch(victim, dates[:1], cfg)
        _same_as_reference(reference, victim)


@pytest.mark.parametrize("kill", ["fsync", "mkstemp"])
def test_cli_says_one_clear_line_when_it_cannot_write(demo_ingested, tmp_path, kill):
    src, cfg, dates = demo_ingested
    victim = _copy(src, tmp_path / "victim")
    inject = ("import os, errno\n_r = os.fsync\n"
              "def f(fd): raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))\nos.fsync = f\n") if kill == "fsync" \
        else ("import tempfile, errno, os\n"
              "def m(*a, **k): raise OSError(errno.EROFS, os.strerror(errno.EROFS), k.get('dir'))\n"
              "tempfile.mkstemp = m\n")
    code = inject + "import sys\nfrom pipeline.cli import main\nsys.exit(main(sys.argv[1:]))\n"
    res = subprocess.run([sys.executable, "-c", code, "run", "--warehouse", str(victim), "--date", dates[0],
                          "--set", f"mission.days={cfg['mission']['days']}", "--quiet"],
                         cwd=ROOT, capture_output=True, text=True, timeout=600)
    print(f"{kill}: exit {res.returncode}: {res.stderr.strip()}")
    assert res.returncode not in (0, 3) and "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert ("No space left" if kill == "fsync" else "Read-only") in res.stderr


def test_corrupted_parquet_is_refused_then_remade(reference, tmp_path):
    from pipeline.sql import run_readonly_query

    ref, _, _ = reference
    src, cfg = ref, None
    from conftest import _demo_cfg

    cfg = _demo_cfg()
    victim = _copy(src, tmp_path / "victim")
    wh = Warehouse(victim)
    date = sorted(wh.dates("roll_profile"))[0]
    [part] = wh.files("roll_profile", [date])
    b = bytearray(part.read_bytes())
    b[len(b) // 2] ^= 0x01                      # one bit in the middle of a column chunk
    part.write_bytes(bytes(b))
    with pytest.raises(CorruptPartitionError):
        wh.read("roll_profile", [date])
    with pytest.raises(ValueError, match="roll_profile is not served.*sha256"):
        run_readonly_query(str(victim), "SELECT count(*) FROM roll_profile")
    with pytest.raises(ValueError, match="not served"):  # also through a CTE / subquery
        run_readonly_query(str(victim), "WITH t AS (SELECT * FROM Roll_Profile) SELECT count(*) FROM t")
    ok = run_readonly_query(str(victim), "SELECT count(*) AS n FROM orbit_fit")  # other tables still served
    assert ok.num_rows == 1
    cli = subprocess.run([sys.executable, "-m", "pipeline.cli", "sql", "--warehouse", str(victim),
                          "SELECT * FROM roll_profile LIMIT 1"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert cli.returncode != 0 and "Traceback" not in cli.stderr and "not served" in cli.stderr
    print("rgtops sql:", cli.stderr.strip())
    outs = runner.run_batch(victim, [date], cfg)
    by = {o.stage: o for o in outs}
    assert by["roll_profile"].status == "ok" and "checksum" in by["roll_profile"].reason, by["roll_profile"]
    print(f"re-run: {[(o.stage, o.status) for o in outs]}")
    assert by["roll_polynomials"].status == "skipped"  # its input bytes are the same again
    _same_as_reference(reference, victim)


def test_corrupted_input_partition_stops_the_stage_with_its_name(reference, tmp_path):
    from conftest import _demo_cfg

    ref, _, _ = reference
    victim = _copy(ref, tmp_path / "victim")
    wh = Warehouse(victim)
    p = wh.files("ephemeris")[0]
    b = bytearray(p.read_bytes())
    b[-100] ^= 0xFF
    p.write_bytes(bytes(b))
    date = sorted(wh.dates("roll_profile"))[0]
    outs = runner.run_batch(victim, [date], _demo_cfg(), force=True, stages=["nodes"])
    [o] = outs
    assert o.status == "failed" and "CorruptPartitionError" in o.message and p.name in o.message, o.message
    print("stage stopped:", o.message[:200])
    assert runner.exit_status(outs) == 1


def test_runs_record_renamed_but_not_checksummed_means_run_again(tmp_path):
    """A SIGKILL between the rename of a stage's runs record and the recording of its checksum leaves a
    record the warehouse cannot trust. The runner treats it as "no previous run" for that stage and
    rewrites it, instead of failing the whole batch on it (found when a clean-clone run of
    tests/test_batch.py's SIGKILL test happened to kill exactly there)."""
    import datetime as dt

    from pipeline.stages import orbit_fit
    from pipeline.stages.base import StageResult

    wh = Warehouse(tmp_path / "wh")
    t = dt.datetime.now(dt.timezone.utc).timestamp()
    res = StageResult("ok", rows=1, message="m")
    runner._record(wh, "r1", orbit_fit, "2025-10-01", "L99", res, "first run", [], "fp", "cfg", t, t + 1)
    assert runner._last_run(wh, "orbit_fit", "2025-10-01", "L99")["inputs_sha256"] == "fp"
    path = wh.partition_path("runs", "2025-10-01", part="stage-orbit_fit")
    wh._record_checksum("runs", path, None)           # as if killed right after the rename
    with pytest.raises(CorruptPartitionError):
        wh.read("runs")
    assert runner._last_run(wh, "orbit_fit", "2025-10-01", "L99") is None
    runner._record(wh, "r2", orbit_fit, "2025-10-01", "L99", res, "re-run", [], "fp2", "cfg", t, t + 1)
    rows = wh.read("runs").to_pylist()                 # trusted again: one fresh record
    assert [r["run_id"] for r in rows] == ["r2"]


def test_many_files_written_at_once_are_all_or_none_visible(tmp_path):
    """``atomic_write_files`` (an RGT set's 2776 files with one flush to disk): a write that fails part
    way leaves the files that were there unchanged and no temp file; a whole batch lands complete."""
    from pipeline.warehouse import atomic_write_files

    out = tmp_path / "set"
    out.mkdir()
    (out / "a.csv").write_bytes(b"old a\n")
    (tmp_path / "not_a_folder").write_bytes(b"")
    with pytest.raises(OSError):
        atomic_write_files([(out / "a.csv", b"new a\n"), (out / "b.csv", b"new b\n"),
                            (tmp_path / "not_a_folder" / "c.csv", b"c\n")])
    assert sorted(p.name for p in out.iterdir()) == ["a.csv"] and (out / "a.csv").read_bytes() == b"old a\n"
    atomic_write_files([(out / "a.csv", b"new a\n"), (out / "b.csv", b"new b\n")])
    assert {p.name: p.read_bytes() for p in out.iterdir()} == {"a.csv": b"new a\n", "b.csv": b"new b\n"}
    assert oct((out / "b.csv").stat().st_mode & 0o777) == "0o644"
