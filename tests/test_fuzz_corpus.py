"""Replay of the fuzz corpus: every input that once crashed a reader (found by the hypothesis tests or by
``fuzz/run_atheris.py``) is kept in ``fuzz/corpus/<target>/`` and must now end as documented.

File names are ``<expected>--<what it found>--<seed file name>``: ``refused`` means the reader must reject
it with its documented error (the bug was a crash or a silently accepted NaN/inf/overflow), ``any`` means
a valid parse or the documented error (the bug was a crash on an input that may legitimately parse).
Atheris crash files (``crash-*``) are replayed as ``any``."""
from __future__ import annotations

from pathlib import Path

import pytest

from fuzz.harness import check_one
from fuzz.targets import TARGETS

CORPUS = Path(__file__).resolve().parents[1] / "fuzz" / "corpus"
CASES = sorted(p for p in CORPUS.glob("*/*") if p.is_file() and not p.name.startswith(".")
               and p.parent.name in TARGETS)


def _seed_name(p: Path) -> str:
    parts = p.name.split("--")
    return parts[2] if len(parts) >= 3 else (TARGETS[p.parent.name].extra.get("crash_name") or "input")


def test_corpus_is_present():
    assert len(CASES) >= 20, f"fuzz corpus missing under {CORPUS}"


@pytest.mark.parametrize("path", CASES, ids=[f"{p.parent.name}/{p.name[:60]}" for p in CASES])
def test_corpus_case(path):
    target = TARGETS[path.parent.name]
    expected = path.name.split("--")[0] if "--" in path.name else "any"
    out = check_one(target, _seed_name(path), path.read_bytes())
    print(f"{path.parent.name}/{path.name}: {out.status} {str(out.error or '')[:100]!r}")
    if expected == "refused":
        assert out.status == "refused", f"{path.name} was accepted; it must be refused"


def test_harness_catches_crashes_hangs_and_memory_blowups():
    """The fuzz oracle itself: an unexpected exception propagates, an endless loop is stopped by the
    per-input time limit, and an input-proportional blow-up beyond the stated factor fails."""
    import numpy as np

    from fuzz.harness import Hang, apply, run_bounded
    from fuzz.targets import Target

    def crash(data, name):
        raise TypeError("a parser bug")

    def spin(data, name):
        while True:
            pass

    def hog(data, name):
        np.ones(len(data) * 1000 // 8 + (64 << 17))  # 1000x the input + 64 MiB
        return ("ok", None)

    with pytest.raises(TypeError):
        check_one(Target("t_crash", lambda: [], crash), "x", b"abc")
    with pytest.raises(Hang):
        run_bounded(lambda d: spin(d, "x"), b"abc", 0.2)
    with pytest.raises(AssertionError, match="peak traced memory"):
        check_one(Target("t_hog", lambda: [], hog), "x", b"a" * 1000)
    # and the mutations do change the input
    d = b"1 2 3\n4 5 6\n7 8 9\n"
    assert apply(d, [("swap", 0, 2)]) == b"7 8 9\n4 5 6\n1 2 3\n"
    assert apply(d, [("nan", 4, 0)]) == b"1 2 3\n4 nan 6\n7 8 9\n"  # the 5th number token
    assert apply(d, [("crlf", 0, 0)]).count(b"\r\n") == 3 and apply(d, [("bom", 0, 0)])[:3] == b"\xef\xbb\xbf"
    assert apply(d, [("utf16", 0, 0)]).decode("utf-16") == d.decode()
