"""``rgtops propagate --initial STATE.json --duration-s N --step-s S [--force-model MODEL.json] --format csv|oem``.

STATE.json: ``{"epoch_utc": "...", "frame": "GCRF", "r_m": [x,y,z], "v_mps": [vx,vy,vz], "mass_kg": m,
"area_m2": A, "cd": Cd}`` (frame: any of ops.frames, default GCRF; mass/area/cd default 1000 kg, 1 m², 2.2).
MODEL.json: ops.propagator.ForceModel.from_dict (DESIGN.md); without it the default model (EGM2008 20×20,
no drag, no third bodies). Output: states at epoch + k·step (k = 0..floor(N/S), plus the end epoch if N is
not a multiple of S) in GCRF, csv columns ``epoch_utc,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps`` or a CCSDS OEM
(GCRF, UTC). Drag ``nrlmsise00`` with ``space_weather: "warehouse"`` reads the warehouse's
``space_weather`` table (the built-in CSSI history when no ``--warehouse`` is given and ``./warehouse``
is not a warehouse; a ``--warehouse`` given must be one).

Reference data: epochs past the IERS EOP table (``finals2000A``) or the leap-second table's expiry are
propagated with extrapolated Earth orientation and print ``rgtops: warning: EOP: ...`` lines
(:func:`pipeline.refdata.assess`); epochs before 1960 (no UTC definition in ERFA) are refused.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from pipeline.cli import UserError, is_warehouse, output_file, require_warehouse
from pipeline.cli.output import emit_rows

STATE_KEYS = {"epoch_utc", "frame", "r_m", "v_mps", "mass_kg", "area_m2", "cd", "drag_scale", "isp_s"}


def register(sub, common) -> None:
    p = sub.add_parser("propagate", parents=[common], help="numerical orbit propagation from a state")
    p.add_argument("--initial", required=True, metavar="STATE.json", help="initial state (JSON)")
    p.add_argument("--duration-s", type=float, required=True, help="span [s] (negative: backward)")
    p.add_argument("--step-s", type=float, required=True, help="output step [s]")
    p.add_argument("--force-model", metavar="MODEL.json", help="force model (JSON: gravity, drag, third_body; "
                   "the README's propagate section lists the keys; default EGM2008 20x20, no drag)")
    p.add_argument("--format", choices=("csv", "oem", "table", "json"), default="csv",
                   help="output format (default csv)")
    p.add_argument("--output", "-o", metavar="FILE", help="write to FILE instead of stdout")
    p.set_defaults(func=run)


def _read_json(path: str, what: str) -> dict:
    try:
        d = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise UserError(f"{what} {path}: file not found") from None
    except json.JSONDecodeError as exc:
        raise UserError(f"{what} {path}: line {exc.lineno}: invalid JSON ({exc.msg})") from None
    except UnicodeDecodeError as exc:
        raise UserError(f"{what} {path}: not UTF-8 text ({exc.reason} at byte {exc.start}); expected JSON") from None
    except OSError as exc:
        raise UserError(f"{what} {path}: cannot read: {exc.strerror}") from None
    if not isinstance(d, dict):
        raise UserError(f"{what} {path}: expected a JSON object")
    return d


def load_state(path: str):
    """STATE.json → (t0_tt_s, r_gcrf_m, v_gcrf_mps, Spacecraft)."""
    from ops import frames, timescales as ts
    from ops.propagator import Spacecraft

    d = _read_json(path, "initial state")
    bad = sorted(set(d) - STATE_KEYS)
    if bad:
        raise UserError(f"initial state {path}: unknown key {bad[0]} (valid: {', '.join(sorted(STATE_KEYS))})")
    for k in ("epoch_utc", "r_m", "v_mps"):
        if k not in d:
            raise UserError(f"initial state {path}: missing key {k}")
    for k, unit in (("r_m", "m"), ("v_mps", "m/s")):
        x = d[k]
        if not (isinstance(x, list) and len(x) == 3 and all(isinstance(c, (int, float)) and not isinstance(c, bool)
                                                           for c in x)):
            raise UserError(f"initial state {path}: {k} must be a list of 3 numbers [x, y, z] ({unit}), got {x!r}")
    try:
        lab = ts.parse_iso(str(d["epoch_utc"]))
        if lab < np.datetime64("1960-01-01"):
            raise ValueError(f"epoch_utc {d['epoch_utc']}: UTC before 1960 is not defined (ERFA); give a later epoch")
        t0 = float(ts.utc_to_tt_s(lab)[0])
        r = np.asarray(d["r_m"], dtype=float).reshape(3)
        v = np.asarray(d["v_mps"], dtype=float).reshape(3)
        frame = frames.canonical_frame(str(d.get("frame", "GCRF")))
        rg, vg = frames.transform_state(np.array([t0]), r[None], v[None], frame, "GCRF")
        sc = Spacecraft(float(d.get("mass_kg", 1000.0)), float(d.get("area_m2", 1.0)), float(d.get("cd", 2.2)),
                        float(d.get("drag_scale", 1.0)), d.get("isp_s"))
    except (ValueError, TypeError) as exc:
        raise UserError(f"initial state {path}: {exc}") from None
    if not (np.isfinite(rg).all() and np.isfinite(vg).all()) or np.linalg.norm(rg) < 6.0e6:
        raise UserError(f"initial state {path}: position must be finite and above the Earth's surface (|r| >= 6000 km)")
    if sc.mass_kg <= 0 or sc.area_m2 < 0 or sc.cd < 0:
        raise UserError(f"initial state {path}: mass_kg must be > 0, area_m2 and cd >= 0")
    return t0, rg[0], vg[0], sc


def output_epochs(t0: float, duration_s: float, step_s: float) -> np.ndarray:
    if step_s <= 0 or not np.isfinite(step_s):
        raise UserError("--step-s must be > 0")
    if not np.isfinite(duration_s):
        raise UserError("--duration-s must be finite")
    n = int(np.floor(abs(duration_s) / step_s + 1e-9))
    sgn = 1.0 if duration_s >= 0 else -1.0
    off = sgn * step_s * np.arange(n + 1)
    if abs(abs(off[-1]) - abs(duration_s)) > 1e-6:
        off = np.append(off, duration_s)
    return t0 + off


def _reference_data_warnings(t_tt_s: np.ndarray) -> None:
    """EOP / leap-second warnings for the propagated span (one ``rgtops: warning:`` line each)."""
    from ops import timescales as ts
    from pipeline import refdata

    lab = ts.tt_s_to_utc(np.array([float(np.min(t_tt_s)), float(np.max(t_tt_s))]))
    first = str(lab[0].astype("datetime64[D]"))
    span_days = float((lab[1] - lab[0]) / np.timedelta64(1, "D"))
    a = refdata.assess(first, {"eop": {"allow_stale": True}}, span_days=max(span_days, 0.0))
    for w in a.warnings:
        print(f"rgtops: warning: {w}", file=sys.stderr)


def run(args) -> int:
    from ops import timescales as ts
    from ops.propagator import ForceModel, propagate

    output_file(args.output, "--output")
    t0, r0, v0, sc = load_state(args.initial)
    try:
        force = ForceModel.from_dict(_read_json(args.force_model, "force model")) if args.force_model else ForceModel()
    except ValueError as exc:
        raise UserError(f"force model {args.force_model}: {exc}") from None
    sw = None
    if force.drag_model == "nrlmsise00" and not isinstance(force.space_weather, dict):
        from pipeline import spaceweather_io
        from pipeline.warehouse import Warehouse

        if args.warehouse_given:
            require_warehouse(args, "propagate with space_weather \"warehouse\"")
        wh = Warehouse(args.warehouse) if is_warehouse(args.warehouse) else None
        sw = spaceweather_io.series_from_config({"space_weather": "warehouse"}, wh)
    t_out = output_epochs(t0, args.duration_s, args.step_s)
    _reference_data_warnings(t_out)
    try:
        traj = propagate(t0, r0, v0, t_out, force, sc, space_weather=sw)
    except (ValueError, RuntimeError) as exc:
        raise UserError(f"propagation failed: {exc}") from None
    out = open(args.output, "w") if args.output else sys.stdout
    try:
        if args.format == "oem":
            from products.ccsds.oem import write_oem

            text = write_oem(None, "RGTOPS-PROPAGATED", "UNKNOWN", "GCRF", traj.t_tt_s, traj.r_m, traj.v_mps,
                             "UTC", comments=[f"rgtops propagate, force model {json.dumps(force.to_dict())}"])
            out.write(text)
        else:
            labels = ts.format_iso_utc(ts.tt_s_to_utc(traj.t_tt_s), 6)
            rows = [[lab, *map(float, r), *map(float, v)] for lab, r, v in zip(labels, traj.r_m, traj.v_mps)]
            emit_rows(["epoch_utc", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"], rows, args.format, out)
    finally:
        if args.output:
            out.close()
    if sw is not None and hasattr(sw, "status_note"):
        print(sw.status_note(), file=sys.stderr)
    return 0
