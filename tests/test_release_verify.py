"""Tamper evidence: ``rgtops verify DIR/release/DATE`` catches a single changed byte in any released file
and in any input its manifest names; a product failing verification never reaches the release folder."""
from __future__ import annotations

import json

import pytest

from conftest import writable_copy
from pipeline.cli import main
from pipeline.release import verify_release

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def released(demo_day, tmp_path_factory):
    # the tests flip bytes (and restore them): a private copy of the session's demo day
    src, cfg, dates = demo_day[:3]
    root = writable_copy(src, tmp_path_factory.mktemp("rel") / "wh")
    return root, root / "release" / dates[0]


def _flip(path, offset):
    data = bytearray(path.read_bytes())
    data[offset] ^= 0x01
    path.write_bytes(bytes(data))


def test_release_verifies_clean(released, capsys):
    root, rel = released
    manifest = json.loads((rel / "manifest.json").read_text())
    kinds = {f["kind"] for f in manifest["files"]}
    assert {"roll_load", "quaternion_load"} <= kinds, kinds
    assert all(f["inputs"] for f in manifest["files"]), "every product names the inputs it came from"
    assert main(["verify", str(rel)]) == 0
    print(capsys.readouterr().out)


def test_single_changed_byte_in_any_released_file_is_caught(released):
    root, rel = released
    manifest = json.loads((rel / "manifest.json").read_text())
    for entry in manifest["files"]:
        path = rel / entry["name"]
        original = path.read_bytes()
        for offset in (0, len(original) // 2, len(original) - 2):
            _flip(path, offset)
            ok, lines = verify_release(rel)
            path.write_bytes(original)
            assert not ok, f"{entry['name']} byte {offset} changed but verify passed"
    assert verify_release(rel)[0]


def test_single_changed_byte_in_a_named_input_is_caught(released):
    root, rel = released
    manifest = json.loads((rel / "manifest.json").read_text())
    named = {(i["table"], i["file"]) for f in manifest["files"] for i in f["inputs"]}
    assert named
    for table, file in sorted(named)[:6]:
        path = root / table / file
        original = path.read_bytes()
        _flip(path, len(original) // 2)
        ok, lines = verify_release(rel)
        path.write_bytes(original)
        assert not ok and any("changed" in ln or "checksum" in ln or "FAIL" in ln for ln in lines)
    assert verify_release(rel)[0]
