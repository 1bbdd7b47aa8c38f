"""``rgtops coverage (--satellite ID | --ephemeris FILE) [--mission FILE] [--set k=v]
[--n-crossings N] [--first] [--crossings] --format json|csv|table`` — equator coverage of node crossings
(TMLA section 5; ``ops.coverage``).

``--satellite``: the stored ``node_crossings`` rows of ID, or, when there are none, the nodes of its
stored ephemeris (``ops.nodes.find_nodes``); the warehouse must exist. ``--ephemeris``: any ephemeris
file the ingest parsers read (``pipeline.ingest.service.read_ephemeris_file``); with it ``--satellite``
picks the object of a multi-object file, as in ``rgtops nodes`` (``--object`` is the older spelling). Counts the latest N crossings (``--first``: the
earliest), N = ``--n-crossings`` or ``coverage.n_crossings`` or the theoretical minimum
2πRₑ/(swath − overlap), fewer if fewer exist.

JSON: ``n_crossings, n_min_crossings, complete_cycle, swath_km, coverage_percent, uncovered_km, n_gaps,
gap_mean_km, gap_max_km, overlap_total_km, overlap_mean_km, spacing_mean_km, spacing_min_km,
spacing_max_km, spacing_std_km, first_epoch_utc, last_epoch_utc, histogram_bin_km, histogram_counts``
(the same coverage fields as ``rgtops simulate control``); ``--crossings`` adds the sorted crossings
(csv/table print the crossings instead); ``--lat-bands-deg 0,30,60`` adds ``bands`` (per band
``lat_min_deg, lat_max_deg, coverage_percent, n_gaps``).
"""
from __future__ import annotations

import numpy as np

from pipeline.cli import UserError, require_warehouse
from pipeline.cli.output import add_format_option, emit_json, emit_table, resolve_format
from pipeline.config import ConfigError, add_mission_options, load_mission


def register(sub, common) -> None:
    p = sub.add_parser("coverage", parents=[common], help="equator coverage of node crossings (TMLA)")
    p.add_argument("--satellite", metavar="ID", help="stored satellite (node_crossings or ephemeris); with "
                   "--ephemeris the object to take from a multi-object file")
    p.add_argument("--ephemeris", metavar="FILE", help="an ephemeris file (SP3, OEM, ...)")
    p.add_argument("--object", metavar="ID", help="same as --satellite with --ephemeris (older spelling)")
    p.add_argument("--n-crossings", type=int, default=0, metavar="N")
    p.add_argument("--first", action="store_true", help="count the earliest N crossings (default latest)")
    p.add_argument("--crossings", action="store_true", help="also list the sorted crossings")
    p.add_argument("--lat-bands-deg", metavar="E0,E1,...", help="latitude band edges for band coverage "
                   "(json field bands; ops.coverage.band_coverage approximation)")
    add_mission_options(p)
    add_format_option(p, fallback="json")
    p.set_defaults(func=run)


def _nodes_from_ephemeris(arr):
    from ops import timescales
    from ops.nodes import find_nodes

    if len(arr) < 4:
        raise UserError(f"ephemeris of {arr.object_id}: {len(arr)} states, too few to find node crossings")
    nc = find_nodes(arr.t_tt_s, arr.r_gcrf_m, arr.v_gcrf_mps)
    return timescales.tt_s_to_utc(nc.t_tt_s), nc.direction, nc.lon_deg


def _py(col, all_rows: bool = False):
    """A column's values as Python objects, timestamps as ISO 8601 UTC text with Z."""
    import pyarrow as pa

    from ops.timescales import format_iso_utc

    if pa.types.is_timestamp(col.type):
        v = format_iso_utc(col.cast(pa.timestamp("ns")).to_numpy(zero_copy_only=False))
    else:
        v = col.to_pylist()
    return v if all_rows else v[0]


def _iso(t):
    import pyarrow as pa

    for i, name in enumerate(t.column_names):
        if pa.types.is_timestamp(t.column(name).type):
            t = t.set_column(i, name, pa.array(_py(t.column(name), all_rows=True)))
    return t


def run(args) -> int:
    from pipeline.stages.coverage import coverage_tables, read_node_crossings

    if not args.ephemeris and not args.satellite:
        raise UserError("give --satellite ID (stored crossings/ephemeris) or --ephemeris FILE")
    if args.object and not args.ephemeris:
        raise UserError("--object picks the object of an --ephemeris file; use --satellite for stored data")
    if args.object and args.satellite and args.object != args.satellite:
        raise UserError(f"--object {args.object} and --satellite {args.satellite} disagree")
    try:
        cfg = load_mission(args.mission, args.sets)
    except ConfigError as exc:
        raise UserError(str(exc)) from None
    if args.ephemeris:
        from pipeline.ingest.base import IngestError
        from pipeline.ingest.service import read_ephemeris_file

        try:
            arr = read_ephemeris_file(args.ephemeris, satellite=args.object or args.satellite)
        except (IngestError, ValueError, OSError) as exc:
            raise UserError(str(exc)) from None
        epoch, direc, lon = _nodes_from_ephemeris(arr)
        sat = arr.object_id
    else:
        from pathlib import Path

        from pipeline.warehouse import Warehouse

        wh = Warehouse(Path(require_warehouse(args, "coverage --satellite")))
        sat = args.satellite
        epoch = None
        if wh.dates("node_crossings"):
            t = read_node_crossings(wh, sat)
            if t.num_rows:
                import pyarrow as pa

                epoch = t.column("epoch_utc").cast(pa.timestamp("ns")).to_numpy(zero_copy_only=False)
                direc = np.asarray(t.column("direction").to_pylist(), dtype=object)
                lon = t.column("lon_deg").to_numpy(zero_copy_only=False)
        if epoch is None:
            from pipeline.ingest.service import load_ephemeris

            try:
                arr = load_ephemeris(wh, sat)
            except (ValueError, KeyError, OSError) as exc:
                raise UserError(f"no node crossings or ephemeris stored for {sat}: {exc}") from None
            epoch, direc, lon = _nodes_from_ephemeris(arr)
    if len(lon) < 2:
        raise UserError("fewer than two node crossings")
    date = str(np.datetime64(np.max(epoch), "D"))
    cross, summ, rep = coverage_tables(epoch, direc, lon, cfg, date, sat, args.n_crossings or None,
                                       take="first" if args.first else "last")
    fmt = resolve_format(args.format, "json")
    if fmt == "json":
        row = {k: _py(summ.column(k)) for k in summ.column_names if k != "date"}
        if args.lat_bands_deg:
            from ops.coverage import band_coverage
            try:
                edges = [float(x) for x in args.lat_bands_deg.split(",")]
            except ValueError:
                raise UserError(f"--lat-bands-deg: expected comma-separated degrees, got {args.lat_bands_deg!r}") from None
            if len(edges) < 2 or any(abs(e) > 90 for e in edges) or edges != sorted(edges):
                raise UserError("--lat-bands-deg: need at least two increasing edges within [-90, 90]")
            lon_used = np.asarray(cross.column("lon_deg").to_pylist())
            row["bands"] = band_coverage(lon_used, cfg["coverage"]["swath_km"] * 1e3, edges)
        if args.crossings:
            cols = [c for c in cross.column_names if c != "date"]
            vals = {c: _py(cross.column(c), all_rows=True) for c in cols}
            row["crossings"] = [dict(zip(cols, r)) for r in zip(*vals.values())]
        emit_json(row)
    else:
        emit_table(_iso(cross.drop_columns(["date"])) if args.crossings
                   else _iso(summ.drop_columns(["histogram_counts"])), fmt)
    return 0
