"""The rgtops reference-track CSV, version 1 (defined in ``schemas/reference_track.py``)::

    # rgtops reference track v1
    track_id,epoch_utc,lat_deg,lon_deg,h_m
    1,2026-09-12T21:40:01Z,0.02795892825175546,-0.1318471781239014,0

Rules: line 1 exactly ``# rgtops reference track v1``; further ``#`` comment lines allowed before the
column line, which is exactly ``track_id,epoch_utc,lat_deg,lon_deg,h_m``; ``track_id`` an integer ≥ 0 with
each track's rows consecutive in along-track order; ``epoch_utc`` ISO 8601 UTC (or day of year) or empty,
increasing within a track where given; ``lat_deg`` in [-90, 90]; ``lon_deg`` in [-180, 360) (stored wrapped
to [-180, 180)); ``h_m`` ellipsoidal metres (empty = 0). Earth-fixed ITRF XYZ on the WGS84 ellipsoid via
``ops.geodesy``. ``cycle`` is null. :func:`write_csv` writes the format (the demo mission uses it).
"""
from __future__ import annotations

import math

import numpy as np

from ops import timescales
from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile
from pipeline.ingest.kml_rgt import MAX_COORDINATES, build_table
from schemas import reference_track as rts

FORMAT = "rgtops_reftrack_csv"


def detect(head: bytes, name: str) -> bool:
    return head.lstrip(b"\xef\xbb\xbf").startswith(rts.CSV_MAGIC.encode())


def parse(data: bytes, source: SourceFile, options: IngestOptions | None = None) -> ParseResult:
    fname = source.name
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise IngestError(fname, data[:e.start].count(b"\n") + 1, "not UTF-8 text (corrupted)",
                          rts.CSV_COLUMNS) from None
    lines = text.splitlines()
    if not lines or lines[0].rstrip() != rts.CSV_MAGIC:
        raise IngestError(fname, 1, "first line is not the format line", rts.CSV_MAGIC)
    k = 1
    while k < len(lines) and lines[k].startswith("#"):
        k += 1
    if k >= len(lines) or lines[k].strip() != rts.CSV_COLUMNS:
        raise IngestError(fname, k + 1, "column line missing or different", rts.CSV_COLUMNS)
    fast = _parse_rows_fast(lines[k + 1:])
    if fast is not None:
        tid, lat, lon, h, epa = fast
        return _result(tid, lat, lon, h, epa, source)
    tid, lat, lon, h, ep = [], [], [], [], []
    seen_done: set[int] = set()
    last_track = None
    last_ep: np.datetime64 | None = None
    for j in range(k + 1, len(lines)):
        ln = j + 1
        s = lines[j].strip()
        if not s or s.startswith("#"):
            continue
        f = s.split(",")
        if len(f) != 5:
            raise IngestError(fname, ln, f"{len(f)} fields instead of 5", rts.CSV_COLUMNS)
        try:
            t = int(f[0])
            if t < 0 or t > 2**31 - 1:  # the schema's int32
                raise ValueError
        except ValueError:
            raise IngestError(fname, ln, f"track_id {f[0]!r} is not an integer in 0..2147483647", "e.g. 1") from None
        try:
            la, lo = float(f[2]), float(f[3])
            hh = float(f[4]) if f[4].strip() else 0.0
        except ValueError:
            raise IngestError(fname, ln, "lat_deg/lon_deg/h_m not numbers", "decimal degrees, metres") from None
        if not (math.isfinite(la) and math.isfinite(lo) and math.isfinite(hh)) or abs(la) > 90.0 \
                or not -180.0 <= lo < 360.0 or abs(hh) > 1e6:
            raise IngestError(fname, ln, f"lat {la} / lon {lo} / h {hh} out of range",
                              "lat in [-90, 90], lon in [-180, 360), |h| <= 1e6 m")
        if t != last_track:
            if t in seen_done:
                raise IngestError(fname, ln, f"track {t} resumes after another track",
                                  "each track's rows consecutive")
            if last_track is not None:
                seen_done.add(last_track)
            last_track, last_ep = t, None
        e = np.datetime64("NaT", "ns")
        if f[1].strip():
            try:
                e = timescales.parse_iso(f[1].strip())
            except ValueError as err:
                raise IngestError(fname, ln, str(err), "YYYY-MM-DDThh:mm:ss[.f]Z or empty") from None
            if last_ep is not None and e <= last_ep:
                raise IngestError(fname, ln, f"epoch {f[1].strip()} not after the previous epoch of track {t}",
                                  "increasing epochs within a track")
            last_ep = e
        tid.append(t)
        lat.append(la)
        lon.append(lo)
        h.append(hh)
        ep.append(e)
        if len(tid) > MAX_COORDINATES:
            raise IngestError(fname, ln, f"more than {MAX_COORDINATES:,} points: refused (size limit)",
                              f"at most {MAX_COORDINATES:,} rows")
    if not tid:
        raise IngestError(fname, len(lines), "no data rows", rts.CSV_COLUMNS)
    return _result(np.array(tid), lat, lon, h, np.array(ep, "datetime64[ns]"), source)


_EPOCH_FAST = r"^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}(\.\d{1,6})?Z$"


def _parse_rows_fast(rows: list[str]):
    """The data rows of a well-formed file, column-wise (pyarrow's CSV reader; floats correctly rounded
    as Python's ``float``): (track_id, lat, lon, h, epoch datetime64[ns]) equal to the row-by-row reader's,
    or None at anything irregular — blank, comment or padded lines, a field that does not convert, a
    value out of range, a track that resumes, an epoch that is not ``YYYY-MM-DDThh:mm:ss[.ffffff]Z`` or
    does not increase — so that the row-by-row reader reports the first defect with its line."""
    import pyarrow as pa
    import pyarrow.compute as pc
    from pyarrow import csv as pacsv

    if not rows or any(not r or r[0] == "#" or r != r.strip() for r in rows) or len(rows) > MAX_COORDINATES:
        return None
    try:
        t = pacsv.read_csv(pa.py_buffer(("\n".join(rows) + "\n").encode()),
                           read_options=pacsv.ReadOptions(column_names=["t", "e", "la", "lo", "h"]),
                           parse_options=pacsv.ParseOptions(quote_char=False, double_quote=False),
                           convert_options=pacsv.ConvertOptions(
                               column_types={"t": pa.int64(), "e": pa.string(), "la": pa.float64(),
                                             "lo": pa.float64(), "h": pa.float64()},
                               null_values=[""], strings_can_be_null=False, quoted_strings_can_be_null=False))
    except (pa.ArrowInvalid, ValueError):
        return None
    if t.num_rows != len(rows) or t.column("t").null_count or t.column("la").null_count or t.column("lo").null_count:
        return None
    tid = t.column("t").to_numpy()
    la, lo = t.column("la").to_numpy(), t.column("lo").to_numpy()
    h = t.column("h").fill_null(0.0).to_numpy()
    if (tid.min() < 0 or tid.max() > 2**31 - 1 or not (np.all(np.isfinite(la)) and np.all(np.isfinite(lo))
                                                        and np.all(np.isfinite(h)))
            or np.any(np.abs(la) > 90.0) or np.any(lo < -180.0) or np.any(lo >= 360.0) or np.any(np.abs(h) > 1e6)):
        return None
    starts = np.flatnonzero(np.diff(tid)) + 1                  # each track's rows consecutive
    if np.unique(tid).size != starts.size + 1:
        return None
    e = t.column("e")
    has = pc.not_equal(e, "").to_numpy(zero_copy_only=False)
    ep = np.full(tid.size, np.datetime64("NaT"), "datetime64[ns]")
    if has.any():
        txt = pc.filter(e, pa.array(has))
        if not pc.all(pc.match_substring_regex(txt, _EPOCH_FAST)).as_py():
            return None
        try:
            ep[has] = np.array(pc.utf8_slice_codeunits(txt, 0, -1).to_pylist(), "datetime64[ns]")
        except ValueError:                                    # e.g. 24:00, second 60, 31 April
            return None
        # increasing within each track where given (a time-less row resets nothing: compare tagged rows)
        idx = np.flatnonzero(has)
        same = tid[idx[1:]] == tid[idx[:-1]]
        if np.any(same & (ep[idx[1:]] <= ep[idx[:-1]])):
            return None
    return tid, la, lo, h, ep


def _result(tid, lat, lon, h, epa, source) -> ParseResult:
    n = len(tid)
    t = build_table(np.asarray(tid), [None] * n, ["vertex"] * n, lon, lat, h, epa, source)
    tid = np.asarray(tid).tolist()
    has = epa[~np.isnat(epa)]
    return ParseResult(tables={"reference_track": t}, warnings=[],
                       object_id=None, time_start_utc=has.min() if len(has) else None,
                       time_end_utc=has.max() if len(has) else None,
                       meta={"tracks": sorted(set(tid)), "points": n,
                             "part": rts.part_name(tid, source.sha256)})


def write_csv(track_id, lat_deg, lon_deg, h_m=None, epoch_utc=None, comments=()) -> bytes:
    """Write the v1 format. ``epoch_utc``: datetime64 array (NaT = no epoch) or None; coordinates in
    degrees and metres; ``repr`` precision so a round trip is exact."""
    n = len(lat_deg)
    h = np.zeros(n) if h_m is None else np.asarray(h_m, float)
    ep = None if epoch_utc is None else np.asarray(epoch_utc, "datetime64[ns]")
    out = [rts.CSV_MAGIC]
    out += [c if c.startswith("#") else "# " + c for c in comments]
    out.append(rts.CSV_COLUMNS)
    texts = [""] * n
    if ep is not None:
        has = np.flatnonzero(~np.isnat(ep))
        for i, e in zip(has.tolist(), timescales.format_iso_utc(ep[has], 6)):
            texts[i] = e
    tid = np.asarray(track_id).tolist()
    la, lo, hh = (np.asarray(a, float).tolist() for a in (lat_deg, lon_deg, h))
    out += [f"{int(tid[i])},{texts[i]},{la[i]!r},{lo[i]!r},{hh[i]!r}" for i in range(n)]
    return ("\n".join(out) + "\n").encode()
