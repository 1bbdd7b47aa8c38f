"""Mutations of real input files and a bounded runner that classifies each parse outcome.

A mutation is a list of ``(op, args)`` steps applied in order to a seed's bytes (:func:`apply`), so the
same list can be drawn by hypothesis (:func:`mutation_steps`) or by a plain ``random.Random`` (atheris'
custom mutator, :func:`random_steps`). Ops (each models a real-world defect of a transferred file):

``truncate``   cut at a byte offset (partial download)       ``flip``      XOR one byte (bit rot)
``insert``     random bytes at an offset                      ``delete``    remove a byte range
``swap``       exchange two lines                            ``dup``       repeat a line elsewhere (duplicate epoch)
``reverse``    reverse a block of lines (reordered epochs)    ``drop``      remove a line
``number``     replace one numeric token with a huge/odd value (1e308, 9e999, 400 digits, -0, 0x10 ...)
``nan``        replace one numeric token with nan/inf         ``blank``     insert a blank/whitespace line
``latin1``     insert a latin-1 byte (é) in a line            ``utf16``     re-encode the whole file as UTF-16
``crlf``       LF → CRLF                                     ``bom``       prefix a UTF-8 BOM
``empty``      nothing at all                                ``nul``       insert a NUL byte

:func:`run_bounded` runs one input under a wall-clock limit (``SIGALRM``, so an endless loop in Python
code is interrupted and reported as a hang) and measures the peak memory traced by ``tracemalloc``
(Python objects and numpy buffers; pyarrow's own pool is not traced).
"""
from __future__ import annotations

import random
import re
import signal
import time
import tracemalloc
from dataclasses import dataclass

OPS = ("truncate", "flip", "insert", "delete", "swap", "dup", "reverse", "drop", "number", "nan", "blank",
       "latin1", "utf16", "crlf", "bom", "empty", "nul")
HUGE = (b"1e308", b"9e999", b"-1e400", b"1" * 400, b"123456789012345678901234567890", b"-0", b"0",
        b"4294967296", b"-9223372036854775809", b"0x10", b"1_000", b"+.e", b"99999999999999999999.9")
NANS = (b"nan", b"NaN", b"-nan", b"inf", b"-inf", b"Infinity", b"NAN")
_NUM_RE = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?")


class Hang(Exception):
    """An input took longer than the per-input time limit."""


def _lines(data: bytes) -> list[bytes]:
    return data.split(b"\n")


def apply(data: bytes, steps) -> bytes:
    """Apply ``[(op, a, b), ...]`` (``a``, ``b`` integers ≥ 0 taken modulo the sizes) to ``data``."""
    for op, a, b in steps:
        n = len(data)
        if op == "truncate":
            data = data[:a % (n + 1)]
        elif op == "flip" and n:
            i = a % n
            data = data[:i] + bytes([data[i] ^ (1 + b % 255)]) + data[i + 1:]
        elif op == "insert":
            i = a % (n + 1)
            rnd = random.Random(b)
            data = data[:i] + bytes(rnd.randrange(256) for _ in range(1 + b % 16)) + data[i:]
        elif op == "delete" and n:
            i = a % n
            data = data[:i] + data[i + 1 + b % 64:]
        elif op == "nul":
            i = a % (n + 1)
            data = data[:i] + b"\x00" + data[i:]
        elif op in ("swap", "dup", "reverse", "drop", "blank", "latin1"):
            ls = _lines(data)
            i, j = a % len(ls), b % len(ls)
            if op == "swap":
                ls[i], ls[j] = ls[j], ls[i]
            elif op == "dup":
                ls.insert(j, ls[i])
            elif op == "reverse":
                lo, hi = min(i, j), max(i, j)
                ls[lo:hi + 1] = ls[lo:hi + 1][::-1]
            elif op == "drop":
                del ls[i]
            elif op == "blank":
                ls.insert(i, b" \t " if b % 2 else b"")
            else:
                ln = ls[i]
                k = b % (len(ln) + 1)
                ls[i] = ln[:k] + b"\xe9" + ln[k:]
            data = b"\n".join(ls)
        elif op in ("number", "nan"):
            nums = list(_NUM_RE.finditer(data[:200_000]))
            if nums:
                m = nums[a % len(nums)]
                new = (HUGE if op == "number" else NANS)[b % len(HUGE if op == "number" else NANS)]
                data = data[:m.start()] + new + data[m.end():]
        elif op == "utf16":
            data = data.decode("latin-1").encode("utf-16")
        elif op == "crlf":
            data = data.replace(b"\r\n", b"\n").replace(b"\n", b"\r\n")
        elif op == "bom":
            data = b"\xef\xbb\xbf" + data
        elif op == "empty":
            data = b""
    return data


def mutation_steps():
    """A hypothesis strategy for 1-3 mutation steps (import-time hypothesis dependency kept here)."""
    from hypothesis import strategies as st

    # the whole-file ops (empty, utf16) are drawn less often: one example each suffices
    op = st.sampled_from(OPS[:-5] * 3 + OPS[-5:])
    step = st.tuples(op, st.integers(0, 2**31 - 1), st.integers(0, 2**31 - 1))
    return st.lists(step, min_size=1, max_size=3)


def random_steps(rnd: random.Random, k: int | None = None) -> list:
    return [(rnd.choice(OPS[:-5] * 3 + OPS[-5:]), rnd.randrange(2**31), rnd.randrange(2**31))
            for _ in range(k or rnd.randint(1, 3))]


@dataclass
class Outcome:
    status: str            # "ok" (valid parse) | "refused" (documented error)
    error: BaseException | None
    elapsed_s: float
    peak_bytes: int


def _alarm(signum, frame):
    raise Hang("time limit exceeded")


def run_bounded(check, data: bytes, time_limit_s: float, trace_memory: bool = True) -> Outcome:
    """Run ``check(data)`` (which returns normally or raises a documented error) within ``time_limit_s``.

    Returns an :class:`Outcome` with status ``ok``; a documented error must be caught by ``check`` and
    returned as ``("refused", exc)``. Any other exception propagates (the fuzz test then fails with the
    input shown by hypothesis); exceeding the time limit raises :class:`Hang`."""
    old = signal.signal(signal.SIGALRM, _alarm)
    base = 0
    if trace_memory:
        # started once and never stopped: tracemalloc.stop() racing with allocations in another thread
        # (xdist's execnet receiver) crashes CPython 3.11 with a segfault (seen in the suite); the peak is
        # taken above the memory already traced when the input starts. The fuzz tests share one xdist
        # worker (tests/conftest.py) so the tracing overhead stays there.
        if not tracemalloc.is_tracing():
            tracemalloc.start()
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
    t0 = time.perf_counter()
    signal.setitimer(signal.ITIMER_REAL, time_limit_s)
    try:
        res = check(data)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
        elapsed = time.perf_counter() - t0
        peak = 0
        if trace_memory:
            peak = max(0, tracemalloc.get_traced_memory()[1] - base)
    status, err = res if isinstance(res, tuple) else ("ok", None)
    if elapsed > time_limit_s:  # a C-level loop that ignored the alarm until it returned
        raise Hang(f"took {elapsed:.2f} s > {time_limit_s} s")
    return Outcome(status, err, elapsed, peak)


# ------------------------------------------------------------------------------------------ pytest glue
_SEEDS: dict = {}
STATS: dict = {}


def warm_seeds(target) -> list[tuple[str, bytes]]:
    """The target's seeds, each parsed once untraced (imports and numba compilation happen here, not
    inside the memory measurement)."""
    if target.name not in _SEEDS:
        seeds = target.seeds()
        for fname, d in seeds:
            target.check(d, fname)
        _SEEDS[target.name] = seeds
    return _SEEDS[target.name]


def check_one(target, fname: str, data: bytes) -> Outcome:
    """Run one input through the target with its time and memory bounds; record the outcome."""
    out = run_bounded(lambda d: target.check(d, fname), data, target.time_limit_s)
    limit = target.mem_limit(len(data))
    assert out.peak_bytes <= limit, (f"{target.name}: peak traced memory {out.peak_bytes / 2**20:.1f} MiB for a "
                                     f"{len(data)}-byte input exceeds {limit / 2**20:.1f} MiB")
    st = STATS.setdefault(target.name, {"ok": 0, "refused": 0, "max_s": 0.0, "max_mib": 0.0})
    st[out.status] += 1
    st["max_s"] = max(st["max_s"], out.elapsed_s)
    st["max_mib"] = max(st["max_mib"], out.peak_bytes / 2**20)
    return out


def fuzz_test(name: str, max_examples: int = 80):
    """A hypothesis test for ``TARGETS[name]``: seed choice x 1-3 mutation steps (x CRC repair for loads)."""
    import os
    from datetime import timedelta

    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    from fuzz.targets import TARGETS, recrc

    target = TARGETS[name]
    n = max(1, int(max_examples * float(os.environ.get("HYPOTHESIS_FUZZ_EXAMPLES", "1"))))

    @settings(max_examples=n, deadline=timedelta(seconds=3 * target.time_limit_s), derandomize=True,
              database=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(which=st.integers(0, 2**16), steps=mutation_steps(), fix_crc=st.booleans())
    def test(which, steps, fix_crc):
        seeds = warm_seeds(target)
        fname, base = seeds[which % len(seeds)]
        data = apply(base, steps)
        if fix_crc and target.extra.get("recrc"):
            data = recrc(data)
        check_one(target, fname, data)

    test.__name__ = f"test_fuzz_{name}"
    test.__doc__ = (f"{target.doc}: mutated real inputs give a valid parse or the documented error, within "
                    f"{target.time_limit_s} s and {target.mem_factor:.0f}x input + {48} MiB traced memory.")
    return test


def seeds_test(names: list[str]):
    """Unmutated seeds: the expected outcome (ok, or the refusal the format is recognised for)."""
    import pytest

    from fuzz.targets import TARGETS

    @pytest.mark.parametrize("name", names)
    def test_seeds_parse(name):
        t = TARGETS[name]
        outcomes = [check_one(t, fname, d) for fname, d in warm_seeds(t)]
        want = t.extra.get("seed_status", "ok")
        assert [o.status for o in outcomes] == [want] * len(outcomes), [str(o.error) for o in outcomes]
        print(f"{name}: {len(outcomes)} seeds {want}; slowest {max(o.elapsed_s for o in outcomes) * 1e3:.1f} ms")

    return test_seeds_parse


def print_stats(names) -> None:
    for n in names:
        s = STATS.get(n)
        if s:
            print(f"fuzz {n:<16} valid {s['ok']:4d}  refused {s['refused']:4d}  slowest {s['max_s'] * 1e3:7.1f} ms  "
                  f"peak {s['max_mib']:6.1f} MiB")
