"""Coverage-guided fuzzing of rgtops' readers with atheris (libFuzzer for Python). Not part of CI's run.

Setup (once): ``UV_PYTHON_DOWNLOADS=never python3 -m uv sync --locked --group fuzz`` (atheris is in the
``fuzz`` dependency group). Then, from the repository root::

    .venv/bin/python fuzz/run_atheris.py --list
    .venv/bin/python fuzz/run_atheris.py sp3 --minutes 10          # one reader
    .venv/bin/python fuzz/run_atheris.py --all --minutes 10 --jobs 2   # every reader, 2 at a time
    .venv/bin/python fuzz/run_atheris.py --report                   # rewrite fuzz/RESULTS.md

Each target is one reader of ``tests/fuzz/targets.py`` (the same seeds and the same ``check`` as the
hypothesis tests: a valid parse or the reader's documented error; anything else is a crash). The
reader's own modules are instrumented for coverage (``atheris.instrument_imports``); the mutator mixes
libFuzzer's byte-level mutations with the structured ones of ``tests/fuzz/harness.py`` (swapped/duplicated
lines, huge numbers, NaN, CRLF, BOM, UTF-16 ...). libFuzzer limits: ``-timeout`` per input (a hang is a
crash) and ``-rss_limit_mb``. The growing working corpus lives outside the repository
(``$RGTOPS_FUZZ_WORK``, default ``/tmp/rgtops-atheris/<target>``); each crashing input is copied to
``fuzz/corpus/<target>/crash-<sha12>`` (replayed by ``tests/test_fuzz_corpus.py``) and fuzzing goes on.
A run appends its numbers (minutes, inputs tried, crashes, corpus size) to ``fuzz/results/<target>.jsonl``.

The working corpus is kept in the repository, minimized: ``--save-corpus`` runs libFuzzer's ``-merge=1``
(only inputs that add coverage) and packs the result as ``fuzz/corpus_work/<target>.tar.xz``
(deterministic tar: sorted names, zero mtimes); a run whose working folder holds no corpus yet starts
from that archive, so fuzzing resumes where the last campaign stopped.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import random
import subprocess
import sys
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

CORPUS = ROOT / "fuzz" / "corpus"
SAVED = ROOT / "fuzz" / "corpus_work"
RESULTS = ROOT / "fuzz" / "results"
WORK = Path(os.environ.get("RGTOPS_FUZZ_WORK", "/tmp/rgtops-atheris"))

# the modules whose coverage guides each target (besides the shared ingest/ephemeris helpers)
INSTRUMENT = {
    "sp3": ["pipeline.ingest.sp3"], "sp3_gnss": ["pipeline.ingest.sp3"],
    "oem_kvn": ["pipeline.ingest.oem"], "oem_xml": ["pipeline.ingest.oem"],
    "cpf": ["pipeline.ingest.cpf"], "csv_ephem": ["pipeline.ingest.csv_ephem"],
    "rinex_obs": ["pipeline.ingest.rinex_obs"],
    "celestrak_csv": ["pipeline.ingest.celestrak_sw"], "celestrak_cssi": ["pipeline.ingest.celestrak_sw"],
    "drao": ["pipeline.ingest.drao"], "gfz": ["pipeline.ingest.gfz"], "msafe": ["pipeline.ingest.msafe"],
    "jb2008": ["pipeline.ingest.jb2008"], "kml": ["pipeline.ingest.kml_rgt"],
    "reftrack_csv": ["pipeline.ingest.reftrack_csv"], "targets": ["pipeline.ingest.targets"],
    "gravity_gfc": ["ops.gravity"], "gravity_egm": ["ops.gravity"],
    "mission_toml": ["pipeline.config"], "mission_set": ["pipeline.config"],
    "uplink_load": ["products.uplink.format"], "roll_load": ["products.uplink.roll", "products.uplink.format"],
    "quaternion_load": ["products.uplink.quaternion", "products.uplink.format"],
    "maneuver_load": ["products.uplink.maneuver", "products.uplink.format"],
    "aem": ["products.ccsds.aem"], "opm": ["products.ccsds.opm"], "topography": ["pipeline.topography"],
    "detect_any": ["pipeline.ingest.registry"],
}
SHARED_INSTRUMENT = ["pipeline.ephemeris_io", "pipeline.ingest.base"]
IMPORTANT = ["sp3", "oem_kvn", "oem_xml", "celestrak_csv", "celestrak_cssi", "drao", "kml", "uplink_load",
             "mission_toml"]


def _restore_corpus(name: str, work: Path) -> int:
    """Unpack ``fuzz/corpus_work/<name>.tar.xz`` into an empty working folder; returns the files added."""
    import tarfile

    arc = SAVED / f"{name}.tar.xz"
    if not arc.exists() or any(not p.name.startswith("seed-") for p in work.iterdir()):
        return 0
    n = 0
    with tarfile.open(arc, "r:xz") as tf:
        for m in tf.getmembers():
            if m.isfile() and "/" not in m.name and not m.name.startswith("."):
                (work / m.name).write_bytes(tf.extractfile(m).read())
                n += 1
    return n


def _pack_corpus(name: str, folder: Path) -> Path:
    """Deterministic ``fuzz/corpus_work/<name>.tar.xz`` of ``folder``'s files (sorted, mtime 0, root)."""
    import io
    import lzma
    import tarfile

    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w", format=tarfile.USTAR_FORMAT) as tf:
        for p in sorted(folder.iterdir()):
            if not p.is_file():
                continue
            data = p.read_bytes()
            info = tarfile.TarInfo(p.name)
            info.size, info.mtime, info.mode, info.uid, info.gid = len(data), 0, 0o644, 0, 0
            tf.addfile(info, io.BytesIO(data))
    SAVED.mkdir(parents=True, exist_ok=True)
    out = SAVED / f"{name}.tar.xz"
    tmp = out.with_suffix(".tmp")
    tmp.write_bytes(lzma.compress(buf.getvalue(), preset=9 | lzma.PRESET_EXTREME))
    os.replace(tmp, out)
    return out


def _fuzz_one(name: str, seconds: float, max_len: int, timeout_s: int, rss_mb: int,
              merge_into: Path | None = None, passthru: list[str] | None = None) -> int:
    import atheris

    from fuzz.harness import apply, random_steps
    from fuzz import targets as T

    target = T.TARGETS[name]
    mods = INSTRUMENT.get(name, []) + SHARED_INSTRUMENT
    import importlib

    # instrument the reader's own code for coverage (numba-compiled kernels are left alone)
    for m in mods:
        sys.modules.pop(m, None)
    with atheris.instrument_imports(include=mods):
        for m in mods:
            importlib.import_module(m)
    seeds = target.seeds()
    for fname, d in seeds:  # warm-up: imports and compilation outside the fuzzing loop
        target.check(d, fname)
    fname = seeds[0][0]
    work = WORK / name
    work.mkdir(parents=True, exist_ok=True)
    for i, (sname, d) in enumerate(seeds):
        (work / f"seed-{i}-{hashlib.sha256(d).hexdigest()[:8]}").write_bytes(d)
    if merge_into is None and (n := _restore_corpus(name, work)):
        print(f"[corpus] {name}: {n} inputs restored from {SAVED / (name + '.tar.xz')}", file=sys.stderr, flush=True)
    crash_dir = CORPUS / name
    stats = {"inputs": 0, "ok": 0, "refused": 0, "crashes": 0, "crash_files": [], "signatures": set()}
    t_start = time.time()
    names = [s[0] for s in seeds]

    def test_one(data: bytes) -> None:
        stats["inputs"] += 1
        nm = names[stats["inputs"] % len(names)] if len(names) > 1 else fname
        try:
            status, _ = target.check(data, nm)
            stats[status] += 1
        except Exception as exc:  # a crash: keep the input, go on fuzzing
            stats["crashes"] += 1
            tb = traceback.extract_tb(exc.__traceback__)[-1]
            sig = (type(exc).__name__, Path(tb.filename).name, tb.lineno)
            if sig in stats["signatures"] or len(data) > 64_000:  # one kept input per crash site
                return
            stats["signatures"].add(sig)
            sha = hashlib.sha256(data).hexdigest()[:12]
            crash_dir.mkdir(parents=True, exist_ok=True)
            path = crash_dir / f"crash-{sha}"
            path.write_bytes(data)
            stats["crash_files"].append(f"{path.name}: {type(exc).__name__} at "
                                        f"{Path(tb.filename).name}:{tb.lineno}: {str(exc)[:160]!r}")
            print(f"\n[crash] {name}: {stats['crash_files'][-1]}", file=sys.stderr, flush=True)
        if time.time() - t_start > seconds:  # libFuzzer's -max_total_time also applies; belt and braces
            _finish()
            os._exit(0)

    def mutator(data: bytes, max_size: int, seed: int) -> bytes:
        rnd = random.Random(seed)
        if rnd.random() < 0.5:
            out = atheris.Mutate(data, max_size)
        else:
            out = apply(data, random_steps(rnd))
        if target.extra.get("recrc") and rnd.random() < 0.5:
            out = T.recrc(out)
        return out[:max_size]

    def _finish() -> None:
        elapsed = time.time() - t_start
        RESULTS.mkdir(parents=True, exist_ok=True)
        rec = {"target": name, "utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
               "minutes": round(elapsed / 60.0, 2), "inputs": stats["inputs"], "valid": stats["ok"],
               "refused": stats["refused"], "crashes": stats["crashes"], "crash_files": stats["crash_files"],
               "corpus_files": len(list(work.iterdir())), "max_len": max_len}
        with open(RESULTS / f"{name}.jsonl", "a") as fh:
            fh.write(json.dumps(rec) + "\n")
        print(f"\n[done] {json.dumps(rec)}", file=sys.stderr, flush=True)

    import atexit

    if merge_into is not None:                       # minimize the working corpus into merge_into
        # libFuzzer's merge re-executes argv[0] with its own flags: argv[0] is a wrapper script that runs
        # this child again and hands those flags through after "--"
        merge_into.mkdir(parents=True, exist_ok=True)
        wrapper = merge_into.parent / "run-child.sh"
        if not wrapper.exists():
            wrapper.write_text(f"#!/bin/sh\nexec '{sys.executable}' '{Path(__file__).resolve()}' {name} --_child "
                               f"--_merge '{merge_into}' --max-len {max_len} --timeout {timeout_s} "
                               f"--rss-mb {rss_mb} -- \"$@\"\n")
            wrapper.chmod(0o755)
        argv = [str(wrapper)] + (passthru or ["-merge=1", str(merge_into), str(work),
                                              f"-max_len={max(max_len, 64_000)}", f"-timeout={timeout_s}",
                                              f"-rss_limit_mb={rss_mb}"])
        atheris.Setup(argv, test_one, custom_mutator=mutator)
        atheris.Fuzz()
        return 0
    atexit.register(_finish)
    max_len = max(max_len, max(len(d) for _, d in seeds) + 1024)
    argv = [sys.argv[0], str(work), f"-max_total_time={int(seconds)}", f"-max_len={max_len}",
            f"-timeout={timeout_s}", f"-rss_limit_mb={rss_mb}", "-print_final_stats=1",
            f"-artifact_prefix={WORK}/{name}-artifact-"]
    atheris.Setup(argv, test_one, custom_mutator=mutator)
    atheris.Fuzz()
    return 0


def report() -> str:
    """fuzz/RESULTS.md from fuzz/results/*.jsonl (totals per target)."""
    from fuzz.targets import TARGETS

    rows = []
    for name in TARGETS:
        p = RESULTS / f"{name}.jsonl"
        if not p.exists():
            continue
        recs = [json.loads(x) for x in p.read_text().splitlines() if x.strip()]
        rows.append((name, sum(r["minutes"] for r in recs), sum(r["inputs"] for r in recs),
                     sum(r["valid"] for r in recs), sum(r["refused"] for r in recs),
                     sum(r["crashes"] for r in recs), max(r["corpus_files"] for r in recs), len(recs),
                     [c for r in recs for c in r["crash_files"]]))
    out = ["# Coverage-guided fuzzing results (atheris)", "",
           "Written by `fuzz/run_atheris.py --report` from `fuzz/results/*.jsonl` (one line per run). "
           "Inputs tried = libFuzzer executions of the target's check (valid parse or documented refusal; "
           "anything else is a crash, kept in `fuzz/corpus/<target>/crash-*` and replayed by "
           "`tests/test_fuzz_corpus.py`).", "",
           "Minutes are wall-clock minutes of fuzzing summed over the runs (a later run resumes from the "
           "earlier one's corpus); saved corpus = inputs kept, minimized, in `fuzz/corpus_work/<target>.tar.xz`.", "",
           "| target | minutes | inputs tried | valid | refused | crashes | working corpus | saved corpus | runs |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    import tarfile

    for name, mins, n, ok, ref, cr, corp, runs, _ in rows:
        arc = SAVED / f"{name}.tar.xz"
        saved = len(tarfile.open(arc, "r:xz").getnames()) if arc.exists() else 0
        out.append(f"| {name} | {mins:.1f} | {n:,} | {ok:,} | {ref:,} | {cr} | {corp} | {saved} | {runs} |")
    crashes = [(name, c) for name, *_, cl in rows for c in cl]
    if crashes:
        out += ["", "## Crashes found (each fixed in the reader; the input is replayed by tests/test_fuzz_corpus.py)", ""]
        for name, c in crashes:
            sha = c.split(":", 1)[0].replace("crash-", "")
            kept = sorted(p.name for p in (CORPUS / name).glob(f"*{sha}*")) if (CORPUS / name).exists() else []
            out.append(f"- {name}: {c}" + (f" — kept as `fuzz/corpus/{name}/{kept[0]}`" if kept else " — NOT KEPT"))
    missing = [n for n in TARGETS if n not in {r[0] for r in rows}]
    if missing:
        out += ["", "Not yet run with atheris (covered by the hypothesis tests only): " + ", ".join(missing) + "."]
    notes = ROOT / "fuzz" / "RESULTS_NOTES.md"       # hand-written notes, kept across regenerations
    if notes.exists():
        out += ["", notes.read_text().rstrip()]
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("targets", nargs="*", help="target names (see --list)")
    ap.add_argument("--all", action="store_true", help="every target")
    ap.add_argument("--important", action="store_true", help=f"the main readers: {', '.join(IMPORTANT)}")
    ap.add_argument("--minutes", type=float, default=10.0, help="per target (default 10)")
    ap.add_argument("--jobs", type=int, default=1, help="targets fuzzed at the same time (one process each)")
    ap.add_argument("--max-len", type=int, default=4096, help="libFuzzer -max_len floor (seeds' size + 1 KiB at least)")
    ap.add_argument("--timeout", type=int, default=20, help="seconds per input before libFuzzer calls it a hang")
    ap.add_argument("--rss-mb", type=int, default=3072, help="libFuzzer -rss_limit_mb")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--report", action="store_true", help="write fuzz/RESULTS.md and print it")
    ap.add_argument("--save-corpus", action="store_true",
                    help="minimize each target's working corpus (libFuzzer -merge=1) into fuzz/corpus_work/<target>.tar.xz")
    ap.add_argument("--_child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--_merge", help=argparse.SUPPRESS)
    argv = list(sys.argv[1:] if argv is None else argv)
    passthru = None
    if "--" in argv:                                   # libFuzzer flags handed to a merge child
        k = argv.index("--")
        argv, passthru = argv[:k], argv[k + 1:]
    a = ap.parse_args(argv)
    from fuzz.targets import TARGETS

    if a.list:
        for n, t in TARGETS.items():
            print(f"{n:<16} {t.doc}")
        return 0
    if a.report:
        text = report()
        (ROOT / "fuzz" / "RESULTS.md").write_text(text)
        print(text)
        return 0
    rc = 0
    names = list(TARGETS) if a.all else (IMPORTANT if a.important else a.targets)
    unknown = [n for n in names if n not in TARGETS]
    if unknown or not names:
        ap.error(f"unknown or no targets {unknown}; see --list")
    if a._child:
        return _fuzz_one(names[0], a.minutes * 60.0, a.max_len, a.timeout, a.rss_mb,
                         merge_into=Path(a._merge) if a._merge else None, passthru=passthru)
    if a.save_corpus:
        import shutil
        import tempfile

        for n in names:
            if not (WORK / n).exists():
                print(f"[skip] {n}: no working corpus in {WORK / n}")
                continue
            tmp = Path(tempfile.mkdtemp(prefix=f"merge-{n}-"))
            cmd = [sys.executable, __file__, n, "--max-len", str(a.max_len), "--timeout", str(a.timeout),
                   "--rss-mb", str(a.rss_mb), "--_child", "--_merge", str(tmp / "out")]
            r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
            files = sorted((tmp / "out").iterdir()) if (tmp / "out").exists() else []
            if r.returncode != 0 or not files:
                print(f"[fail] {n}: merge exit {r.returncode}: {r.stderr[-300:]}")
                rc = 1
            else:
                out = _pack_corpus(n, tmp / "out")
                print(f"[saved] {n}: {len(list((WORK / n).iterdir()))} -> {len(files)} inputs, "
                      f"{out.stat().st_size / 1024:.0f} KiB {out.relative_to(ROOT)}")
            shutil.rmtree(tmp, ignore_errors=True)
        return rc
    # one child process per target (libFuzzer owns the process), at most --jobs at a time
    pending, running = list(names), []
    while pending or running:
        while pending and len(running) < a.jobs:
            n = pending.pop(0)
            log = WORK / f"{n}.log"
            log.parent.mkdir(parents=True, exist_ok=True)
            cmd = [sys.executable, __file__, n, "--minutes", str(a.minutes), "--max-len", str(a.max_len),
                   "--timeout", str(a.timeout), "--rss-mb", str(a.rss_mb), "--_child"]
            print(f"[start] {n} for {a.minutes} min (log {log})", flush=True)
            running.append((n, subprocess.Popen(cmd, stdout=open(log, "w"), stderr=subprocess.STDOUT, cwd=ROOT)))
        time.sleep(1.0)
        for n, p in list(running):
            if p.poll() is not None:
                running.remove((n, p))
                print(f"[end] {n} exit {p.returncode}", flush=True)
                rc = rc or (p.returncode not in (0,))
    print(report())
    return int(bool(rc))


if __name__ == "__main__":
    sys.exit(main())
