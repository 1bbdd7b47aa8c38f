"""``rgtops ingest FILE... [--satellite ID] [--profile NAME]`` — detect, parse and store input files.

Prints one line per file: ``status format rows file reason`` (``--format csv|json`` gives the columns
``file,status,format,rows,object_ids,warnings,reason``). Exit status 1 if any file was rejected, with
one ``rgtops: error: FILE: reason`` line per rejected file on stderr. The same file ingested again with
the same ``--satellite``/``--profile`` is a duplicate (nothing written); with another selection (G02 after
G01 from one SP3) it is ingested.
"""
from __future__ import annotations

import sys

from pipeline.cli.output import add_format_option, emit_rows, resolve_format
from pipeline.ingest.base import IngestOptions
from pipeline.ingest.service import ingest_files
from pipeline.warehouse import Warehouse

COLUMNS = ["file", "status", "format", "rows", "object_ids", "warnings", "reason"]


def register(sub, common) -> None:
    p = sub.add_parser("ingest", parents=[common], help="ingest ephemeris, space-weather and reference-track files")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--satellite", metavar="ID", help="object to take from a multi-object file (SP3) or to "
                   "name the object of a file that has none (CPF, CSV)")
    p.add_argument("--profile", metavar="NAME", help="CSV column profile (schemas/csv_profiles.py)")
    add_format_option(p, choices=("text", "csv", "json"), default="text")
    p.set_defaults(func=run)


def run(args) -> int:
    wh = Warehouse(args.warehouse)
    outs = ingest_files(wh, args.files, IngestOptions(satellite=args.satellite, profile=args.profile))
    if args.format == "text":
        for o in outs:
            reason = (o.reason or "").replace("\n", " ")
            warn = f" [{len(o.warnings)} warning{'s' * (len(o.warnings) != 1)}: {'; '.join(o.warnings)}]" \
                if o.warnings else ""
            print(f"{o.status:<9} {o.format or '-':<12} {o.rows:>8}  {o.name}"
                  f"{'  ' + reason if reason else ''}{warn}")
    else:
        rows = [[o.path, o.status, o.format, o.rows, ",".join(o.object_ids), "; ".join(o.warnings), o.reason]
                for o in outs]
        emit_rows(COLUMNS, rows, resolve_format(args.format))
    for o in outs:  # the one-line error of each rejected file (the table above is the record)
        if o.status == "rejected":
            print(f"rgtops: error: {o.path}: {' '.join((o.reason or 'rejected').split())}", file=sys.stderr)
    return 1 if any(o.status == "rejected" for o in outs) else 0
