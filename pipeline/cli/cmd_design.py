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
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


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
