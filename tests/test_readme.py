"""The README is the user's manual: every mission-config key and every CLI verb is documented in it."""
from __future__ import annotations

from pathlib import Path

from pipeline import config as cfgmod
from pipeline.cli import COMMAND_MODULES

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")


def test_every_mission_key_is_documented():
    missing = [f"{sec}.{key}" for sec, keys in cfgmod.demo_defaults().items() for key in keys
               if f"{sec}.{key}" not in README]
    assert missing == [], f"mission keys not in README.md: {missing}"


def test_every_cli_verb_is_documented():
    missing = [v for v in COMMAND_MODULES if f"rgtops {v}" not in README]
    assert missing == [], f"CLI verbs not in README.md: {missing}"


def test_two_setup_commands_come_first():
    start = README.index("## Start here")
    block = README[start:README.index("```", README.index("```", start) + 3)]
    assert "make demo" in block and "make test" in block
