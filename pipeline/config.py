"""Mission configuration: TOML files validated against the built-in demo mission's keys and types.

``pipeline/missions/demo.toml`` lists every key with its default. A mission file overrides any of
them; a key it names that the demo does not have, or a value of the wrong type, is refused with a
message naming ``section.key``. ``--set section.key=value`` (value parsed as TOML, bare words as
strings) overrides a key for one run. :func:`config_hash` is the sha256 of the canonical JSON of the
merged config, recorded in every run.
"""
from __future__ import annotations

import copy
import hashlib
import json
import re
import tomllib
from pathlib import Path

DEMO_PATH = Path(__file__).parent / "missions" / "demo.toml"


class ConfigError(ValueError):
    pass


# Spacecraft ids become parts of file and folder names (products/<date>/attitude_<id>_<date>.aem, the
# ``{satellite}`` warehouse of a backfill): a plain name only, never a path (no '/', no '..', no NUL).
SATELLITE_ID_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_+-]{0,63}(?:\.[A-Za-z0-9_+-]{1,63}){0,3}")


def _check_ids(cfg: dict, origin: str) -> None:
    m = cfg.get("mission", {})
    for where, v in [("mission.satellite", m.get("satellite"))] + \
            [(f"mission.satellites[{i}]", s) for i, s in enumerate(m.get("satellites") or [])]:
        if v is not None and not (isinstance(v, str) and SATELLITE_ID_RE.fullmatch(v)):
            raise ConfigError(f"{origin}: {where} = {v!r} is not a plain spacecraft id "
                              "(letters, digits, _ + - and single dots; it becomes part of file names)")


def demo_defaults() -> dict:
    return tomllib.loads(DEMO_PATH.read_text())


def _parse_value(text: str):
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _check(section: str, key: str, value, default) -> object:
    where = f"{section}.{key}"
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true/false, got {value!r}")
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        try:
            value = float(value)
        except OverflowError:
            raise ConfigError(f"{where}: number too large, got {value!r}") from None
        if value != value or value in (float("inf"), float("-inf")):
            raise ConfigError(f"{where}: must be finite, got {value!r}")
    elif isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
    elif isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
    elif isinstance(default, list):
        if not isinstance(value, list):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
    return value


def merge(base: dict, override: dict, origin: str = "mission file") -> dict:
    out = copy.deepcopy(base)
    for section, values in override.items():
        if section not in out:
            raise ConfigError(f"{origin}: unknown section [{section}]; known: {', '.join(out)}")
        if not isinstance(values, dict):
            raise ConfigError(f"{origin}: [{section}] must be a table")
        for key, value in values.items():
            if key not in out[section]:
                raise ConfigError(f"{origin}: unknown key {section}.{key}; known in [{section}]: "
                                  f"{', '.join(out[section])}")
            out[section][key] = _check(section, key, value, out[section][key])
    _check_ids(out, origin)
    return out


def apply_sets(cfg: dict, sets: list[str] | None) -> dict:
    over: dict = {}
    for item in sets or []:
        if "=" not in item or "." not in item.split("=", 1)[0]:
            raise ConfigError(f"--set {item!r}: expected section.key=value")
        path, value = item.split("=", 1)
        section, key = path.strip().split(".", 1)
        over.setdefault(section, {})[key] = _parse_value(value.strip())
    return merge(cfg, over, origin="--set")


def load_mission(path: str | Path | None = None, sets: list[str] | None = None) -> dict:
    """The demo defaults, overridden by the mission file (if any), then by ``--set`` items."""
    cfg = demo_defaults()
    if path:
        p = Path(path)
        try:
            user = tomllib.loads(p.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ConfigError(f"mission file {p} not found") from None
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ConfigError(f"{p}: not valid TOML: {exc}") from None
        cfg = merge(cfg, user, origin=str(p))
    return apply_sets(cfg, sets)


def config_hash(cfg: dict) -> str:
    return hashlib.sha256(json.dumps(cfg, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def add_mission_options(p) -> None:
    """``--mission FILE`` and repeatable ``--set section.key=value`` on a CLI parser."""
    p.add_argument("--mission", metavar="FILE", help="mission config TOML (default: the built-in demo)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override one config key for this run (repeatable)")
