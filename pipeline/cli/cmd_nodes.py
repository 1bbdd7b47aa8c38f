"""``rgtops nodes (--satellite ID | --ephemeris FILE) --format csv`` — equator crossings of an ephemeris.

Columns (the DESIGN.md contract, in this order): ``epoch_utc`` (ISO 8601 UTC with ``Z``), ``direction``
(``ascending`` | ``descending``), ``lon_deg`` (ITRF longitude, [-180, 180), east positive), ``alt_m``
(geodetic height above WGS84); then ``rev`` (revolution number, 0 at the first ascending node of the
data; a descending node carries the number of the ascending node before it) and ``epoch_tt_s``.

``--satellite ID`` uses the warehouse's stored ``ephemeris`` of ID; ``--start``/``--end`` (UTC, inclusive)
limit the states used, from the warehouse or the file; ``--ephemeris FILE`` parses any ingestible ephemeris file (SP3, OEM, CPF, CSV profiles) without a
warehouse (``--satellite`` then picks the object in a multi-object file, or names it for a CSV). ``--interpolation hermite|lagrange`` (default hermite when velocities are present).
Crossings: ``ops.nodes.find_nodes`` (root on the interpolant to 1 µs).

States too sparse for the interpolant are refused: the median spacing must not exceed
:data:`MAX_STEP_FRACTION` of the Keplerian period ``2π sqrt(|r|³/μ)`` (LEO: 5400 s / 10 = 540 s; a GNSS
SP3 at 900 s is fine, one LEO state an hour is not — its "crossings" had altitudes of −2 600 km). A gap
longer than that inside the data is reported on stderr.
"""
from __future__ import annotations

import numpy as np

from ops import timescales
from ops.nodes import find_nodes
from pipeline.cli import UserError, require_warehouse
from pipeline.cli.output import utc_option_tt_s, add_format_option, emit_rows, resolve_format

COLUMNS = ["epoch_utc", "direction", "lon_deg", "alt_m", "rev", "epoch_tt_s"]
MAX_STEP_FRACTION = 0.1  # of the orbital period: Hermite/Lagrange interpolation of LEO states at <= ~9 min
MU_EARTH_M3PS2 = 3.986004418e14


def register(sub, common) -> None:
    p = sub.add_parser("nodes", parents=[common], help="ascending/descending equator crossings (ITRF)")
    p.add_argument("--satellite", metavar="ID", help="stored ephemeris of this satellite (with --ephemeris: "
                   "the object to take from the file)")
    p.add_argument("--ephemeris", metavar="FILE", help="an ephemeris file (SP3, OEM, CPF, CSV)")
    p.add_argument("--start", metavar="T", help="UTC start (ISO 8601): states before it are not used")
    p.add_argument("--end", metavar="T", help="UTC end (ISO 8601, inclusive)")
    p.add_argument("--interpolation", choices=("hermite", "lagrange"), default=None,
                   help="hermite (positions + velocities, default) or lagrange (order 8, positions)")
    add_format_option(p)
    p.set_defaults(func=run)




def _load(args):
    from pipeline.ingest.base import IngestError

    t0, t1 = utc_option_tt_s(args.start, "start"), utc_option_tt_s(args.end, "end")
    if t0 is not None and t1 is not None and t1 < t0:
        raise UserError("--end is before --start")
    if args.ephemeris:
        from pipeline.ingest.service import read_ephemeris_file

        try:
            e = read_ephemeris_file(args.ephemeris, args.satellite)
            m = np.ones(len(e), bool)
            if t0 is not None:
                m &= e.t_tt_s >= t0
            if t1 is not None:
                m &= e.t_tt_s <= t1
            if not m.all():
                e = _subset(e, m)
            return e
        except FileNotFoundError:
            raise UserError(f"no such file: {args.ephemeris}") from None
        except (IngestError, ValueError) as exc:
            raise UserError(str(exc)) from None
    from pipeline.ingest.service import load_ephemeris
    from pipeline.warehouse import Warehouse

    try:
        return load_ephemeris(Warehouse(require_warehouse(args, "nodes --satellite")), args.satellite, t0, t1)
    except ValueError as exc:
        raise UserError(str(exc)) from None


def _subset(e, m):
    import dataclasses

    kw = {}
    for f in dataclasses.fields(e):
        v = getattr(e, f.name)
        kw[f.name] = v[m] if isinstance(v, np.ndarray) and v.shape[:1] == m.shape else v
    return type(e)(**kw)


def _check_spacing(e, what: str) -> None:
    """Refuse states too sparse to interpolate (module docstring); warn about long gaps."""
    import sys

    dt = np.diff(e.t_tt_s)
    period_s = 2 * np.pi * np.sqrt(float(np.median(np.linalg.norm(e.r_gcrf_m, axis=1))) ** 3 / MU_EARTH_M3PS2)
    limit = MAX_STEP_FRACTION * period_s
    step = float(np.median(dt))
    if step > limit:
        raise UserError(f"{what}: states every {step:.0f} s, too sparse to interpolate node crossings (the orbit "
                        f"period is {period_s:.0f} s; at most {limit:.0f} s between states)")
    n_gap = int(np.sum(dt > limit))
    if n_gap:
        print(f"rgtops: warning: {what}: {n_gap} gaps longer than {limit:.0f} s; crossings inside them are "
              "interpolated across the gap and may be wrong", file=sys.stderr)


def run(args) -> int:
    if not args.ephemeris and not args.satellite:
        raise UserError("give --satellite ID (stored ephemeris) or --ephemeris FILE")
    e = _load(args)
    if len(e) < 12:
        raise UserError(f"only {len(e)} states: at least 12 are needed to interpolate node crossings")
    _check_spacing(e, args.ephemeris or f"--satellite {args.satellite}")
    method = args.interpolation or "hermite"
    v = e.v_gcrf_mps
    if method == "hermite" and (v is None or not np.all(np.isfinite(v))):
        method, v = "lagrange", None
    try:
        n = find_nodes(e.t_tt_s, e.r_gcrf_m, v if method == "hermite" else None, method=method)
    except (ValueError, ArithmeticError) as exc:
        raise UserError(f"node search failed: {exc}") from None
    labels = timescales.format_iso_utc(timescales.tt_s_to_utc(n.t_tt_s), 6)
    rows = [[lab, d, float(lon), float(h), int(r), float(t)]
            for lab, d, lon, h, r, t in zip(labels, n.direction, n.lon_deg, n.alt_m, n.rev, n.t_tt_s)]
    emit_rows(COLUMNS, rows, resolve_format(args.format))
    return 0
