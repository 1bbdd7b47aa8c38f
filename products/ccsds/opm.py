"""CCSDS Orbit Parameter Message, version 2.0, KVN (CCSDS 502.0-B-2, section 3), with maneuver blocks.

Writer :func:`write_opm` and parser :func:`parse_opm` round-trip (``parse_opm(write_opm(m)) == m`` to the
printed precision: 17 significant digits, i.e. float64 exact up to the km↔m scaling).

Layout written (units as the standard requires: km, km/s, kg, m², s)::

    CCSDS_OPM_VERS = 2.0
    CREATION_DATE = YYYY-MM-DDThh:mm:ss.ffffff
    ORIGINATOR = ...
    META_START / OBJECT_NAME / OBJECT_ID / CENTER_NAME = EARTH / REF_FRAME / TIME_SYSTEM = UTC / META_STOP
    EPOCH, X, Y, Z [km], X_DOT, Y_DOT, Z_DOT [km/s]                     (state vector)
    MASS [kg], SOLAR_RAD_AREA [m**2], SOLAR_RAD_COEFF, DRAG_AREA [m**2], DRAG_COEFF   (spacecraft)
    per maneuver: MAN_EPOCH_IGNITION, MAN_DURATION [s], MAN_DELTA_MASS [kg] (≤ 0, the standard's
    sign: mass decreases), MAN_REF_FRAME (RTN or TNW), MAN_DV_1..3 [km/s]

In memory (:class:`OPM`) everything is SI with unit-suffixed names (m, m/s, kg, s). The parser refuses
a missing mandatory keyword, a keyword out of place, an unknown keyword, a bad number or a bad unit,
with :class:`OPMError` naming the file and line.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ops.timescales import format_iso_utc, parse_iso


class OPMError(ValueError):
    def __init__(self, file: str | None, line: int, reason: str):
        self.file, self.line, self.reason = file, line, reason
        super().__init__(f"{file or 'opm'}:{line}: {reason}")


@dataclass
class OPMManeuver:
    epoch_ignition_utc: np.datetime64
    duration_s: float
    delta_mass_kg: float              # ≤ 0
    ref_frame: str                    # RTN | TNW
    dv_mps: tuple[float, float, float]
    comments: list[str] = field(default_factory=list)


@dataclass
class OPM:
    object_name: str
    object_id: str
    epoch_utc: np.datetime64
    r_m: tuple[float, float, float]
    v_mps: tuple[float, float, float]
    ref_frame: str = "GCRF"
    center_name: str = "EARTH"
    originator: str = "RGTOPS"
    creation_utc: np.datetime64 | None = None
    mass_kg: float | None = None
    solar_rad_area_m2: float | None = None
    solar_rad_coeff: float | None = None
    drag_area_m2: float | None = None
    drag_coeff: float | None = None
    maneuvers: list[OPMManeuver] = field(default_factory=list)
    comments: list[str] = field(default_factory=list)


def _t(label) -> str:
    return format_iso_utc(np.datetime64(label, "ns"), 6)[0][:-1]


def _n(x: float) -> str:
    return format(float(x), ".16e")


def write_opm(m: OPM) -> str:
    if m.ref_frame not in ("GCRF", "EME2000", "ICRF", "ITRF2000", "ITRF-93", "ITRF-97", "TEME", "TOD"):
        raise ValueError(f"OPM REF_FRAME {m.ref_frame!r} not supported")
    created = m.creation_utc if m.creation_utc is not None else m.epoch_utc
    L = ["CCSDS_OPM_VERS = 2.0"] + [f"COMMENT {c}" for c in m.comments]
    L += [f"CREATION_DATE = {_t(created)}", f"ORIGINATOR = {m.originator}", "",
          "META_START", f"OBJECT_NAME = {m.object_name}", f"OBJECT_ID = {m.object_id}",
          f"CENTER_NAME = {m.center_name}", f"REF_FRAME = {m.ref_frame}", "TIME_SYSTEM = UTC", "META_STOP", "",
          f"EPOCH = {_t(m.epoch_utc)}"]
    for k, x in zip(("X", "Y", "Z"), m.r_m):
        L.append(f"{k} = {_n(x / 1e3)} [km]")
    for k, x in zip(("X_DOT", "Y_DOT", "Z_DOT"), m.v_mps):
        L.append(f"{k} = {_n(x / 1e3)} [km/s]")
    sc = [("MASS", m.mass_kg, "kg"), ("SOLAR_RAD_AREA", m.solar_rad_area_m2, "m**2"),
          ("SOLAR_RAD_COEFF", m.solar_rad_coeff, None), ("DRAG_AREA", m.drag_area_m2, "m**2"),
          ("DRAG_COEFF", m.drag_coeff, None)]
    if m.maneuvers and m.mass_kg is None:
        raise ValueError("OPM: MASS is required when maneuvers are given")
    if any(v is not None for _, v, _u in sc):
        L.append("")
        for k, v, u in sc:
            if v is not None:
                L.append(f"{k} = {_n(v)}" + (f" [{u}]" if u else ""))
    for man in m.maneuvers:
        if man.ref_frame not in ("RTN", "TNW"):
            raise ValueError(f"MAN_REF_FRAME {man.ref_frame!r}: expected RTN or TNW")
        if man.delta_mass_kg > 0 or man.duration_s < 0:
            raise ValueError("MAN_DELTA_MASS must be <= 0 and MAN_DURATION >= 0")
        L.append("")
        L += [f"COMMENT {c}" for c in man.comments]
        L += [f"MAN_EPOCH_IGNITION = {_t(man.epoch_ignition_utc)}", f"MAN_DURATION = {_n(man.duration_s)} [s]",
              f"MAN_DELTA_MASS = {_n(man.delta_mass_kg)} [kg]", f"MAN_REF_FRAME = {man.ref_frame}"]
        for k, x in enumerate(man.dv_mps, start=1):
            L.append(f"MAN_DV_{k} = {_n(x / 1e3)} [km/s]")
    text = "\n".join(L) + "\n"
    if not text.isascii():
        raise ValueError("OPM text must be ASCII (a comment or name holds other characters)")
    return text


_KV = re.compile(r"^\s*([A-Z0-9_]+)\s*=\s*(.*?)\s*$")
_UNITS = {"X": "km", "Y": "km", "Z": "km", "X_DOT": "km/s", "Y_DOT": "km/s", "Z_DOT": "km/s", "MASS": "kg",
          "SOLAR_RAD_AREA": "m**2", "DRAG_AREA": "m**2", "MAN_DURATION": "s", "MAN_DELTA_MASS": "kg",
          "MAN_DV_1": "km/s", "MAN_DV_2": "km/s", "MAN_DV_3": "km/s"}
_HEADER = ("CCSDS_OPM_VERS", "CREATION_DATE", "ORIGINATOR", "MESSAGE_ID")
_META = ("OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "REF_FRAME_EPOCH", "TIME_SYSTEM")
_STATE = ("EPOCH", "X", "Y", "Z", "X_DOT", "Y_DOT", "Z_DOT")
_SC = ("MASS", "SOLAR_RAD_AREA", "SOLAR_RAD_COEFF", "DRAG_AREA", "DRAG_COEFF")
_MAN = ("MAN_EPOCH_IGNITION", "MAN_DURATION", "MAN_DELTA_MASS", "MAN_REF_FRAME", "MAN_DV_1", "MAN_DV_2", "MAN_DV_3")


def parse_opm(text: str | bytes, file: str | None = None) -> OPM:
    """Parse an OPM 2.0 KVN message (state vector, spacecraft parameters, maneuvers). SI out."""
    if isinstance(text, bytes):
        try:
            text = text.decode("ascii")
        except UnicodeDecodeError as exc:
            raise OPMError(file, 0, f"not ASCII text ({exc})") from None
    vals: dict[str, tuple[str, int]] = {}
    mans: list[dict] = []
    comments: list[str] = []
    pending: list[str] = []
    section = "header"
    for no, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("COMMENT"):
            pending.append(line[7:].strip())
            continue
        if line == "META_START":
            if section != "header":
                raise OPMError(file, no, "META_START out of place")
            section = "meta"
            comments += pending
            pending = []
            continue
        if line == "META_STOP":
            if section != "meta":
                raise OPMError(file, no, "META_STOP without META_START")
            section = "data"
            continue
        m = _KV.match(line)
        if not m:
            raise OPMError(file, no, f"expected 'KEYWORD = value', found {line[:50]!r}")
        key, val = m.groups()
        unit = None
        um = re.match(r"^(.*?)\s*\[([^\]]*)\]$", val)
        if um:
            val, unit = um.group(1), um.group(2)
        if key in _UNITS and unit is not None and unit != _UNITS[key]:
            raise OPMError(file, no, f"{key}: unit [{unit}], expected [{_UNITS[key]}]")
        allowed = {"header": _HEADER, "meta": _META, "data": _STATE + _SC + _MAN}[section]
        if key not in allowed:
            raise OPMError(file, no, f"keyword {key} not allowed in the {section} section"
                           + ("" if key in _HEADER + _META + _STATE + _SC + _MAN else " (unknown keyword)"))
        if key.startswith("MAN_"):
            if key == "MAN_EPOCH_IGNITION":
                mans.append({"_line": no, "_comments": pending})
                pending = []
            elif not mans or key in mans[-1]:
                raise OPMError(file, no, f"{key} outside a maneuver block (each starts with MAN_EPOCH_IGNITION)")
            mans[-1][key] = (val, no)
        else:
            if key in vals:
                raise OPMError(file, no, f"{key} given twice")
            vals[key] = (val, no)
    if section != "data":
        raise OPMError(file, 0, "no META_START/META_STOP metadata block")

    def need(key):
        if key not in vals:
            raise OPMError(file, 0, f"mandatory keyword {key} missing")
        return vals[key]

    def num(v):
        s, no = v
        try:
            x = float(s)
        except ValueError:
            raise OPMError(file, no, f"{s!r} is not a number") from None
        if not np.isfinite(x):
            raise OPMError(file, no, f"{s!r} is not finite")
        return x

    def tim(v):
        s, no = v
        try:
            return parse_iso(s)
        except ValueError as exc:
            raise OPMError(file, no, str(exc)) from None

    ver = need("CCSDS_OPM_VERS")
    if ver[0] not in ("2.0", "3.0"):
        raise OPMError(file, ver[1], f"CCSDS_OPM_VERS {ver[0]}: expected 2.0")
    if need("TIME_SYSTEM")[0] != "UTC":
        raise OPMError(file, vals["TIME_SYSTEM"][1], "only TIME_SYSTEM = UTC is supported")
    out = OPM(object_name=need("OBJECT_NAME")[0], object_id=need("OBJECT_ID")[0], epoch_utc=tim(need("EPOCH")),
              r_m=tuple(1e3 * num(need(k)) for k in ("X", "Y", "Z")),
              v_mps=tuple(1e3 * num(need(k)) for k in ("X_DOT", "Y_DOT", "Z_DOT")),
              ref_frame=need("REF_FRAME")[0], center_name=need("CENTER_NAME")[0],
              originator=need("ORIGINATOR")[0], creation_utc=tim(need("CREATION_DATE")), comments=comments)
    for k, attr in zip(_SC, ("mass_kg", "solar_rad_area_m2", "solar_rad_coeff", "drag_area_m2", "drag_coeff")):
        if k in vals:
            setattr(out, attr, num(vals[k]))
    for blk in mans:
        for k in _MAN:
            if k not in blk:
                raise OPMError(file, blk["_line"], f"maneuver block without {k}")
        frame = blk["MAN_REF_FRAME"][0]
        if frame not in ("RTN", "TNW"):
            raise OPMError(file, blk["MAN_REF_FRAME"][1], f"MAN_REF_FRAME {frame}: expected RTN or TNW")
        dm = num(blk["MAN_DELTA_MASS"])
        if dm > 0:
            raise OPMError(file, blk["MAN_DELTA_MASS"][1], "MAN_DELTA_MASS must be <= 0")
        out.maneuvers.append(OPMManeuver(tim(blk["MAN_EPOCH_IGNITION"]), num(blk["MAN_DURATION"]), dm, frame,
                                         tuple(1e3 * num(blk[f"MAN_DV_{k}"]) for k in (1, 2, 3)),
                                         blk["_comments"]))
    if out.maneuvers and out.mass_kg is None:
        raise OPMError(file, 0, "MASS is required when maneuvers are given")
    return out


def verify_product(path, warehouse, date: str) -> tuple[bool, str]:
    """products.verify hook: parse the OPM back and compare its maneuvers with the date's
    ``maneuver_plan`` burn rows (ignition to 1 µs, duration and ΔV to float precision, Δm = -fuel)."""
    from products.uplink.maneuver import plan_check_refusal, plan_rows_for_date

    try:
        m = parse_opm(path.read_bytes(), file=path.name)
    except ValueError as exc:
        return False, str(exc)
    rows = sorted(plan_rows_for_date(warehouse, date), key=lambda r: r["ignition_utc"])
    refusal = plan_check_refusal(rows)
    if refusal:
        return False, refusal
    if len(rows) != len(m.maneuvers):
        return False, f"{len(m.maneuvers)} maneuvers in the OPM, {len(rows)} burns in maneuver_plan"
    probs = []
    for k, (man, r) in enumerate(zip(m.maneuvers, rows), start=1):
        if abs(int((man.epoch_ignition_utc - r["ignition_utc"]) / np.timedelta64(1, "ns"))) > 1000:
            probs.append(f"maneuver {k}: ignition differs")
        if abs(man.duration_s - r["burn_s"]) > 1e-9 * max(1.0, r["burn_s"]):
            probs.append(f"maneuver {k}: duration {man.duration_s} != {r['burn_s']}")
        if abs(man.delta_mass_kg + r["fuel_kg"]) > 1e-12 * max(1.0, r["fuel_kg"]):
            probs.append(f"maneuver {k}: delta mass {man.delta_mass_kg} != -{r['fuel_kg']}")
        want = (r["dv_r_mps"], r["dv_t_mps"], r["dv_n_mps"])
        if any(abs(a - b) > 1e-12 for a, b in zip(man.dv_mps, want)):
            probs.append(f"maneuver {k}: dv {man.dv_mps} != {want}")
    return (not probs, "; ".join(probs) if probs else f"{len(rows)} maneuvers match maneuver_plan")
