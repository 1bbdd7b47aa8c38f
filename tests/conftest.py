"""Shared test fixtures: paths to the staged real data, a temporary warehouse, and the Orekit oracle."""
from __future__ import annotations

import os
from pathlib import Path

# One BLAS thread per test process: two xdist workers (and the CLI/Airflow subprocesses they start) each
# running OpenBLAS's 2 threads on 2 cores oversubscribe them, and OpenBLAS's waiting threads spin —
# the Lawson polynomial fits (many small least-squares solves) ran 2.3x slower beside another worker
# (test_polyfit 16 s vs 7 s). Set here, before numpy is imported, in the controller the workers inherit.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
# Likewise one stage at a time by default (RGTOPS_STAGE_JOBS, pipeline.runner.default_stage_jobs): the two
# workers already fill the two cores, and a forked stage worker beside them only adds its copy-on-write
# cost. The tests of the two-process schedule ask for it (--stage-jobs 2 / stage_jobs=2) in a fresh
# process: tests/test_stage_jobs.py, tests/test_batch.py::test_rerun_changes_no_byte.
os.environ.setdefault("RGTOPS_STAGE_JOBS", "1")

import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("RGTOPS_SHARED", ROOT.parent / "shared"))
DATA = SHARED / "data"
ARTIFACTS = ROOT / "artifacts"


@pytest.fixture(scope="session")
def data_dir() -> Path:
    if not DATA.exists():
        from ci import missing

        missing(f"shared data folder not found at {DATA}")  # fails under CI=true
    return DATA


@pytest.fixture
def warehouse(tmp_path):
    from pipeline.warehouse import Warehouse

    return Warehouse(tmp_path / "wh")


def pytest_configure(config):
    """Collection order is the order xdist hands the tests out (:func:`_order`) only without its
    default ``--loadscope-reorder``, which sorts the work units by size — the 91-test fuzz group first.
    It did: the fuzz group ran first on one worker, left ``tracemalloc`` on (below), and every test
    that worker ran after it paid for each allocation — the mission-year fixture 141 s of CPU
    instead of 43 s, the whole suite ~8 minutes."""
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Each fuzz module is one xdist work unit (``fuzz_<module>``), handed out last: their memory
    measurement leaves tracemalloc running (stopping it while another thread allocates crashes CPython
    3.11), which slows whatever runs after them on that worker. One unit per module, not one for all,
    so both workers end on fuzz tests: as one 66 s unit, the other worker sat idle for it."""
    for item in items:
        if item.fspath.basename.startswith("test_fuzz"):
            item.add_marker(pytest.mark.xdist_group("fuzz_" + item.fspath.purebasename[len("test_fuzz_"):]))
    _order(items)
    _group_nodeids(config, items)


FIRST_GROUPS = ("mission_year",)   # the long pole (one 64-day demo): started first, beside everything else
LAST_PREFIX = "fuzz"               # tracemalloc stays on in their worker: nothing should run after them
LAST_LONGEST = ("fuzz_spaceweather", "fuzz_ephemeris")   # ~23 s, ~19 s of CPU: handed out first of the fuzz units


def _order(items) -> None:
    """Collection order = the order xdist hands tests out: the long pole first, so one worker starts it
    while the other works through the rest, and the fuzz units last, the two longest first — their
    memory measurement leaves tracemalloc running (above), which taxes every allocation of whatever that
    worker runs next. Modules stay contiguous; the order inside each part is unchanged."""
    def rank(item) -> int:
        groups = {str(m.args[0] if m.args else m.kwargs.get("name", "")) for m in item.iter_markers("xdist_group")}
        if groups & set(FIRST_GROUPS):
            return 0
        if any(g.startswith(LAST_PREFIX) for g in groups):
            return 2 if groups & set(LAST_LONGEST) else 3
        return 1
    items.sort(key=rank)         # stable: everything else keeps its order


def _group_nodeids(config, items) -> None:
    """``--dist loadgroup`` schedules by a ``@<group>`` suffix of each test's node id, which pytest-xdist
    3.8's worker writes to ``item._nodeid`` — an attribute pytest 9 no longer reads (the id is the
    ``NodeId`` in ``item._id``). Without this every ``xdist_group`` was silently ignored and each worker
    built the shared fixtures of a group (the 64-day mission-year warehouse twice, ~16 min). Same suffix
    as xdist's, on the attribute pytest 9 reads."""
    if not getattr(config.option, "loadgroup", False):
        return
    for item in items:
        names = sorted({str(m.args[0] if m.args else m.kwargs.get("name", "default"))
                        for m in item.iter_markers("xdist_group")})
        suffix = "@" + "_".join(names)
        if not names or item.nodeid.endswith(suffix):
            continue
        if hasattr(item, "_id"):                     # pytest >= 9
            from _pytest.nodeid import NodeId

            item._id = NodeId.parse(item.nodeid + suffix)
        else:
            item._nodeid = item.nodeid + suffix


DEMO_DAYS = 3   # the demo plans its first maintenance maneuver on day 3 (the mission page shows burns)


def _demo_cfg():
    from pipeline import config as cfgmod

    return cfgmod.load_mission(None, [f"mission.days={DEMO_DAYS}"])


def _shared_once(tmp_path_factory, name: str, build) -> dict:
    """``build(folder) -> dict`` (JSON) run once per test session across the xdist workers, in
    ``<session basetemp>/shared-<name>``; the other workers wait for it and take its result (a flock on
    a file beside it). Both workers built the demo's inputs and its first day before: ~15 s of CPU each
    time. Only for fixtures its users never change (they copy first)."""
    import fcntl
    import json

    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent                      # popen-gwN's parent: the session's, shared by the workers
    folder, done = base / f"shared-{name}", base / f"shared-{name}.json"
    with open(base / f"shared-{name}.lock", "a+") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if done.exists():
            return json.loads(done.read_text())
        if folder.exists():                     # a build that failed in another worker: start again
            import shutil

            shutil.rmtree(folder)
        folder.mkdir()
        result = build(folder)
        done.write_text(json.dumps(result))
        return result


@pytest.fixture(scope="session")
def demo_ingested(tmp_path_factory):
    """A warehouse with the demo mission's generated inputs ingested (no batch run yet), built once per
    session for both workers (:func:`_shared_once`).

    Returns (warehouse root, config, list of run dates). Tests copy it before changing it."""
    def build(folder: Path) -> dict:
        from pipeline.demo import generate_inputs
        from pipeline.ingest.base import IngestOptions
        from pipeline.ingest.service import ingest_files
        from pipeline.warehouse import Warehouse

        import numpy as np

        cfg = _demo_cfg()
        root = folder / "wh"
        wh = Warehouse(root)
        inputs = generate_inputs(root / "demo_inputs", cfg)
        outcomes = ingest_files(wh, [str(p) for p in inputs.files], IngestOptions(satellite=cfg["mission"]["satellite"]))
        assert all(o.status == "accepted" for o in outcomes), [(o.name, o.reason) for o in outcomes]
        start = np.datetime64(cfg["mission"]["start_date"])
        return {"root": str(root), "dates": [str(start + np.timedelta64(k, "D")) for k in range(DEMO_DAYS)]}

    got = _shared_once(tmp_path_factory, "demo_ingested", build)
    return Path(got["root"]), _demo_cfg(), got["dates"]


@pytest.fixture(scope="session")
def demo_run(demo_ingested, tmp_path_factory):
    """A copy of ``demo_ingested`` with the daily batch run on its DEMO_DAYS dates (reports, products,
    releases written), built once per session for both workers (:func:`_shared_once`) and left
    read-only. Returns (warehouse root, config, dates); tests that change it take
    :func:`writable_copy`."""
    from pipeline import runner

    src, cfg, dates = demo_ingested

    def build(folder: Path) -> dict:
        root = writable_copy(src, folder / "wh")
        outcomes = runner.run_batch(root, dates, cfg)
        assert runner.exit_status(outcomes) == 0, [(o.date, o.stage, o.status, o.message) for o in outcomes
                                                   if o.status not in ("ok", "skipped")]
        _read_only(root)
        return {"root": str(root)}

    got = _shared_once(tmp_path_factory, "demo_run", build)
    return Path(got["root"]), cfg, dates


def snapshot(root, skip=("runs", "ingest_log", "catalog.duckdb", ".run.lock", ".write.lock", "reports")):
    """{relative path: bytes} of every table partition and product under a warehouse root."""
    from pathlib import Path

    out = {}
    root = Path(root)
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root)
        if p.is_file() and rel.parts[0] not in skip and not p.name.startswith(".") and rel.parts[0] != "demo_inputs":
            if p.name == "_checksums.json" and rel.parts[0] in skip:
                continue
            out[str(rel)] = p.read_bytes()
    return out


def _read_only(root: Path) -> None:
    """Files 0444 and folders 0555 under ``root`` (what the shared demo day promises its readers; root
    ignores mode bits, so tests that change a warehouse take :func:`writable_copy` instead)."""
    for dirpath, dirnames, filenames in os.walk(root):
        for f in filenames:
            p = Path(dirpath) / f
            if not p.is_symlink():
                os.chmod(p, 0o444)
        os.chmod(dirpath, 0o555)


def writable_copy(src: Path, dst: Path) -> Path:
    """A private, writable copy of a (read-only) fixture warehouse."""
    import shutil

    shutil.copytree(src, dst, copy_function=shutil.copyfile)
    for dirpath, _, _ in os.walk(dst):
        os.chmod(dirpath, 0o755)
    return dst


@pytest.fixture(scope="session")
def demo_day(demo_ingested, tmp_path_factory):
    """The demo's first day run once per test session (for both workers, :func:`_shared_once`) and left
    read-only, for the tests that only read an undisturbed batch (its pages, its release, the bytes a
    faulted or resumed run must reproduce). Returns (warehouse root, config, dates, stage outcomes,
    snapshot)."""
    import dataclasses

    from pipeline import runner

    src, cfg, dates = demo_ingested

    def build(folder: Path) -> dict:
        root = writable_copy(src, folder / "wh")
        outs = runner.run_batch(root, dates[:1], cfg)
        assert all(o.status != "failed" for o in outs), [(o.stage, o.message) for o in outs]
        _read_only(root)
        return {"root": str(root), "outs": [dataclasses.asdict(o) for o in outs]}

    got = _shared_once(tmp_path_factory, "demo_day", build)
    root = Path(got["root"])
    return root, cfg, dates, [runner.StageOutcome(**o) for o in got["outs"]], snapshot(root)


@pytest.fixture(scope="session")
def _airflow_db(tmp_path_factory) -> Path:
    """The Airflow metadata database (sqlite) migrated once per session for both workers
    (:func:`_shared_once`): ``airflow db migrate`` takes ~3.6 s, and four tests each ran it."""
    import subprocess
    import sys

    from ci import require_module

    require_module("airflow", "apache-airflow is not installed (dependency group 'airflow')")

    def build(folder: Path) -> dict:
        env = dict(os.environ, AIRFLOW_HOME=str(folder / "airflow"), AIRFLOW__CORE__LOAD_EXAMPLES="False")
        subprocess.run([str(Path(sys.executable).parent / "airflow"), "db", "migrate"], env=env, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, timeout=300)
        return {"db": str(folder / "airflow" / "airflow.db")}

    return Path(_shared_once(tmp_path_factory, "airflow_db", build)["db"])


@pytest.fixture
def airflow_env(_airflow_db, tmp_path):
    """``make(**variables) -> env``: the environment of an Airflow process (``dag.test()``) with its own
    ``AIRFLOW_HOME`` (``tmp_path/airflow``) holding a copy of the session's migrated database, the
    project's ``dags/``, no examples, and the given variables (e.g. ``RGTOPS_WAREHOUSE``)."""
    import shutil

    root = Path(__file__).resolve().parents[1]

    def make(**variables) -> dict:
        home = tmp_path / "airflow"
        home.mkdir(exist_ok=True)
        shutil.copyfile(_airflow_db, home / "airflow.db")
        env = dict(os.environ)
        env.update(AIRFLOW_HOME=str(home), AIRFLOW__CORE__LOAD_EXAMPLES="False",
                   AIRFLOW__CORE__DAGS_FOLDER=str(root / "dags"), AIRFLOW__CORE__UNIT_TEST_MODE="False",
                   PYTHONPATH=str(root))
        env.update({k: str(v) for k, v in variables.items()})
        return env

    return make
