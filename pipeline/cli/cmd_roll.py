"""``rgtops roll profile | fit | onboard`` — the GLAS roll, its polynomial sets, the on-board study.

- ``rgtops roll profile --ephemeris FILE --reference FILE [--reference FILE ...] [--step-s 1]
  [--topography GRID.asc] --format csv`` — the roll (``ops.roll``) at every ``--step-s`` over the
  ephemeris span (any file ``rgtops ingest`` reads; states Hermite-interpolated) toward the reference
  track (any reference-track file ``rgtops ingest`` reads: rgtops CSV, ICESat-2 RGT KML; several files
  are joined in track-id order). csv columns (the contract): ``epoch_utc,roll_arcsec,target_lat_deg,
  target_lon_deg``; epochs whose status is not ``ok`` have empty roll and target. ``json`` adds
  ``target_h_m`` and ``status``.
- ``rgtops roll fit --profile FILE [--segment-s 4320 --order 7 | --adaptive --tolerance-arcsec T]
  [--load OUT] --format json`` — fits the profile CSV above (``ops.polyfit``): a list of segments, each
  ``segment, start_utc, end_utc, order, basis, n_samples, max_error_arcsec, rms_error_arcsec``. With
  ``--load`` the roll uplink load is written and verified from its parsed text against the profile
  (``products.uplink.roll``); the verification goes to stderr and a load over the tolerance exits 1.
- ``rgtops roll onboard [--spacing-s 10,60] [--hours 24]`` — the memo's on-board study on the memo's
  scenario (``ops.scenarios``: 1 km west at the equator, inclination 0.03° lower), or with
  ``--ephemeris CUR --reference-ephemeris REF`` on two orbit files (the reference's sub-satellite points
  at 1 s are the dense track, its argument of latitude indexes them): one row per (spacing, method)
  with ``spacing_s, method, max_error_arcsec, rms_error_arcsec, max_error_crossover_arcsec, n_epochs``.
"""
from __future__ import annotations

import csv
import io
import sys
from pathlib import Path

import numpy as np

from ops import timescales as ts
from pipeline.cli import UserError, warehouse_not_used, output_file
from pipeline.cli.output import add_format_option, emit_rows, resolve_format
from pipeline.config import ConfigError, add_mission_options, load_mission

PROFILE_COLUMNS = ["epoch_utc", "roll_arcsec", "target_lat_deg", "target_lon_deg"]
FIT_FIELDS = ["segment", "start_utc", "end_utc", "order", "basis", "n_samples", "max_error_arcsec",
              "rms_error_arcsec"]


def register(sub, common) -> None:
    p = sub.add_parser("roll", parents=[common], help="GLAS roll profile, polynomial sets, on-board study")
    rs = p.add_subparsers(dest="roll_command", metavar="SUBCOMMAND")
    pp = rs.add_parser("profile", parents=[common], help="roll toward a reference track (1 Hz truth)")
    pp.add_argument("--ephemeris", required=True, metavar="FILE", help="ephemeris file (SP3, OEM, CPF, CSV)")
    pp.add_argument("--satellite", default=None, help="object of a multi-object ephemeris file")
    pp.add_argument("--reference", required=True, action="append", metavar="FILE",
                    help="reference-track file (rgtops CSV, ICESat-2 KML); repeat for several")
    pp.add_argument("--step-s", type=float, default=None, help="profile step in s (default [pointing] step_s)")
    pp.add_argument("--topography", metavar="GRID", help="ESRI ASCII grid of heights above WGS84 (m)")
    add_mission_options(pp)
    add_format_option(pp)
    pp.set_defaults(func=run_profile)

    pf = rs.add_parser("fit", parents=[common], help="polynomial set from a profile CSV (+ uplink load)")
    pf.add_argument("--profile", required=True, metavar="FILE", help="CSV printed by `rgtops roll profile`")
    pf.add_argument("--segment-s", type=float, default=None, help="fixed scheme segment length (4320)")
    pf.add_argument("--order", type=int, default=None, help="fixed scheme order (7)")
    pf.add_argument("--adaptive", action="store_true", help="adaptive boundaries under the tolerance")
    pf.add_argument("--tolerance-arcsec", type=float, default=None, help="max deviation (5)")
    pf.add_argument("--basis", choices=("CHEBYSHEV", "POWER_TAU"), default=None)
    pf.add_argument("--method", choices=("minimax", "lsq"), default=None, help="fit norm (minimax)")
    pf.add_argument("--load", metavar="OUT", help="write the ROLL_POLYNOMIAL_SET load here (verified)")
    pf.add_argument("--spacecraft", default=None, help="SPACECRAFT of the load (default [mission] satellite)")
    add_mission_options(pf)
    add_format_option(pf, fallback="json")
    pf.set_defaults(func=run_fit)

    po = rs.add_parser("onboard", parents=[common], help="on-board sparse-track study (memo scenario)")
    po.add_argument("--ephemeris", metavar="FILE", help="current orbit (any ephemeris file); with "
                    "--reference-ephemeris instead of the built-in memo scenario")
    po.add_argument("--reference-ephemeris", metavar="FILE", help="reference orbit whose sub-satellite "
                    "points (h = 0) at 1 s are the dense track and whose argument of latitude indexes them")
    po.add_argument("--satellite", default=None, help="object of a multi-object ephemeris file")
    po.add_argument("--spacing-s", default="10,60", help="comma-separated sparse spacings in s (10,60)")
    po.add_argument("--hours", type=float, default=24.0, help="span of the study (24)")
    po.add_argument("--offset-west-m", type=float, default=None, help="memo scenario: equatorial offset (1000)")
    po.add_argument("--dinc-deg", type=float, default=None, help="memo scenario: inclination change (-0.03)")
    add_format_option(po)
    po.set_defaults(func=run_onboard)
    for q in (pp, pf, po):
        warehouse_not_used(q)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


def _config(args) -> dict:
    try:
        return load_mission(getattr(args, "mission", None), getattr(args, "sets", None))
    except ConfigError as exc:
        raise UserError(str(exc)) from None


def read_reference_files(paths: list[str]):
    """reference_track rows of every file (same parsers as ingest), concatenated."""
    import pyarrow as pa

    from pipeline.ingest.base import IngestError, IngestOptions
    from pipeline.ingest.service import parse_bytes

    tables = []
    for path in paths:
        p = Path(path)
        try:
            data = p.read_bytes()
        except OSError as exc:
            raise UserError(f"{path}: cannot read: {exc.strerror}") from None
        try:
            _, res = parse_bytes(data, p.name, str(p), IngestOptions())
        except IngestError as exc:
            raise UserError(str(exc).replace("\n", " ")) from None
        t = res.tables.get("reference_track")
        if t is None or t.num_rows == 0:
            raise UserError(f"{path}: holds no reference-track points")
        tables.append(t)
    return pa.concat_tables(tables, promote_options="default") if len(tables) > 1 else tables[0]


def run_profile(args) -> int:
    from ops.roll import roll_profile
    from pipeline.ingest.base import IngestError
    from pipeline.ingest.service import read_ephemeris_file
    from pipeline.stages.roll_profile import day_grid, states_on, track_points

    cfg = _config(args)
    step = float(args.step_s if args.step_s is not None else cfg["pointing"]["step_s"])
    if not step > 0:
        raise UserError("--step-s must be > 0")
    try:
        eph = read_ephemeris_file(args.ephemeris, args.satellite)
    except IngestError as exc:
        raise UserError(str(exc).replace("\n", " ")) from None
    except ValueError as exc:
        raise UserError(f"{args.ephemeris}: {exc}") from None
    if len(eph) < 6:
        raise UserError(f"{args.ephemeris}: {len(eph)} states; Hermite interpolation needs at least 6")
    topo = None
    tf = args.topography or cfg["pointing"]["topography_file"]
    if tf:
        from pipeline.topography import read_topography

        try:
            topo = read_topography(tf)
        except IngestError as exc:
            raise UserError(str(exc).replace("\n", " ")) from None
    ref = read_reference_files(args.reference)
    t_tab = eph.t_tt_s
    grid = day_grid(t_tab, step, float(t_tab[0]), float(t_tab[-1]) + 1e-6 + 1e-9)
    r, v = states_on(t_tab, eph.r_gcrf_m, eph.v_gcrf_mps, grid)
    try:
        xyz, _, _, _, tags = track_points(ref, (float(grid[0]), float(grid[-1])), topo)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    # the tags restrict the window's acquisition to the pass being flown; a track of another cycle
    # (no tag near the epochs) falls back to the nearest point (ops.roll.roll_profile)
    rp = roll_profile(grid, r, v, xyz, roll_limit_deg=float(cfg["pointing"]["roll_limit_deg"]), track_epoch_tt_s=tags)
    fmt = resolve_format(args.format)
    labels = ts.tt_s_to_utc(grid)
    names = rp.status_names
    if fmt == "json":
        cols = PROFILE_COLUMNS + ["target_h_m", "status"]
        rows = zip(labels, rp.roll_arcsec, rp.target_lat_deg, rp.target_lon_deg, rp.target_h_m, names)
    else:
        cols = PROFILE_COLUMNS
        rows = zip(labels, rp.roll_arcsec, rp.target_lat_deg, rp.target_lon_deg)
    emit_rows(cols, ([_nan_none(x) for x in row] for row in rows), fmt)
    n_bad = int(np.sum(rp.status != 0))
    if n_bad:
        counts = {n: int(np.sum(names == n)) for n in sorted(set(names)) if n != "ok"}
        print(f"rgtops roll profile: {n_bad} of {grid.size} epochs without a roll {counts}", file=sys.stderr)
    return 0


def _nan_none(x):
    if isinstance(x, (float, np.floating)) and not np.isfinite(x):
        return None
    return x


def read_profile_csv(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(TT s, roll arcsec with NaN where empty) from a `rgtops roll profile` CSV; UserError file:line."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or [c.strip() for c in rows[0]][:4] != PROFILE_COLUMNS:
        raise UserError(f"{path}:1: header must start with {','.join(PROFILE_COLUMNS)}")
    labels, roll = [], []
    for i, row in enumerate(rows[1:], start=2):
        if not row or not "".join(row).strip():
            continue
        if len(row) != len(rows[0]):
            raise UserError(f"{path}:{i}: {len(row)} fields, expected {len(rows[0])}")
        try:
            labels.append(ts.parse_iso(row[0]))
        except ValueError as exc:
            raise UserError(f"{path}:{i}: {exc}") from None
        s = row[1].strip()
        try:
            roll.append(float(s) if s else np.nan)
        except ValueError:
            raise UserError(f"{path}:{i}: roll_arcsec {s!r} is not a number") from None
    if len(labels) < 10:
        raise UserError(f"{path}: {len(labels)} epochs; a fit needs at least 10")
    t = ts.utc_to_tt_s(np.array(labels, dtype="datetime64[ns]"))
    if np.any(np.diff(t) <= 0):
        raise UserError(f"{path}: epochs must increase")
    return t, np.array(roll)


def run_fit(args) -> int:
    from ops import polyfit
    from products.uplink.roll import verify_roll_load, write_roll_load

    cfg = _config(args)
    pc = cfg["pointing"]
    if args.adaptive and (args.segment_s is not None or args.order is not None):
        raise UserError("--adaptive chooses the segments: do not combine it with --segment-s/--order")
    tol = float(args.tolerance_arcsec if args.tolerance_arcsec is not None else pc["tolerance_arcsec"])
    seg_s = float(args.segment_s if args.segment_s is not None else pc["segment_s"])
    order = int(args.order if args.order is not None else pc["order"])
    basis = args.basis or pc["basis"]
    method = args.method or pc["fit_method"]
    if tol <= 0 or seg_s <= 0 or not 0 <= order <= 31:
        raise UserError("--tolerance-arcsec and --segment-s must be > 0, --order in 0..31")
    output_file(args.load, "--load")
    if args.spacecraft and not args.load:
        raise UserError("--spacecraft names the SPACECRAFT of the load: give --load too")
    t, y = read_profile_csv(args.profile)
    step = float(np.median(np.diff(t)))
    t_end = float(t[-1] + step)
    try:
        if args.adaptive or pc["adaptive"] and args.segment_s is None and args.order is None:
            ok = np.isfinite(y)
            print(f"rgtops roll fit: adaptive fit of {int(ok.sum())} samples under {tol:g} arcsec "
                  "(orders 5..15; a day at 1 Hz takes about half a minute) ...", file=sys.stderr, flush=True)
            res = polyfit.fit_adaptive(t[ok], y[ok], tol, basis=basis, method=method, end_tt_s=t_end)
            segs = res.segments
            print(f"rgtops roll fit: adaptive order {res.order}, {len(segs)} segments, {res.n_coefficients} "
                  f"coefficients (by order: {res.tried})", file=sys.stderr)
        else:
            segs = polyfit.fit_fixed(t, y, float(t[0]), t_end, seg_s, order, basis, method)
    except ValueError as exc:
        raise UserError(f"fit: {exc}") from None
    rows = []
    for k, s in enumerate(segs):
        lab = ts.tt_s_to_utc(np.array([s.start_tt_s, s.end_tt_s]))
        rows.append([k, lab[0], lab[1], s.order, s.basis, s.n_samples, s.max_error_arcsec, s.rms_error_arcsec])
    rc = 0
    if args.load:
        created = np.datetime64(ts.tt_s_to_utc(np.array([t[0]]))[0], "D").astype("datetime64[ns]") \
            - np.timedelta64(1, "D")
        sat = args.spacecraft or cfg["mission"]["satellite"]
        day = str(np.datetime64(ts.tt_s_to_utc(np.array([t[0]]))[0], "D"))
        text = write_roll_load(segs, mission=cfg["mission"]["name"], spacecraft=sat,
                               load_id=f"ROLL-{sat}-{day}", creation_utc=created)
        ver = verify_roll_load(text, t, y, tol, file=Path(args.load).name)
        from pipeline.warehouse import atomic_write_bytes

        atomic_write_bytes(Path(args.load), text.encode("ascii"))
        print(f"rgtops roll fit: {args.load}: {ver.message()}", file=sys.stderr)
        rc = 0 if ver.released else 1
    fmt = resolve_format(args.format, fallback="json")
    emit_rows(FIT_FIELDS, rows, fmt)
    return rc


def run_onboard(args) -> int:
    from ops.onboard import onboard_study
    from ops.scenarios import glas_scenario

    try:
        spacings = [float(x) for x in args.spacing_s.split(",") if x.strip()]
    except ValueError:
        raise UserError(f"--spacing-s {args.spacing_s!r}: comma-separated seconds") from None
    if not spacings or any(s < 1 for s in spacings):
        raise UserError(f"--spacing-s {args.spacing_s}: values must be >= 1 s")
    if not 0.5 <= args.hours <= 48:
        raise UserError(f"--hours {args.hours:g}: expected a span in [0.5, 48] h")
    if bool(args.ephemeris) != bool(args.reference_ephemeris):
        raise UserError("--ephemeris and --reference-ephemeris go together")
    if args.ephemeris and (args.offset_west_m is not None or args.dinc_deg is not None):
        raise UserError("--offset-west-m/--dinc-deg shape the memo scenario; with --ephemeris files the "
                        "offset is the files' own")
    if args.satellite and not args.ephemeris:
        raise UserError("--satellite picks the object of --ephemeris files; the memo scenario has one")
    args.offset_west_m = 1000.0 if args.offset_west_m is None else args.offset_west_m
    args.dinc_deg = -0.03 if args.dinc_deg is None else args.dinc_deg
    if args.ephemeris:
        t, r, v, track, u_ref, u_cur, m, what = _onboard_from_files(args)
    else:
        cfg = load_mission()
        t0, _ = ts.utc_day_bounds_tt_s(cfg["mission"]["start_date"])
        o = cfg["orbit"]
        sc = glas_scenario(t0, args.hours * 3600.0, 1.0, altitude_m=o["altitude_km"] * 1e3,
                           inclination_deg=o["inclination_deg"], eccentricity=o["eccentricity"],
                           argp_deg=o["argp_deg"], offset_west_m=args.offset_west_m, dinc_deg=args.dinc_deg)
        t, r, v, track, u_ref, u_cur, m = (sc.t_tt_s, sc.r_cur_gcrf_m, sc.v_cur_gcrf_mps, sc.track_itrf_m,
                                           sc.track_arglat_rad, sc.cur_arglat_rad, sc.gcrf_to_itrf)
        what = (f"memo scenario ({sc.force}), {args.hours} h from {cfg['mission']['start_date']}, offset "
                f"{args.offset_west_m} m west, di {args.dinc_deg} deg")
    _, _, table = onboard_study(t, r, v, t, track, u_ref, u_cur, spacings, m)
    cols = ["spacing_s", "method", "max_error_arcsec", "rms_error_arcsec", "max_error_crossover_arcsec",
            "n_epochs"]
    emit_rows(cols, [[r.spacing_s, r.method, _nan_none(r.max_error_arcsec), _nan_none(r.rms_error_arcsec),
                      _nan_none(r.max_error_crossover_arcsec), r.n_epochs] for r in table],
              resolve_format(args.format))
    print(f"rgtops roll onboard: {what}", file=sys.stderr)
    return 0


def _onboard_from_files(args):
    """Current and reference orbits from files, on their common span at 1 s (at most --hours)."""
    from ops import elements, frames
    from ops.geodesy import ecef_to_geodetic, geodetic_to_ecef
    from pipeline.ingest.base import IngestError
    from pipeline.ingest.service import read_ephemeris_file
    from pipeline.stages.roll_profile import states_on

    try:
        cur = read_ephemeris_file(args.ephemeris, args.satellite)
        ref = read_ephemeris_file(args.reference_ephemeris, args.satellite)
    except IngestError as exc:
        raise UserError(str(exc).replace("\n", " ")) from None
    except ValueError as exc:
        raise UserError(str(exc)) from None
    lo = np.ceil(max(cur.t_tt_s[0], ref.t_tt_s[0]))
    hi = min(cur.t_tt_s[-1], ref.t_tt_s[-1], lo + args.hours * 3600.0)
    if hi - lo < 600:
        raise UserError("the two ephemerides overlap by less than 10 minutes")
    t = np.arange(lo, hi, 1.0)
    r, v = states_on(cur.t_tt_s, cur.r_gcrf_m, cur.v_gcrf_mps, t)
    rr, vr = states_on(ref.t_tt_s, ref.r_gcrf_m, ref.v_gcrf_mps, t)
    m = frames.gcrf_to_itrf_matrix(t)
    lat, lon, _ = ecef_to_geodetic(np.einsum("nij,nj->ni", m, rr))
    track = geodetic_to_ecef(lat, lon, np.zeros_like(lat))
    u_ref = np.unwrap(elements.cartesian_to_nonsingular(rr, vr).u_rad)
    u_cur = np.unwrap(elements.cartesian_to_nonsingular(r, v).u_rad)
    return t, r, v, track, u_ref, u_cur, m, (f"{args.ephemeris} toward the ground track of "
                                             f"{args.reference_ephemeris}, {t.size} s")
