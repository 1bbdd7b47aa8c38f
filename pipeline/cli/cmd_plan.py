"""``rgtops plan burns|maintenance|acquisition`` — the Lee et al. 1997 maneuver planner on a mission config.

- ``plan burns --delta-sma-m 1544,1381,...``: one object per burn with ``delta_sma_m, dv_mps, fuel_kg,
  burn_s, mass_after_kg`` (eqs. 25, 33, 34; SMA raised burn by burn from ``maneuver.initial_sma_m``
  (or ``--sma-m``), mass carried from ``spacecraft.mass_kg``), plus ``sma_before_m, mass_before_kg,
  burn_exact_s``.
- ``plan maintenance``: ``decay_m_per_day, initial_drift_km_per_rev, cycle_days, delta_sma_m, dv_mps``,
  ``bias_m, initial_sma_m, final_sma_m, cycle_revs, east_edge_km, west_turn_km, burn_mode`` and
  ``burns`` (section 4.2; decay by eq. 14 from ``atmosphere.density_kgpm3`` or ``--decay-m-per-day``).
- ``plan acquisition``: the burn sequence (section 4.1), one object per burn.

Sanity limits: ``plan burns`` refuses a plan whose fuel exceeds ``spacecraft.fuel_kg`` or whose burn
arc exceeds :data:`MAX_BURN_ARC_DEG` (beyond half an orbit a burn no longer acts where eqs. 25/33
size it); ``maintenance``/``acquisition`` print a ``rgtops: warning:`` line in those cases.
"""
from __future__ import annotations

from pipeline.cli import UserError, warehouse_not_used
from pipeline.cli.output import add_format_option, emit_json, emit_rows, resolve_format
from pipeline.config import ConfigError, add_mission_options, load_mission
from pipeline.maneuver_inputs import PlanInputError, acquisition_from_config, maintenance_from_config, plan_inputs
from ops import maneuvers as mv

BURN_FIELDS = ["index", "delta_sma_m", "dv_mps", "fuel_kg", "burn_s", "mass_after_kg", "mass_before_kg",
               "sma_before_m", "burn_exact_s", "burn_arc_deg"]


MAX_BURN_ARC_DEG = 180.0


def _limits(burns, cfg: dict, refuse: bool) -> None:
    import sys

    fuel = sum(b.fuel_kg for b in burns)
    budget = float(cfg["spacecraft"]["fuel_kg"])
    arc = max((b.burn_arc_deg for b in burns if b.burn_arc_deg == b.burn_arc_deg), default=0.0)
    problems = []
    if fuel > budget:
        problems.append(f"needs {fuel:.1f} kg of fuel, {budget:g} kg on board (spacecraft.fuel_kg)")
    if arc > MAX_BURN_ARC_DEG:
        problems.append(f"a burn arc of {arc:.0f} deg exceeds {MAX_BURN_ARC_DEG:.0f} deg (split the change "
                        "into several burns)")
    if not problems:
        return
    if refuse:
        raise UserError("plan " + "; ".join(problems))
    for p in problems:
        print(f"rgtops: warning: plan {p}", file=sys.stderr)


def register(sub, common) -> None:
    p = sub.add_parser("plan", parents=[common], help="maneuver planning (Lee et al. 1997): burns, maintenance, acquisition")
    ps = p.add_subparsers(dest="plan_command", metavar="WHAT")
    b = ps.add_parser("burns", parents=[common], help="size transverse burns of given SMA changes")
    b.add_argument("--delta-sma-m", required=True, help="comma-separated SMA change of each burn (m)")
    b.add_argument("--sma-m", type=float, default=None, help="mean SMA before the first burn (m); "
                   "default maneuver.initial_sma_m (0: the ideal SMA)")
    m = ps.add_parser("maintenance", parents=[common], help="maintenance cycle in the ground-track band")
    m.add_argument("--decay-m-per-day", type=float, default=None,
                   help="mean SMA decay (m/day, negative) instead of eq. 14 from the constant density")
    a = ps.add_parser("acquisition", parents=[common], help="acquisition burn sequence")
    a.add_argument("--decay-m-per-day", type=float, default=None, help="as for maintenance")
    for q in (b, m, a):
        warehouse_not_used(q)
        add_mission_options(q)
        add_format_option(q, fallback="json")
    b.set_defaults(func=run_burns)
    m.set_defaults(func=run_maintenance)
    a.set_defaults(func=run_acquisition)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _cfg(args) -> dict:
    try:
        return load_mission(args.mission, args.sets)
    except ConfigError as exc:
        raise UserError(str(exc)) from None


def _burn_obj(b: mv.Burn, extra: tuple[str, ...] = ()) -> dict:
    d = b.as_dict()
    return {k: (None if isinstance(d[k], float) and d[k] != d[k] else d[k]) for k in BURN_FIELDS + list(extra)}


def run_burns(args) -> int:
    cfg = _cfg(args)
    try:
        das = [float(x) for x in args.delta_sma_m.split(",") if x.strip()]
    except ValueError:
        raise UserError(f"--delta-sma-m {args.delta_sma_m!r}: expected comma-separated numbers (m)") from None
    if not das:
        raise UserError("--delta-sma-m: no values")
    try:
        p = plan_inputs(cfg)
    except PlanInputError as exc:
        raise UserError(str(exc)) from None
    a0 = args.sma_m if args.sma_m is not None else p.initial_sma_m
    burns = mv.size_burns(das, a0, p.mass_kg, p.thrust_n, p.isp_s, inc_rad=p.inc_rad)
    _limits(burns, cfg, refuse=True)
    rows = [_burn_obj(b) for b in burns]
    fmt = resolve_format(args.format, "json")
    if fmt == "json":
        emit_json(rows)
    else:
        emit_rows(BURN_FIELDS, [[r[k] for k in BURN_FIELDS] for r in rows], fmt)
    return 0


def _decay(args):
    return None if args.decay_m_per_day is None else args.decay_m_per_day / 86400.0


def run_maintenance(args) -> int:
    cfg = _cfg(args)
    try:
        plan = maintenance_from_config(cfg, _decay(args))
    except PlanInputError as exc:
        raise UserError(str(exc)) from None
    _limits(plan.burns, cfg, refuse=False)
    extra = ("dv_t_mps", "arg_lat_deg", "t_offset_s", "ex_after", "ey_after", "note")
    obj = {"decay_m_per_day": plan.decay_m_per_day, "initial_drift_km_per_rev": plan.initial_drift_km_per_rev,
           "cycle_days": plan.cycle_days, "delta_sma_m": plan.delta_sma_m, "dv_mps": plan.dv_mps,
           "bias_m": plan.bias_m, "ideal_sma_m": plan.ideal_sma_m, "initial_sma_m": plan.initial_sma_m,
           "final_sma_m": plan.final_sma_m, "cycle_revs": plan.cycle_revs, "band_km": plan.band_m / 1e3,
           "east_edge_km": plan.east_edge_m / 1e3, "west_turn_km": plan.west_turn_m / 1e3,
           "burn_mode": plan.burn_mode, "fuel_kg": sum(b.fuel_kg for b in plan.burns),
           "burns": [_burn_obj(b, extra) for b in plan.burns]}
    fmt = resolve_format(args.format, "json")
    if fmt == "json":
        emit_json(obj)
    else:
        keys = [k for k in obj if k != "burns"]
        emit_rows(keys, [[obj[k] for k in keys]], fmt)
    return 0


def run_acquisition(args) -> int:
    cfg = _cfg(args)
    try:
        plan = acquisition_from_config(cfg, _decay(args))
    except PlanInputError as exc:
        raise UserError(str(exc)) from None
    _limits(plan.burns, cfg, refuse=False)
    extra = ("dv_t_mps", "arg_lat_deg", "arg_lat_alt_deg", "t_offset_s", "ex_after", "ey_after", "offset_after_m", "note")
    rows = []
    for b in plan.burns:
        r = _burn_obj(b, extra)
        r["rev"] = (b.index - 1) * plan.spacing_revs
        r["offset_after_km"] = b.offset_after_m / 1e3
        rows.append(r)
    fmt = resolve_format(args.format, "json")
    if fmt == "json":
        emit_json(rows)
    else:
        cols = ["index", "rev", "delta_sma_m", "dv_mps", "fuel_kg", "burn_s", "mass_after_kg", "arg_lat_deg",
                "arg_lat_alt_deg", "offset_after_km"]
        emit_rows(cols, [[r[k] for k in cols] for r in rows], fmt)
    return 0
