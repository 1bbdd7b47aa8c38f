"""``rgtops design repeat --swath-km W --overlap-km D --alt-km LO:HI --revs LO:HI [--sort KEY]
[--direction eastward|westward|both] --format json|csv|table`` — the repeat-orbit candidates of TMLA
eqs. 1-4 (``ops.repeat.design_repeat``).

One object per candidate: ``revs, days, direction, dlong_deg, spacing_km, mean_sma_m, altitude_km,
inclination_deg, nodal_period_s, n_min_orbits, n_min_crossings, cycle_days, ideal_coverage_percent,
efficiency`` (efficiency = ideal equator coverage after N_min crossings / 100).
"""
from __future__ import annotations

from pipeline.cli import UserError, warehouse_not_used
from pipeline.cli.output import add_format_option, emit_json, emit_rows, resolve_format

COLUMNS = ["revs", "days", "direction", "dlong_deg", "spacing_km", "mean_sma_m", "altitude_km",
           "inclination_deg", "nodal_period_s", "n_min_orbits", "n_min_crossings", "cycle_days",
           "ideal_coverage_percent", "efficiency"]


def _range(text: str, what: str, cast=float) -> tuple:
    try:
        lo, hi = (cast(x) for x in text.split(":"))
    except ValueError:
        raise UserError(f"--{what}: expected LO:HI, got {text!r}") from None
    if lo > hi:
        raise UserError(f"--{what}: LO must not exceed HI ({text!r})")
    return lo, hi


def register(sub, common) -> None:
    p = sub.add_parser("design", parents=[common], help="mission design tools")
    ss = p.add_subparsers(dest="what", metavar="WHAT")
    r = ss.add_parser("repeat", parents=[common], help="repeat-orbit candidates (TMLA eqs. 1-4)")
    r.add_argument("--swath-km", type=float, required=True)
    r.add_argument("--overlap-km", type=float, required=True)
    r.add_argument("--alt-km", required=True, metavar="LO:HI", help="mean altitude range above 6378.14 km")
    r.add_argument("--revs", required=True, metavar="LO:HI", help="repeat cycle R range (revolutions)")
    r.add_argument("--direction", choices=("eastward", "westward", "both"), default="both")
    r.add_argument("--sort", default="revs", choices=COLUMNS, help="sort key (default revs)")
    r.add_argument("--descending", action="store_true", help="sort descending")
    r.add_argument("--no-coverage", action="store_true", help="skip the ideal-coverage efficiency figure")
    add_format_option(r, fallback="json")
    warehouse_not_used(r)
    r.set_defaults(func=run)
    g = ss.add_parser("rgt", parents=[common], help="the mission's reference ground track set (one exact-repeat cycle)")
    from pipeline import config as cfgmod

    cfgmod.add_mission_options(g)
    g.add_argument("--track", type=int, help="print RGT K (1..repeat_revs) as reference-track CSV v1")
    g.add_argument("--cycle", type=int, default=1, help="mission cycle whose epochs the RGTs carry (default 1)")
    g.add_argument("--step-s", type=float, help="vertex step in seconds (default rgt.step_s)")
    g.add_argument("--out", metavar="DIR", help="write the whole set to this folder: rgt_set.csv, rgt_index.csv, RGT_nnnn.csv/.kml")
    g.add_argument("--solve", action="store_true",
                   help="solve the reference orbit even when the mission file carries a solution; print it as [rgt] keys")
    add_format_option(g, choices=("csv", "json"), default="csv")
    warehouse_not_used(g)
    g.set_defaults(func=run_rgt)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


def run_rgt(args) -> int:
    """``rgtops design rgt``: solve/verify the exact-repeat reference orbit (closure printed on stderr)
    and print one RGT, write the set, or print the solution (``--solve``)."""
    import sys

    from pipeline import config as cfgmod
    from pipeline import rgt as prgt
    from pipeline.cli.output import resolve_format

    try:
        cfg = cfgmod.load_mission(args.mission, list(args.sets))
    except cfgmod.ConfigError as exc:
        raise UserError(str(exc)) from None
    N = int(cfg["orbit"]["repeat_revs"])
    if args.track is not None and not 1 <= args.track <= N:
        raise UserError(f"--track: expected 1..{N}, got {args.track}")
    if args.cycle < 1:
        raise UserError(f"--cycle: expected a cycle number >= 1, got {args.cycle}")
    if args.step_s is not None and not 0.1 <= args.step_s <= 600.0:
        raise UserError(f"--step-s: expected 0.1..600 s, got {args.step_s}")
    if args.track is None and not args.out and not args.solve:
        raise UserError("design rgt: give --track K, --out DIR or --solve")
    if args.out:
        from pathlib import Path

        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise UserError(f"--out: {out} exists and is not a folder")
        if not out.parent.is_dir():
            raise UserError(f"--out: the folder {out.parent} does not exist")
    fmt = resolve_format(args.format, "csv")
    say = (lambda m: print(m, file=sys.stderr))
    orbit = prgt.reference_orbit(cfg, solve=args.solve, progress=say)
    say(f"rgt design: closure after {orbit.revs} revolutions ({orbit.cycle_s:.6f} s): "
        f"{orbit.closure_pos_m:.4f} m, {orbit.closure_vel_mps * 1e3:.4f} mm/s (ITRF, ideal Earth)")
    _, _, set_cycle = prgt.anchor(cfg)
    solution = {"node_lon_deg": orbit.lon1_deg, "node_radius_m": orbit.node_radius_m, "node_v_east_mps": float(orbit.v_enu_mps[0]),
                "node_v_north_mps": float(orbit.v_enu_mps[1]), "node_v_up_mps": float(orbit.v_enu_mps[2]),
                "cycle_length_s": orbit.cycle_s}
    if args.solve and args.track is None and not args.out:
        if fmt == "json":
            emit_json({**solution, "closure_pos_m": orbit.closure_pos_m, "closure_vel_mps": orbit.closure_vel_mps})
        else:
            print("[rgt]")
            for k, v in solution.items():
                print(f"{k} = {v!r}")
        return 0
    # one track alone: the orbit sampled up to that track's end, not over the whole cycle (the same
    # propagation from the same node state, so the same points as the set's: tests/test_rgt.py)
    rset = prgt.rgt_set(cfg, orbit, args.step_s, None if args.out else args.track)
    shift = (args.cycle - set_cycle) * rset.cycle_s
    if args.out:
        files = prgt.write_set(out, rset, args.cycle, set_cycle, cfg["mission"]["name"])
        say(f"wrote {len(files)} files to {out}")
    if args.track is not None:
        if fmt == "json":
            from ops import timescales as ts

            k = rset.track == args.track
            lab = ts.format_iso_utc(ts.tt_s_to_utc(rset.t_tt_s[k] + shift), 6)
            emit_json([{"track_id": args.track, "epoch_utc": e, "lat_deg": float(a), "lon_deg": float(b), "h_m": 0.0}
                       for e, a, b in zip(lab, rset.lat_deg[k], rset.lon_deg[k])])
        else:
            sys.stdout.write(prgt.track_csv(rset, [args.track], shift).decode())
    return 0


def run(args) -> int:
    from ops.repeat import design_repeat

    alt = _range(args.alt_km, "alt-km")
    revs = _range(args.revs, "revs", int)
    if args.swath_km <= 0 or args.overlap_km < 0 or args.overlap_km >= args.swath_km:
        raise UserError("need swath > 0 and 0 <= overlap < swath")
    if revs[0] < 1:
        raise UserError("--revs: R must be at least 1")
    try:
        cands = design_repeat(args.swath_km * 1e3, args.overlap_km * 1e3, (alt[0] * 1e3, alt[1] * 1e3), revs,
                              with_coverage=not args.no_coverage)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    rows = [c.as_dict() for c in cands if args.direction in ("both", c.direction)]
    rows.sort(key=lambda d: (d[args.sort], d["revs"], d["days"], d["direction"]), reverse=args.descending)
    fmt = resolve_format(args.format, "json")
    if fmt == "json":
        emit_json(rows)
    else:
        emit_rows(COLUMNS, [[d[c] for c in COLUMNS] for d in rows], fmt)
    return 0
