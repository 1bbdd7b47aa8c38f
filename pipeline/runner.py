"""The daily batch: the stage graph over dates — idempotent, resumable, locked, recorded.

Stage order (each a module of ``pipeline/stages/`` following ``pipeline/stages/base.py``)::

    nodes → orbit_fit → prediction → prediction_check → roll_profile → roll_polynomials → attitude → maneuver_plan
          → coverage → products → report

For every (date, stage) the runner computes a fingerprint: the stage's name and ``VERSION``, the
mission-config hash, and the sha256 of every warehouse file of the stage's ``INPUTS`` tables inside the
stage's input window (``INPUT_DAYS``, default the day before to the day after), plus the earliest
stored day of the tables in ``INPUT_EARLIEST`` (the ground-track grid's first node). ``REQUIRES``
(default: all ``INPUTS``) names the tables without which the stage cannot run: when the stage that
produces one of them failed or had no input for the date, the stage is recorded ``no_input``; the
``products`` and ``report`` stages require nothing, so they always run and show what went wrong. A stage whose last
recorded run has status ``ok`` with the same fingerprint, and whose outputs are still intact
(checksums match), is **skipped**; otherwise it runs and the ``runs`` row says why (first run, which
inputs changed, config changed, forced, previous run failed or was interrupted). Since stage writes
are atomic and deterministic, a run killed at any point and started again produces the same bytes as
an uninterrupted one.

Only one batch runs on a warehouse at a time (``.run.lock``, non-blocking: a second run stops with a
message naming the holder). A stage that raises is recorded ``failed`` with the exception text; the
stages that depend on its outputs then report ``no_input``; independent stages still run. The batch
exit status is 0 when every stage is ok/skipped, 3 when some products could not be made (partial,
no input or deferred), 1 when a stage failed.

**Earlier days must be final (the result does not depend on the order dates run in).** Some stages
read partitions of earlier days that other stages (or themselves) make: ``attitude`` the previous day's
``attitude_quaternions``, ``nodes`` the predictions of the two days before, ``coverage`` the
previous day's ``coverage_crossings``, ``report`` the ground-track error of 30 days and yesterday's
prediction. Before a stage runs (or is skipped), :func:`pending_earlier_days` checks, for every
earlier day P of every such input in the stage's window (days before ``mission.start_date`` excepted:
nothing exists before the first batch), that the producing stage's last record for P ended ``ok``,
``partial`` or ``no_input`` *and is current* (same mission config, same input fingerprint as now).
Otherwise the stage is recorded ``deferred``, naming the day and stage it waits for, writes nothing,
and the same-day stages that read its outputs are ``deferred`` too; running it again once the earlier
day is done runs it (``previous run ended deferred``). Airflow's ``stage_task`` raises on ``deferred``
so the task is retried. A stage never silently starts from "no previous day" because an earlier day
was merely not run yet. With ``stages=`` (``rgtops run --stage``) only the stages named are waited for.
And since every earlier-day partition a stage reads is inside its ``INPUT_DAYS`` window, an earlier
day that changes after a later day ran changes the later day's fingerprint: the later day re-runs.
"""
from __future__ import annotations

import contextlib
import dataclasses
import datetime as dt
import fcntl
import hashlib
import importlib
import json
import os
import sys
import time
import traceback
import uuid
from pathlib import Path

import pyarrow as pa

from pipeline import config as cfgmod
from pipeline.stages.base import StageContext, StageResult
from pipeline.warehouse import CorruptPartitionError, Warehouse
from schemas import base as schemas

# The order the batch takes them in (and the DAG's chain). ``nodes`` and ``coverage`` (the flown track:
# they read no table of the pointing chain) come after ``maneuver_plan``: with two stage jobs they fill
# the batch process's wait while the worker's plan is still running, instead of delaying the chain
# that the plan runs beside (``_run_date``).
STAGES = ["orbit_fit", "prediction", "prediction_check", "roll_profile", "roll_polynomials", "attitude",
          "maneuver_plan", "nodes", "coverage", "products", "report"]
DEFAULT_INPUT_DAYS = (-1, 1)


class RunLockedError(RuntimeError):
    pass


@dataclasses.dataclass
class StageOutcome:
    stage: str
    date: str
    status: str
    reason: str
    message: str
    duration_s: float
    rows: int = 0
    cpu_s: float | None = None       # CPU seconds of the stage's own process (its worker's, when forked)


def available_stages() -> list:
    mods = []
    for name in STAGES:
        try:
            mods.append(importlib.import_module(f"pipeline.stages.{name}"))
        except ModuleNotFoundError as exc:
            if exc.name != f"pipeline.stages.{name}":
                raise
    return mods


def _shift(date: str, days: int) -> str:
    return (dt.date.fromisoformat(date) + dt.timedelta(days=days)).isoformat()


def input_window(stage, table: str) -> tuple[int, int]:
    """(first, last) day offsets from the run date of the ``table`` partitions ``stage`` reads
    (``INPUT_DAYS``, default :data:`DEFAULT_INPUT_DAYS`), inclusive."""
    return tuple(getattr(stage, "INPUT_DAYS", {}).get(table, DEFAULT_INPUT_DAYS))


def stage_inputs(wh: Warehouse, stage, date: str, sums_cache: dict | None = None) -> list[tuple[str, str, str]]:
    """[(table, file relative to the table folder, sha256)] the stage reads for ``date``
    (``sums_cache``: {table: recorded checksums}, to share one read of them between many dates)."""
    out = []
    for table in stage.INPUTS:
        spec = schemas.get(table)
        if sums_cache is None:
            sums = wh._recorded(table)
        else:
            if table not in sums_cache:
                sums_cache[table] = wh._recorded(table)
            sums = sums_cache[table]
        if spec.partition == "date":
            a, b = input_window(stage, table)
            wanted = {f"date={_shift(date, k)}" for k in range(a, b + 1)}
            if table in getattr(stage, "INPUT_EARLIEST", ()) and sums:   # e.g. the grid's first node
                wanted.add(min(k.split("/")[0] for k in sums))
            items = [(k, v) for k, v in sums.items() if k.split("/")[0] in wanted]
        else:
            items = list(sums.items())
        out.extend((table, k, v) for k, v in sorted(items))
    return out


def fingerprint(stage, inputs, config_sha: str) -> str:
    h = hashlib.sha256()
    h.update(f"{stage.NAME}:{getattr(stage, 'VERSION', 1)}:{config_sha}\n".encode())
    for row in inputs:
        h.update(("\t".join(row) + "\n").encode())
    return h.hexdigest()


def _last_run(wh: Warehouse, stage: str, date: str, satellite: str) -> dict | None:
    """The stage's own runs record of ``date`` (its ``stage-<name>`` part only), or None when there is
    none — or when it fails its checksum: a record renamed into place but killed before its checksum was
    recorded (or damaged) means "no trusted previous run", so the stage runs again and rewrites it."""
    path = wh.partition_path("runs", date, part=f"stage-{stage}")
    if not path.exists():
        return None
    try:
        rows = wh.read_file("runs", path).to_pylist()
    except CorruptPartitionError:
        return None
    rows = [r for r in rows if r["stage"] == stage and r["satellite"] == satellite]
    return rows[-1] if rows else None


FINAL_STATUSES = ("ok", "partial", "no_input")   # an earlier day whose producer ended so is final


def producers() -> dict[str, object]:
    """{table: the stage module that writes it} (ingested tables have none)."""
    return {t: m for m in available_stages() for t in m.OUTPUTS}


def first_batch_date(cfg: dict) -> str:
    """The mission's first daily batch (``mission.start_date``): no stage waits for a day before it."""
    return str(cfg["mission"]["start_date"])[:10]


def _not_final(wh: Warehouse, producer, day: str, satellite: str, config_sha: str, sums_cache: dict) -> str | None:
    """None when ``producer``'s partitions of ``day`` are final, else why not (module docstring)."""
    rec = _last_run(wh, producer.NAME, day, satellite)
    if rec is None:
        return "has not run"
    if rec["status"] not in FINAL_STATUSES:
        return f"ended {rec['status']}"
    if rec["config_sha256"] != config_sha:
        return "ran with another mission config"
    if fingerprint(producer, stage_inputs(wh, producer, day, sums_cache), config_sha) != rec["inputs_sha256"]:
        return "is out of date: its inputs changed since it ran"
    return None


def pending_earlier_days(wh: Warehouse, stage, date: str, cfg: dict, satellite: str,
                         config_sha: str | None = None, wait_for: set[str] | None = None) -> list[str]:
    """What keeps the earlier-day partitions ``stage`` reads for ``date`` from being final, one text per
    (producing stage, day), latest day first; [] when they all are. An earlier day is every day of the
    stage's ``INPUT_DAYS`` window of a stage-made, date-partitioned input before ``date`` and not before
    :func:`first_batch_date`. ``wait_for``: names of the producing stages to wait for (None = all)."""
    config_sha = config_sha or cfgmod.config_hash(cfg)
    first = first_batch_date(cfg)
    made_by = producers()
    seen: dict[tuple[str, str], str] = {}
    sums_cache: dict = {}
    for table in stage.INPUTS:
        prod = made_by.get(table)
        if prod is None or schemas.get(table).partition != "date":
            continue
        if wait_for is not None and prod.NAME not in wait_for:
            continue
        a, b = input_window(stage, table)
        for k in range(min(b, -1), a - 1, -1):
            day = _shift(date, k)
            if day < first or (prod.NAME, day) in seen:
                continue
            why = _not_final(wh, prod, day, satellite, config_sha, sums_cache)
            seen[(prod.NAME, day)] = why and f"{prod.NAME} of {day} {why}"
    return sorted((v for v in seen.values() if v), key=lambda v: v.split(" of ")[1][:10], reverse=True)


def _outputs_intact(wh: Warehouse, stage, date: str) -> bool:
    for table in stage.OUTPUTS:
        try:
            for p in wh.files(table, [date] if schemas.get(table).partition == "date" else None):
                wh.verify_file(table, p)
        except CorruptPartitionError:
            return False
    return True


def _why(prev: dict | None, fp: str, inputs, config_sha: str, force: bool, intact: bool) -> str | None:
    """None when the stage can be skipped, else the reason it must run (what changed comes first)."""
    if force:
        return "forced (--force)"
    if prev is None:
        return "first run for this date"
    reasons = []
    if prev["config_sha256"] != config_sha:
        reasons.append("mission config changed")
    old = {(t, f): s for t, f, s in json.loads(prev["inputs_json"] or "[]")}
    new = {(t, f): s for t, f, s in inputs}
    changed = sorted({f"{t}/{f}" for (t, f) in set(old) | set(new) if old.get((t, f)) != new.get((t, f))})
    if changed:
        reasons.append("inputs changed: " + ", ".join(changed[:6]) + (" …" if len(changed) > 6 else ""))
    if prev["status"] != "ok":
        reasons.append(f"previous run ended {prev['status']}")
    if not intact:
        reasons.append("an output partition failed its checksum")
    if not reasons and prev["inputs_sha256"] != fp:
        reasons.append("stage version changed")
    return "; ".join(reasons) or None


def _record(wh: Warehouse, run_id: str, stage, date: str, satellite: str, result: StageResult, reason: str,
            inputs, fp: str, config_sha: str, started: float, ended: float) -> None:
    path = wh.partition_path("runs", date, part=f"stage-{stage.NAME}")
    try:                      # the stage's own earlier records (an untrusted record file is replaced)
        old = wh.read_file("runs", path).to_pylist() if path.exists() else []
    except CorruptPartitionError:
        old = []
    old = [r for r in old if r["stage"] == stage.NAME]
    row = dict(run_id=run_id, stage=stage.NAME, date=date, satellite=satellite, status=result.status,
               reason=reason, message=result.message, warnings_json=json.dumps(result.warnings),
               inputs_json=json.dumps([list(i) for i in inputs]), inputs_sha256=fp, config_sha256=config_sha,
               outputs_json=json.dumps(result.outputs), rows=int(result.rows),
               started_utc=dt.datetime.fromtimestamp(started, dt.timezone.utc),
               ended_utc=dt.datetime.fromtimestamp(ended, dt.timezone.utc), duration_s=ended - started)
    table = pa.Table.from_pylist(old + [row], schema=schemas.get("runs").schema)
    wh.write("runs", table, date=date, part=f"stage-{stage.NAME}", refresh=False)


@contextlib.contextmanager
def run_lock(wh: Warehouse, wait_s: float = 0.0):
    """Exclusive batch lock on the warehouse; ``wait_s`` > 0 waits for it (Airflow), else fails at once."""
    wh.root.mkdir(parents=True, exist_ok=True)
    path = wh.root / ".run.lock"
    fh = open(path, "a+")
    deadline = time.monotonic() + wait_s
    while True:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            break
        except BlockingIOError:
            if time.monotonic() < deadline:
                time.sleep(0.5)
                continue
            fh.seek(0)
            holder = fh.read().strip()
            fh.close()
            raise RunLockedError(f"another batch holds {path} ({holder or 'unknown holder'}); "
                                 "try again when it ends") from None
    fh.seek(0)
    fh.truncate()
    fh.write(f"pid {os.getpid()} since {dt.datetime.now(dt.timezone.utc).isoformat(timespec='seconds')}\n")
    fh.flush()
    gone = wh.sweep_temp_files()          # leftovers of a killed earlier run (we hold the batch lock)
    if gone:
        print(f"removed {len(gone)} temp file(s) left by an interrupted write", file=sys.stderr)
    try:
        yield
    finally:
        fcntl.flock(fh, fcntl.LOCK_UN)
        fh.close()


@dataclasses.dataclass
class _Due:
    """A stage of a date that must run (:func:`_prepare`): what its ``runs`` record needs."""
    stage: object
    date: str
    satellite: str
    reason: str
    inputs: list
    fp: str
    config_sha: str
    started: float
    blocked: list


def _prepare(wh: Warehouse, stage, date: str, cfg: dict, satellite: str, run_id: str, force: bool,
             failed_tables: set | None, deferred_tables: set | None, wait_for: set[str] | None):
    """The runner's decision for one stage and date: a finished :class:`StageOutcome` (skipped, or
    deferred and recorded) or a :class:`_Due` to run."""
    config_sha = cfgmod.config_hash(cfg)
    inputs = stage_inputs(wh, stage, date)
    fp = fingerprint(stage, inputs, config_sha)
    prev = _last_run(wh, stage.NAME, date, satellite)
    reason = _why(prev, fp, inputs, config_sha, force, _outputs_intact(wh, stage, date))
    started = time.time()
    pending = pending_earlier_days(wh, stage, date, cfg, satellite, config_sha, wait_for)
    same_day = sorted(set(stage.INPUTS) & (deferred_tables or set()))
    if pending or same_day:
        if pending:
            msg = (f"waits for earlier days: {'; '.join(pending[:3])}{' …' if len(pending) > 3 else ''} — run "
                   f"them first (days before mission.start_date {first_batch_date(cfg)} are not waited for)")
        else:
            msg = f"waits for this date's {', '.join(same_day)} (its stage was deferred)"
        result = StageResult("deferred", message=msg)
        ended = time.time()
        _record(wh, run_id, stage, date, satellite, result, reason or "inputs, config and outputs unchanged",
                inputs, fp, config_sha, started, ended)
        return StageOutcome(stage.NAME, date, "deferred", reason or "", msg, ended - started)
    if reason is None:
        return StageOutcome(stage.NAME, date, "skipped", "inputs, config and outputs unchanged", "", 0.0)
    blocked = sorted(set(getattr(stage, "REQUIRES", stage.INPUTS)) & (failed_tables or set()))
    return _Due(stage, date, satellite, reason, inputs, fp, config_sha, started, blocked)


def _execute(wh: Warehouse, cfg: dict, due: _Due) -> tuple[StageResult, float]:
    """Run a due stage (never raises: an exception is a ``failed`` result with its text). Returns the
    result and the CPU seconds it took in this process."""
    cpu = time.process_time()
    if due.blocked:
        return StageResult("no_input", message=f"upstream stage failed for {', '.join(due.blocked)}"), 0.0
    ctx = StageContext(date=due.date, config=cfg, warehouse=wh, satellite=due.satellite)
    try:
        result = due.stage.run(ctx)
    except Exception as exc:  # a stage failure is recorded, never a traceback on the console
        tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
        result = StageResult("failed", message=tb)
    return result, time.process_time() - cpu


def _finish(wh: Warehouse, run_id: str, due: _Due, result: StageResult, cpu_s: float | None,
            ended: float | None = None) -> StageOutcome:
    """Record a stage that ran (``ended``: when it ended, if not now — a worker's result is collected
    once the batch process is free)."""
    ended = time.time() if ended is None else ended
    _record(wh, run_id, due.stage, due.date, due.satellite, result, due.reason, due.inputs, due.fp,
            due.config_sha, due.started, ended)
    return StageOutcome(due.stage.NAME, due.date, result.status, due.reason, result.message, ended - due.started,
                        result.rows, cpu_s)


def run_stage(wh: Warehouse, stage, date: str, cfg: dict, satellite: str, run_id: str,
              force: bool = False, failed_tables: set | None = None, deferred_tables: set | None = None,
              wait_for: set[str] | None = None) -> StageOutcome:
    """Run (or skip, or defer) one stage for one date and record it. The one code path of CLI, tests and
    Airflow. ``deferred`` (nothing written) when an earlier day it reads is not final
    (:func:`pending_earlier_days`) or a same-day input's producer was deferred (``deferred_tables``)."""
    return _run_prepared(wh, cfg, run_id,
                         _prepare(wh, stage, date, cfg, satellite, run_id, force, failed_tables, deferred_tables,
                                  wait_for))


def _run_prepared(wh: Warehouse, cfg: dict, run_id: str, due) -> StageOutcome:
    """:func:`_prepare`'s decision carried out in this process: an outcome as it is, a due stage run
    and recorded."""
    if isinstance(due, StageOutcome):
        return due
    return _finish(wh, run_id, due, *_execute(wh, cfg, due))


# --- two stages of a date at once (stage_jobs > 1) ---------------------------------------------------

def _conflict(a, b) -> bool:
    """Whether two stages of one date must not overlap: one writes a table the other reads or writes
    (their declared ``INPUTS``/``OUTPUTS``), or either reads the whole day (``WHOLE_DAY``: ``products``,
    ``report``, which read what every earlier stage made — product files, ``runs`` records — so they run
    alone, after every stage before them)."""
    if getattr(a, "WHOLE_DAY", False) or getattr(b, "WHOLE_DAY", False):
        return True
    ia, oa, ib, ob = set(a.INPUTS), set(a.OUTPUTS), set(b.INPUTS), set(b.OUTPUTS)
    return bool(oa & ib or ob & ia or oa & ob)


def _leaves(mods: list) -> set[str]:
    """Stages whose outputs no later stage of the list reads except the day-summary stages: the ones a
    worker process may take (the batch process goes on with the chain that the others form)."""
    out = set()
    for i, m in enumerate(mods):
        if getattr(m, "WHOLE_DAY", False):
            continue
        later = [n for n in mods[i + 1:] if not getattr(n, "WHOLE_DAY", False)]
        if not any(set(m.OUTPUTS) & set(n.INPUTS) for n in later):
            out.add(m.NAME)
    return out


def default_stage_jobs() -> int:
    """``RGTOPS_STAGE_JOBS`` when set, else 2 on a machine with two or more cores, else 1."""
    env = os.environ.get("RGTOPS_STAGE_JOBS", "").strip()
    if env:
        try:
            n = int(env)
        except ValueError:
            raise ValueError(f"RGTOPS_STAGE_JOBS={env!r}: expected a positive integer") from None
        if n < 1:
            raise ValueError(f"RGTOPS_STAGE_JOBS={env!r}: expected a positive integer")
        return n
    return 2 if (os.cpu_count() or 1) >= 2 else 1


@dataclasses.dataclass
class _Worker:
    pid: int
    fd: int
    due: _Due


def _die_with_parent(parent: int) -> None:
    """A worker ends with the batch process (Linux PR_SET_PDEATHSIG): a killed batch leaves no stage
    writing behind the run lock; a batch started again redoes the stage (it was never recorded)."""
    try:
        import ctypes
        import signal

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)   # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:          # the parent died before the call above
        os._exit(1)


def fork_blocker() -> str | None:
    """Why this process must not fork a stage worker, or None. A forked child keeps the parent's memory
    but only the forking thread: a runtime whose own threads the child would need is left without them.
    The known case is a JVM in the process (JPype, e.g. Orekit in the test suite): a child whose Python
    objects are finalised calls into that JVM, which waits forever for its VM thread (seen: a worker
    hung in ``JVM_GC``). Then the stages run one at a time, with the same results."""
    jp = sys.modules.get("jpype")
    try:
        if jp is not None and jp.isJVMStarted():
            return "a JVM runs in this process (JPype)"
    except Exception:                   # noqa: BLE001 — a broken JPype: do not fork either
        return "JPype is loaded and its state is unknown"
    return None


def _spawn(wh: Warehouse, cfg: dict, due: _Due) -> _Worker:
    """Fork a worker that runs ``due`` and sends back its result, CPU seconds and end time as JSON on a
    pipe. Forked, not spawned: the imports, the compiled propagator and the caches are already in memory."""
    parent = os.getpid()
    r, w = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:                        # the worker: run, report, leave without the parent's atexit
        code = 0
        try:
            os.close(r)
            _die_with_parent(parent)
            result, cpu_s = _execute(wh, cfg, due)
            try:
                data = json.dumps([dataclasses.asdict(result), cpu_s, time.time()]).encode()
            except (TypeError, ValueError) as exc:    # a result JSON cannot carry: say so, keep the stage
                bad = StageResult("failed", message=f"stage result could not be sent back: {exc}")
                data = json.dumps([dataclasses.asdict(bad), cpu_s, time.time()]).encode()
            with os.fdopen(w, "wb") as fh:
                fh.write(data)
        except BaseException:           # noqa: BLE001 — nothing may escape a forked child
            code = 1
        finally:
            os._exit(code)
    os.close(w)
    return _Worker(pid, r, due)


def _reap(worker: _Worker) -> tuple[StageResult, float | None, float | None]:
    """Wait for a worker: (its result, its CPU s, when it ended), or a ``failed`` result naming how the
    worker ended."""
    chunks = []
    while True:
        b = os.read(worker.fd, 1 << 20)
        if not b:
            break
        chunks.append(b)
    os.close(worker.fd)
    _, status = os.waitpid(worker.pid, 0)
    try:
        res, cpu_s, ended = json.loads(b"".join(chunks))
        return StageResult(**res), cpu_s, ended
    except (ValueError, TypeError):     # no (complete) result came back
        how = (f"signal {os.WTERMSIG(status)}" if os.WIFSIGNALED(status)
               else f"exit status {os.WEXITSTATUS(status)}")
        return (StageResult("failed", message=f"the stage's worker process (pid {worker.pid}) ended ({how}) "
                                              "without a result"), None, None)


def _run_date(wh: Warehouse, mods: list, date: str, cfg: dict, satellite: str, run_id: str, force: bool,
              wait_for: set[str] | None, stage_jobs: int, progress) -> list[StageOutcome]:
    """One date's stages. With ``stage_jobs`` = 1 in order, one at a time. With more, the batch process
    still takes the stages in order, each once every earlier stage it conflicts with
    (:func:`_conflict`) is done, and hands a *leaf* stage (:func:`_leaves`: e.g. ``maneuver_plan``
    beside the pointing chain) that is ready to a forked worker, up to ``stage_jobs - 1`` at once. No
    two stages that overlap touch a common table, and each stage starts from the same files as in the
    serial order, so the tables, products and ``runs`` statuses are those of the serial run. Outcomes
    (and ``progress``) come in stage order."""
    failed: set[str] = set()
    deferred: set[str] = set()
    names = [m.NAME for m in mods]
    if stage_jobs > 1 and fork_blocker():
        stage_jobs = 1                  # the same results, one stage at a time (fork_blocker)
    leaves = _leaves(mods) if stage_jobs > 1 else set()
    done: dict[str, StageOutcome] = {}
    started: set[str] = set()
    workers: list[_Worker] = []
    emitted = 0

    def complete(out: StageOutcome, stage) -> None:
        nonlocal emitted
        if out.status in ("failed", "no_input"):
            failed.update(stage.OUTPUTS)
        if out.status == "deferred":
            deferred.update(stage.OUTPUTS)
        done[stage.NAME] = out
        while emitted < len(names) and names[emitted] in done:
            if progress:
                progress(done[names[emitted]])
            emitted += 1

    def ready(i: int) -> bool:
        return all(mods[j].NAME in done for j in range(i) if _conflict(mods[j], mods[i]))

    def reap(block: bool) -> None:
        """Record every worker that has finished (``block``: wait for at least one)."""
        import select

        fds = {w.fd: w for w in workers}
        rd, _, _ = select.select(list(fds), [], [], None if block else 0.0)
        for fd in rd:
            w = fds[fd]
            workers.remove(w)
            result, cpu_s, ended = _reap(w)
            complete(_finish(wh, run_id, w.due, result, cpu_s, ended), w.due.stage)

    try:
        while len(done) < len(mods):
            if workers:
                reap(block=False)
            if len(done) == len(mods):
                break
            cand = [i for i, m in enumerate(mods) if m.NAME not in started and ready(i)]
            if not cand:
                if not workers:         # cannot happen: the first stage not started waits only for workers
                    raise RuntimeError(f"stage schedule of {date} stuck: {sorted(set(names) - set(done))} not done")
                reap(block=True)
                continue
            i = cand[0]
            # a leaf that is ready beside the stage taken here goes to a worker (if one is free); being
            # ready, it conflicts with no stage that is not done (this one and the workers' included)
            for k in cand[1:]:
                if len(workers) >= stage_jobs - 1:
                    break
                if mods[k].NAME not in leaves:
                    continue
                due = _prepare(wh, mods[k], date, cfg, satellite, run_id, force, failed, deferred, wait_for)
                started.add(mods[k].NAME)
                if isinstance(due, _Due) and not due.blocked:
                    workers.append(_spawn(wh, cfg, due))
                else:                   # skipped, deferred or blocked: nothing to run, no fork
                    complete(_run_prepared(wh, cfg, run_id, due), mods[k])
            stage = mods[i]
            started.add(stage.NAME)
            complete(run_stage(wh, stage, date, cfg, satellite, run_id, force, failed, deferred, wait_for), stage)
        while workers:
            reap(block=True)
    finally:                            # an exception here (e.g. KeyboardInterrupt): no worker outlives it
        import signal

        for w in workers:
            with contextlib.suppress(OSError):
                os.kill(w.pid, signal.SIGKILL)
                os.waitpid(w.pid, 0)
                os.close(w.fd)
    return [done[n] for n in names]


def dates_between(first: str, last: str | None) -> list[str]:
    d0 = dt.date.fromisoformat(first)
    d1 = dt.date.fromisoformat(last) if last else d0
    if d1 < d0:
        raise ValueError(f"--through {last} is before --date {first}")
    return [(d0 + dt.timedelta(days=k)).isoformat() for k in range((d1 - d0).days + 1)]


def run_batch(warehouse: str | Path, dates: list[str], cfg: dict, *, force: bool = False,
              stages: list[str] | None = None, progress=None, lock_wait_s: float = 0.0,
              stage_jobs: int | None = None) -> list[StageOutcome]:
    """Run the stage graph for each date in order, under the warehouse run lock (``lock_wait_s`` > 0
    waits that long for it, as Airflow retries do). ``stage_jobs``: processes for one date's stages
    (:func:`_run_date`; None = :func:`default_stage_jobs`, 1 = strictly one after the other)."""
    wh = Warehouse(warehouse, auto_refresh=False)  # the catalog is rebuilt once per date below
    satellite = cfg["mission"]["satellite"]
    run_id = uuid.uuid4().hex[:12]
    mods = [m for m in available_stages() if stages is None or m.NAME in stages]
    wait_for = None if stages is None else {m.NAME for m in mods}
    outcomes: list[StageOutcome] = []
    jobs = default_stage_jobs() if stage_jobs is None else int(stage_jobs)
    if jobs < 1:
        raise ValueError(f"stage_jobs {stage_jobs}: expected a positive number of processes")
    with run_lock(wh, wait_s=lock_wait_s):
        for date in dates:
            outcomes.extend(_run_date(wh, mods, date, cfg, satellite, run_id, force, wait_for, jobs, progress))
            wh.refresh_catalog()
    return outcomes


def mission_satellites(cfg: dict) -> list[str]:
    """The spacecraft of a mission: ``[mission] satellites`` (a constellation), else ``satellite``."""
    return list(cfg["mission"].get("satellites") or []) or [cfg["mission"]["satellite"]]


def satellite_warehouse(warehouse: str | Path, satellite: str) -> Path:
    """A satellite's warehouse: ``{satellite}`` in the path is replaced by its id. Stage outputs are
    partitioned by date only, so the satellites of a constellation each need their own warehouse."""
    return Path(str(warehouse).replace("{satellite}", satellite))


def _backfill_one(job) -> tuple[str, list[StageOutcome]]:
    warehouse, dates, cfg, satellite, force, stages, progress, lock_wait_s, stage_jobs = job
    cfg = json.loads(json.dumps(cfg))
    cfg["mission"]["satellite"] = satellite
    return satellite, run_batch(satellite_warehouse(warehouse, satellite), dates, cfg, force=force, stages=stages,
                                progress=progress, lock_wait_s=lock_wait_s, stage_jobs=stage_jobs)


def run_backfill(warehouse: str | Path, dates: list[str], cfg: dict, *, satellites: list[str] | None = None,
                 jobs: int = 1, force: bool = False, stages: list[str] | None = None, progress=None,
                 lock_wait_s: float = 0.0, stage_jobs: int | None = None) -> dict[str, list[StageOutcome]]:
    """A date range for every satellite: dates in order within each satellite (stages carry state from
    the previous day: attitude regimes, coverage to date), satellites in parallel over ``jobs``
    processes. More than one satellite needs ``{satellite}`` in ``warehouse``
    (:func:`satellite_warehouse`). ``stage_jobs`` as :func:`run_batch` (None: 1 when the satellites run
    in parallel, which already uses the cores). Returns {satellite: outcomes} in the satellites' order."""
    sats = satellites or mission_satellites(cfg)
    if len(sats) > 1 and "{satellite}" not in str(warehouse):
        raise ValueError(f"{len(sats)} satellites need one warehouse each: put {{satellite}} in the warehouse "
                         f"path (got {warehouse})")
    parallel = jobs > 1 and len(sats) > 1
    sj = stage_jobs if stage_jobs is not None else (1 if parallel else None)
    jobs_ = [(str(warehouse), list(dates), cfg, s, force, stages, progress, lock_wait_s, sj) for s in sats]
    if not parallel:
        return dict(_backfill_one(j) for j in jobs_)
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=min(jobs, len(sats)), mp_context=multiprocessing.get_context("spawn")) as ex:
        return dict(ex.map(_backfill_one, jobs_))


def exit_status(outcomes: list[StageOutcome]) -> int:
    statuses = {o.status for o in outcomes}
    if "failed" in statuses:
        return 1
    if statuses & {"partial", "no_input", "deferred"}:
        return 3
    return 0


def print_progress(out: StageOutcome, stream=None) -> None:
    stream = stream or sys.stderr
    mark = {"ok": "ok", "skipped": "--", "partial": "~~", "no_input": "..", "failed": "!!", "deferred": ">>"}.get(out.status, "??")
    line = f"[{mark}] {out.date} {out.stage:<17} {out.status:<9} {out.duration_s:6.2f} s  {out.message or out.reason}"
    stream.write(line[:200] + "\n")
    stream.flush()

