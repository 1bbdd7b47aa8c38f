"""``rgtops export ephemeris --satellite ID --frame GCRF|EME2000|ITRF [--start T] [--end T] --format csv|oem``.

CSV (the ``rgtops_csv`` profile of :mod:`schemas.csv_profiles`): ``# frame: F``, ``# object_id: ID``,
``# time_scale: UTC`` lines, then the columns ``epoch_utc,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps`` with epochs
ISO 8601 UTC with ``Z`` (microseconds) and floats at full precision. OEM: CCSDS OEM 2.0 KVN
(:func:`products.ccsds.oem.write_oem`), UTC. ``--start/--end`` are UTC (ISO or day-of-year), inclusive.
``--frame`` takes the names and aliases of :func:`ops.frames.canonical_frame` (J2000, ICRF, ITRF2014 ...),
as ``rgtops propagate`` does. ``--warehouse`` may come before or after ``ephemeris``.
Duplicated epochs across files resolve as :func:`pipeline.ingest.service.load_ephemeris` says.
"""
from __future__ import annotations

import sys

import numpy as np

from ops import frames
from pipeline.cli import UserError, output_file, require_warehouse
from pipeline.cli.output import utc_option_tt_s
from pipeline.warehouse import Warehouse
from schemas.csv_profiles import RGTOPS_CSV_HEADER

FRAMES = ("GCRF", "EME2000", "ITRF", "TEME")


def register(sub, common) -> None:
    p = sub.add_parser("export", parents=[common], help="write stored data in standard formats")
    what = p.add_subparsers(dest="what", metavar="WHAT")
    e = what.add_parser("ephemeris", parents=[common], help="a stored ephemeris as CSV or CCSDS OEM")
    e.add_argument("--satellite", required=True, metavar="ID")
    e.add_argument("--frame", default="GCRF", type=_frame, metavar="FRAME",
                   help=f"output frame: {'|'.join(FRAMES)} or an alias such as J2000, ICRF (default GCRF)")
    e.add_argument("--start", metavar="T", help="UTC, e.g. 2018-12-25T00:00:00Z")
    e.add_argument("--end", metavar="T", help="UTC, inclusive")
    e.add_argument("--format", choices=("csv", "oem"), default="csv", help="output format (csv|oem; default csv)")
    e.add_argument("--output", "-o", metavar="FILE", help="write here instead of standard output")
    e.set_defaults(func=run_ephemeris)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])




def _frame(text: str) -> str:
    import argparse

    try:
        return frames.canonical_frame(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def ephemeris_csv(object_id: str, frame: str, t_tt_s, r_m, v_mps) -> str:
    """The ``rgtops_csv`` text (see module docstring)."""
    from products.ccsds.oem import format_epochs

    ep = format_epochs(t_tt_s, "UTC", digits=6, z=True)
    out = [f"# frame: {frames.canonical_frame(frame)}", f"# object_id: {object_id}", "# time_scale: UTC",
           RGTOPS_CSV_HEADER]
    for k in range(len(ep)):
        out.append(",".join([ep[k]] + [repr(float(x)) for x in (*r_m[k], *v_mps[k])]))
    return "\n".join(out) + "\n"


def run_ephemeris(args) -> int:
    from pipeline.ingest.service import load_ephemeris
    from products.ccsds.oem import write_oem

    output_file(args.output, "--output")
    t0, t1 = utc_option_tt_s(args.start, "start"), utc_option_tt_s(args.end, "end")
    if t0 is not None and t1 is not None and t1 < t0:
        raise UserError("--end is before --start")
    try:
        eph = load_ephemeris(Warehouse(require_warehouse(args, "export")), args.satellite, t0, t1)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    r, v = eph.state(args.frame)
    ok = np.isfinite(r).all(1) & np.isfinite(v).all(1)
    if not ok.all():
        print(f"rgtops: warning: {int((~ok).sum())} epochs without velocity left out", file=sys.stderr)
    t, r, v = eph.t_tt_s[ok], r[ok], v[ok]
    if t.size == 0:
        raise UserError("no epochs with complete states to export")
    if args.format == "csv":
        text = ephemeris_csv(eph.object_id, args.frame, t, r, v)
    else:
        text = write_oem(None, eph.object_id, eph.object_id, args.frame, t, r, v, "UTC",
                         comments=[f"exported by rgtops from {', '.join(eph.source.get('source_file', []))}"])
    if args.output:
        with open(args.output, "w") as fh:
            fh.write(text)
    else:
        sys.stdout.write(text)
    return 0
