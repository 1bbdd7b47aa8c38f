"""``rgtops campaign --spec FILE [--scheduler ADDRESS] [--workers N] [--no-page] --format json|table|csv``
— grid / random campaigns of the TMLA closed-loop simulation on Dask (``pipeline/campaign.py``, whose
docstring gives the spec format).

``--workers N`` (default: the CPU count) starts a ``distributed.LocalCluster`` of N single-threaded
worker processes; ``--workers 0`` runs the members serially in this process; ``--scheduler ADDRESS``
(``tcp://host:8786``) uses an existing cluster whose workers see the same paths and the rgtops package.
Finished members (same member id and parameter hash) are skipped.

JSON (one object): ``campaign_id, members, ran, skipped, failed, stale_removed, engine, wall_s,
members_per_s, page`` and ``summary`` (``n_members, n_ok, n_failed``, per quantity
``coverage_percent, dv_total_mps, fuel_kg, maneuver_orbit_fraction, max_abs_error_m`` the
``n, mean, std, min, p05, p50, p95, max``, and ``fraction_above_99_percent``), ``sensitivity``
(per grid/random key: ``[{value, mean, min, max, n}]`` of coverage_percent over seeds; labelled
points excluded), ``warnings``. Table/csv: one line
per member (``member_id, label``, the varied keys, ``seed, coverage_percent, dv_total_mps, fuel_kg,
n_maneuvers, max_abs_error_m, status``).
"""
from __future__ import annotations

import sys

from pipeline.cli import UserError
from pipeline.cli.output import add_format_option, emit_json, emit_rows, resolve_format


def register(sub, common) -> None:
    p = sub.add_parser("campaign", parents=[common],
                       help="Monte Carlo / grid campaigns of the closed-loop simulation on Dask")
    p.add_argument("--spec", required=True, metavar="FILE", help="campaign spec TOML (see pipeline/campaign.py)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="existing Dask scheduler (default: a local cluster)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local cluster worker processes (default: CPU count; 0 = serial in this process)")
    p.add_argument("--no-page", action="store_true", help="do not write the HTML summary page")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    add_format_option(p, fallback="json")
    p.set_defaults(func=run)


def run(args) -> int:
    from pipeline import campaign

    if args.workers is not None and args.workers < 0:
        raise UserError("--workers: expected 0 (serial) or a positive number of processes")
    if args.workers is not None and args.scheduler:
        raise UserError("--workers sizes a local cluster (or 0: serial); --scheduler uses an existing one: give one of them")
    try:
        spec = campaign.load_spec(args.spec)
    except campaign.SpecError as exc:
        raise UserError(str(exc)) from None
    n = len(spec.members)
    for w in spec.warnings:
        sys.stderr.write(f"rgtops: warning: {spec.path}: {w}\n")

    def progress(res):
        if args.quiet:
            return
        r = res["row"]
        cov = r.get("coverage_percent")
        sys.stderr.write(f"[{r['member_index'] + 1}/{n}] {r['member_id']} {r['status']}"
                         f"{'' if cov is None else f' coverage {cov:.3f} %'} {res['wall_s']:.2f} s"
                         f"{' ' + r['message'] if r['message'] else ''}\n")

    try:
        out = campaign.run_campaign(spec, args.warehouse, workers=args.workers, scheduler=args.scheduler,
                                    page=not args.no_page, progress=progress)
    except OSError as exc:
        raise UserError(f"campaign engine: {exc}") from None
    from pipeline.warehouse import Warehouse

    rows = campaign.read_results(Warehouse(args.warehouse), spec.campaign_id).to_pylist()
    fmt = resolve_format(args.format, "json")
    if fmt == "json":
        doc = out.as_dict()
        doc["summary"] = campaign.summarize(rows)
        doc["sensitivity"] = {k: campaign.sensitivity(rows, k, spec.base_values, include_points=not spec.axes)
                              for k in (spec.axes or spec.varied)}
        doc["warnings"] = spec.warnings
        emit_json(doc)
    else:
        cols = ["member_id", "label"] + spec.varied + ["seed", "coverage_percent", "dv_total_mps", "fuel_kg",
                                                       "n_maneuvers", "max_abs_error_m", "status"]
        def cell(r, c):
            if c not in spec.varied:
                return r[c]
            v = campaign.member_value(r, c, spec.base_values)
            return f"{v:.10g}" if fmt == "table" and isinstance(v, float) else v   # DLONG needs > 6 digits

        emit_rows(cols, [[cell(r, c) for c in cols] for r in rows], fmt)
    return 1 if out.failed else 0
