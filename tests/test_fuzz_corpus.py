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
