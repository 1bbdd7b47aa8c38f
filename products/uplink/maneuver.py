"""Maneuver command load (``MANEUVER_COMMANDS``, schemas/uplink.py): writer, parser, verifier.

A plan's burns (dicts with the ``maneuver_plan`` column names: ``maneuver_id, ignition_utc, burn_s,
dv_r_mps, dv_t_mps, dv_n_mps, arg_lat_deg, fuel_kg``) become one record each, in ignition order, in the
generic uplink format of ``products/uplink/format.py`` (header, records, CRC-32/ISO-HDLC trailer).
:func:`verify_maneuver_load` re-parses a rendered load (which checks the CRC and every field's syntax)
and compares every record with the plan it came from.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from products.uplink.format import LoadHeader, format_utc, parse_load, write_load
from schemas.uplink import load_type

LOAD_TYPE = "MANEUVER_COMMANDS"


def _columns():
    return load_type(LOAD_TYPE).columns_for(0)


def _records(burns: list[dict], thrust_n: float) -> list[tuple]:
    recs = []
    order = sorted(range(len(burns)), key=lambda k: np.datetime64(burns[k]["ignition_utc"], "ns"))
    for n, k in enumerate(order, start=1):
        b = burns[k]
        recs.append((n, str(b["maneuver_id"]), np.datetime64(b["ignition_utc"], "ns"), float(b["burn_s"]), "RTN",
                     float(b["dv_r_mps"]), float(b["dv_t_mps"]), float(b["dv_n_mps"]), float(b["arg_lat_deg"]) % 360.0,
                     float(thrust_n), float(b["fuel_kg"])))
    return recs


def write_maneuver_load(mission: str, spacecraft: str, load_id: str, creation_utc, burns: list[dict],
                        thrust_n: float, valid_from_utc=None, valid_to_utc=None) -> str:
    """Render the load text. The validity window defaults to [first ignition, last ignition + duration]."""
    if not burns:
        raise ValueError("a maneuver command load needs at least one burn")
    recs = _records(burns, thrust_n)
    t0 = recs[0][2] if valid_from_utc is None else np.datetime64(valid_from_utc, "ns")
    t1 = (max(r[2] + np.timedelta64(int(round(r[3] * 1e9)), "ns") for r in recs)
          if valid_to_utc is None else np.datetime64(valid_to_utc, "ns"))
    hdr = LoadHeader(mission, spacecraft, LOAD_TYPE, load_id, np.datetime64(creation_utc, "ns"), t0, t1)
    return write_load(hdr, _columns(), recs)


@dataclass(frozen=True)
class ManeuverLoad:
    header: LoadHeader
    burns: list[dict]       # one dict per record, keys = the column names
    crc32: int


def parse_maneuver_load(text: str | bytes, file: str | None = None) -> ManeuverLoad:
    """Parse and check a maneuver load (raises ``products.uplink.format.LoadFormatError`` with the line)."""
    from products.uplink.format import LoadFormatError

    pl = parse_load(text, file)
    if pl.header.load_type != LOAD_TYPE:
        raise LoadFormatError(4, f"LOAD_TYPE {pl.header.load_type} is not {LOAD_TYPE}", file)
    names = [c.name for c in pl.columns]
    burns = [dict(zip(names, r)) for r in pl.records]
    for i, b in enumerate(burns):
        if b["burn"] != i + 1:
            raise LoadFormatError(11 + i, f"burn number {b['burn']} where {i + 1} was expected", file)
        if b["frame"] != "RTN":
            raise LoadFormatError(11 + i, f"frame {b['frame']!r}: expected RTN", file)
        if b["duration_s"] < 0 or b["fuel_kg"] < 0 or b["thrust_n"] <= 0:
            raise LoadFormatError(11 + i, "negative duration/fuel or non-positive thrust", file)
        if i and b["ignition_utc"] < burns[i - 1]["ignition_utc"]:
            raise LoadFormatError(11 + i, "ignitions are not in time order", file)
    return ManeuverLoad(pl.header, burns, pl.crc32)


def verify_maneuver_load(text: str | bytes, burns: list[dict], thrust_n: float) -> list[str]:
    """Problems found when the rendered load is parsed back and compared with the plan (empty = ok):
    ignition to 1 µs (the format's resolution), ΔV exactly (sci16 round-trips float64), duration and
    fuel to half the last printed decimal, argument of latitude to 5e-7°."""
    try:
        ld = parse_maneuver_load(text)
    except ValueError as exc:
        return [f"parse: {exc}"]
    want = _records(burns, thrust_n)
    if len(want) != len(ld.burns):
        return [f"{len(ld.burns)} records in the load, {len(want)} burns in the plan"]
    probs = []
    for w, g in zip(want, ld.burns):
        n = w[0]
        if w[1] != g["maneuver_id"]:
            probs.append(f"burn {n}: maneuver_id {g['maneuver_id']} != {w[1]}")
        if abs(int((g["ignition_utc"] - w[2]) / np.timedelta64(1, "ns"))) > 500:
            probs.append(f"burn {n}: ignition {format_utc(g['ignition_utc'])} != {format_utc(w[2])}")
        for k, name in ((5, "dv_r_mps"), (6, "dv_t_mps"), (7, "dv_n_mps")):
            if g[name] != w[k]:
                probs.append(f"burn {n}: {name} {g[name]!r} != {w[k]!r}")
        for k, name, tol in ((3, "duration_s", 5e-4), (8, "arg_lat_deg", 5e-7), (9, "thrust_n", 5e-5),
                             (10, "fuel_kg", 5e-7)):
            if abs(g[name] - w[k]) > tol * (1 + 1e-9):
                probs.append(f"burn {n}: {name} {g[name]!r} != {w[k]!r}")
    return probs


def plan_rows_for_date(warehouse, date: str) -> list[dict]:
    """The burn rows (``burn_index > 0``) of the ``maneuver_plan`` partition of ``date``, as load input."""
    rows = [r for r in warehouse.read("maneuver_plan", [date]).to_pylist() if (r["burn_index"] or 0) > 0]
    for r in rows:
        r["ignition_utc"] = np.datetime64(r["ignition_utc"].replace(tzinfo=None), "ns")
    return rows


def plan_check_refusal(rows: list[dict]) -> str | None:
    """Why a plan must not be released: a burn row whose propagation check (``ops.plan_verify``) failed."""
    bad = [r for r in rows if r.get("verified") is False]
    if not bad:
        return None
    r = bad[0]
    return (f"plan {r.get('plan_id')} failed its propagation check ({r.get('verification_status')}): "
            f"simulated offsets {r.get('sim_offset_min_m')}..{r.get('sim_offset_max_m')} m, band ±{r.get('band_m')} m")


def verify_product(path, warehouse, date: str) -> tuple[bool, str]:
    """products.verify hook: parse the load back and compare it with the date's ``maneuver_plan`` rows;
    a plan that failed its propagation check is refused, whatever the load's own consistency."""
    text = path.read_bytes()
    try:
        ld = parse_maneuver_load(text, file=path.name)
    except ValueError as exc:
        return False, str(exc)
    rows = plan_rows_for_date(warehouse, date)
    refusal = plan_check_refusal(rows)
    if refusal:
        return False, refusal
    thrust = ld.burns[0]["thrust_n"] if ld.burns else 0.0
    probs = verify_maneuver_load(text, rows, thrust)
    return (not probs, "; ".join(probs) if probs else f"{len(rows)} burns match maneuver_plan, CRC32 {ld.crc32:08x}")
