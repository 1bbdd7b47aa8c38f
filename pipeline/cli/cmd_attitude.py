"""``rgtops attitude --ephemeris FILE [--roll FILE] [--step-s 1] [--targets FILE] --format csv|aem``.

Command quaternions (GCRF → body, scalar last, DESIGN.md "Quaternions") at every ``--step-s`` over the
ephemeris span (any format ``rgtops ingest`` reads; states Hermite-interpolated to the grid). The roll
is the CSV that ``rgtops roll profile`` prints (``epoch_utc,roll_arcsec,target_lat_deg,target_lon_deg``;
an empty roll = no roll there), interpolated linearly to the attitude epochs; without ``--roll`` the
roll is zero. ``--targets`` adds targets of opportunity (request CSV of ``schemas/targets.py``); one
line per pass (accepted or refused, with the reason) goes to stderr.

csv columns (the contract): ``epoch_utc,q_x,q_y,q_z,q_w,roll_arcsec,yaw_deg,beta_prime_deg``.
``aem``: a CCSDS AEM KVN file (``[attitude] aem_version``). ``json``: the same rows plus pitch, regime,
mode and target name, with the regime changes and passes.
"""
from __future__ import annotations

import csv
import io
import sys

import numpy as np

from ops import timescales as ts
from pipeline.cli import UserError, warehouse_not_used
from pipeline.cli.output import add_format_option, emit_json, emit_rows, resolve_format
from pipeline.config import ConfigError, add_mission_options, load_mission

CSV_COLUMNS = ["epoch_utc", "q_x", "q_y", "q_z", "q_w", "roll_arcsec", "yaw_deg", "beta_prime_deg"]
ROLL_COLUMNS = ["epoch_utc", "roll_arcsec", "target_lat_deg", "target_lon_deg"]


def register(sub, common) -> None:
    p = sub.add_parser("attitude", parents=[common], help="command quaternions (GCRF to body) with yaw regimes")
    p.add_argument("--ephemeris", required=True, metavar="FILE", help="ephemeris file (SP3, OEM, CPF, CSV)")
    p.add_argument("--satellite", default=None, help="object of a multi-object ephemeris file")
    p.add_argument("--roll", metavar="FILE", help="roll profile CSV as printed by `rgtops roll profile`")
    p.add_argument("--step-s", type=float, default=None, help="attitude step in s (default [attitude] step_s = 1)")
    p.add_argument("--targets", metavar="FILE", help="target-of-opportunity request CSV")
    add_mission_options(p)
    add_format_option(p, choices=("csv", "aem", "json", "table"))
    warehouse_not_used(p)
    p.set_defaults(func=run)


def read_roll_csv(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(TT s, roll arcsec with NaN where empty) from a `rgtops roll profile` CSV; UserError naming file:line."""
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise UserError(f"{path}: cannot read: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise UserError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start}); expected a roll profile CSV") from None
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or [c.strip() for c in rows[0]] != ROLL_COLUMNS:
        raise UserError(f"{path}:1: header must be {','.join(ROLL_COLUMNS)}")
    labels, roll = [], []
    for i, row in enumerate(rows[1:], start=2):
        if not row or not "".join(row).strip():
            continue
        if len(row) != len(ROLL_COLUMNS):
            raise UserError(f"{path}:{i}: {len(row)} fields, expected {len(ROLL_COLUMNS)}")
        try:
            labels.append(ts.parse_iso(row[0]))
        except ValueError as exc:
            raise UserError(f"{path}:{i}: {exc}") from None
        txt = row[1].strip()
        try:
            x = float(txt) if txt else np.nan
        except ValueError:
            raise UserError(f"{path}:{i}: roll_arcsec {txt!r} is not a number") from None
        roll.append(x)
    if not labels:
        raise UserError(f"{path}: no roll rows")
    t = ts.utc_to_tt_s(np.array(labels, dtype="datetime64[ns]"))
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0)) + 3
        raise UserError(f"{path}:{k}: epochs must increase")
    return t, np.array(roll, float)


def run(args) -> int:
    from pipeline.ingest.base import IngestError
    from pipeline.ingest.service import read_ephemeris_file
    from pipeline.stages import attitude as stage

    try:
        cfg = load_mission(args.mission, args.sets)
    except (ConfigError, OSError) as exc:
        raise UserError(str(exc)) from None
    step = float(args.step_s if args.step_s is not None else cfg["attitude"]["step_s"])
    if not step > 0:
        raise UserError("--step-s must be positive")
    try:
        eph = read_ephemeris_file(args.ephemeris, args.satellite)
    except (IngestError, ValueError, OSError) as exc:
        raise UserError(str(exc)) from None
    if len(eph) < 6:
        raise UserError(f"{args.ephemeris}: {len(eph)} states; at least 6 are needed for interpolation")
    grid = stage.attitude_grid(eph.t_tt_s, step)
    r, v = stage.states_on_grid(eph.t_tt_s, eph.r_gcrf_m, eph.v_gcrf_mps, grid)
    if args.roll:
        t_roll, roll_as = read_roll_csv(args.roll)
        roll = stage.roll_on_grid(t_roll, roll_as, grid)
    else:
        roll = np.zeros(grid.size)
    targets = []
    if args.targets:
        from pipeline.ingest.targets import read_targets_file

        try:
            targets, _ = read_targets_file(args.targets)
        except IngestError as exc:
            raise UserError(str(exc)) from None
    try:
        att = stage.attitude_for_config(grid, r, v, roll, cfg, targets)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    for p in att.passes:
        tca = ts.format_iso_utc(ts.tt_s_to_utc(np.array([p.tca_tt_s])), 3)[0]
        state = "accepted" if p.accepted else f"refused: {p.reason}"
        print(f"target {p.name}: closest approach {tca}, roll {p.roll_at_tca_deg:+.4f} deg, "
              f"elevation {p.elevation_deg:.2f} deg, {state}", file=sys.stderr)
    fmt = resolve_format(args.format)
    labels = ts.tt_s_to_utc(att.t_tt_s)
    if fmt == "aem":
        from products.ccsds.aem import write_aem

        sys.stdout.write(write_aem(labels, att.q, object_name=cfg["mission"]["name"], object_id=eph.object_id,
                                   version=cfg["attitude"]["aem_version"],
                                   comments=[f"rgtops attitude from {args.ephemeris}"]))
        return 0
    roll_as = att.roll_rad * stage.ARCSEC_PER_RAD
    if fmt == "json":
        rows = [{"epoch_utc": e, "q_x": q[0], "q_y": q[1], "q_z": q[2], "q_w": q[3], "roll_arcsec": ro,
                 "pitch_arcsec": pi, "yaw_deg": y, "beta_prime_deg": b, "regime": rg, "mode": md, "target_name": tn}
                for e, q, ro, pi, y, b, rg, md, tn in zip(ts.format_iso_utc(labels), att.q.tolist(), roll_as.tolist(),
                                                          (att.pitch_rad * stage.ARCSEC_PER_RAD).tolist(),
                                                          att.yaw_deg.tolist(), att.beta_prime_deg.tolist(),
                                                          att.regime, att.mode, att.target_name)]
        sw = [{"epoch_utc": ts.format_iso_utc(ts.tt_s_to_utc(np.array([s["epoch_tt_s"]])))[0], "from": s["from"],
               "to": s["to"], "beta_prime_deg": s["beta_prime_deg"]} for s in att.timeline.switches]
        passes = [dict(p.as_dict(), tca_utc=ts.format_iso_utc(ts.tt_s_to_utc(np.array([p.tca_tt_s])))[0])
                  for p in att.passes]
        emit_json({"rows": rows, "regime_changes": sw, "passes": passes})
        return 0
    if fmt == "csv":
        out = sys.stdout
        out.write(",".join(CSV_COLUMNS) + "\n")
        iso = [e + "Z" for e in np.datetime_as_string(np.asarray(labels).astype("datetime64[us]"), unit="us")]
        cols = [att.q[:, 0], att.q[:, 1], att.q[:, 2], att.q[:, 3], roll_as, att.yaw_deg, att.beta_prime_deg]
        lists = [c.tolist() for c in cols]
        buf = [",".join([e] + [repr(x) for x in vals]) for e, *vals in zip(iso, *lists)]
        out.write("\n".join(buf) + ("\n" if buf else ""))
        return 0
    emit_rows(CSV_COLUMNS, zip(labels, *[c.tolist() for c in (att.q[:, 0], att.q[:, 1], att.q[:, 2], att.q[:, 3],
                                                               roll_as, att.yaw_deg, att.beta_prime_deg)]), fmt)
    return 0
