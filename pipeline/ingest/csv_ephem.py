"""CSV ephemerides with a declared column profile (:mod:`schemas.csv_profiles`).

The profile gives the columns, units, frame and time scale (``grace_truth``: LEOGPS GRACE truth, km and
dm/s, ITRF, GPS time; ``rgtops_csv``: the ``rgtops export`` layout, SI, ``# frame:`` line, UTC). Every row
must have the profile's number of fields; a short, long or unreadable row is refused with its line number.
Rows are stored in GCRF and ITRF like every ephemeris. The object id comes from ``--satellite``, else a
``# object_id:`` line; a file naming none is refused.
"""
from __future__ import annotations

import re

import numpy as np

from ops import frames, timescales
from pipeline.ephemeris_io import civil_to_labels, ephemeris_table
from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile
from schemas.csv_profiles import PROFILES, RGTOPS_CSV_HEADER, CsvProfile, get_profile

FORMAT = "csv_ephem"
_KV = re.compile(r"^#\s*([A-Za-z_]+)\s*:\s*(.*?)\s*$")


def _first_data_lines(head: bytes, n: int = 3) -> list[str]:
    out = []
    for ln in head.decode("utf-8", errors="replace").splitlines()[:-1] or head.decode("utf-8", "replace").splitlines():
        s = ln.strip()
        if s and not s.startswith("#"):
            out.append(s)
        if len(out) >= n:
            break
    return out


def match_profile(head: bytes) -> CsvProfile | None:
    lines = _first_data_lines(head)
    if not lines:
        return None
    if lines[0].replace(" ", "") == RGTOPS_CSV_HEADER:
        return PROFILES["rgtops_csv"]
    for p in PROFILES.values():
        if p.signature is not None and all(p.signature.match(x) for x in lines):
            return p
    return None


def detect(head: bytes, name: str) -> bool:
    return match_profile(head) is not None


def parse(data: bytes, source: SourceFile, options: IngestOptions) -> ParseResult:
    src = source
    try:
        prof = get_profile(options.profile) if options.profile else match_profile(data[:8192])
    except KeyError as exc:
        raise IngestError(src.name, 0, str(exc.args[0])) from None
    if prof is None:
        raise IngestError(src.name, 1, "CSV matches no declared profile", ", ".join(PROFILES))
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise IngestError(src.name, line, f"not UTF-8 text (byte {exc.start})") from None
    meta: dict[str, str] = {}
    rows, linenos = [], []
    header_seen = prof.header is None
    for n, ln in enumerate(text.splitlines(), start=1):
        s = ln.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = _KV.match(s)
            if m:
                meta[m.group(1).lower()] = m.group(2)
            continue
        if not header_seen:
            got = tuple(x.strip() for x in s.split(","))
            if got != prof.header:
                raise IngestError(src.name, n, f"header {s[:80]!r} does not match profile {prof.name}",
                                  ",".join(prof.header))
            header_seen = True
            continue
        f = s.split(",")
        if len(f) != len(prof.columns):
            raise IngestError(src.name, n, f"{len(f)} fields, profile {prof.name} has {len(prof.columns)}",
                              ",".join(prof.header or prof.columns))
        rows.append(f)
        linenos.append(n)
    if not rows:
        raise IngestError(src.name, 0, "no data rows")
    a = np.array(rows, dtype=object)
    nt = 2 if prof.columns[0] == "date_dmy" else 1
    try:
        num = np.char.replace(np.char.replace(a[:, nt:].astype(str), "D", "E"), "d", "e").astype(float)
    except ValueError:
        for k, r in enumerate(rows):
            for x in r[nt:]:
                try:
                    float(x.replace("D", "E").replace("d", "e"))
                except ValueError:
                    raise IngestError(src.name, linenos[k], f"number unreadable: {x.strip()!r}") from None
        raise
    bad = ~np.isfinite(num).all(axis=1)
    if bad.any():
        raise IngestError(src.name, linenos[int(np.flatnonzero(bad)[0])], "non-finite value")
    if prof.columns[0] == "date_dmy":
        labels = _dmy_hms(a[:, 0], a[:, 1], linenos, src)
        scale = prof.time_scale
    else:
        scale = meta.get("time_scale", prof.time_scale).upper()
        labels = np.empty(len(rows), dtype="datetime64[ns]")
        for k, r in enumerate(rows):
            try:
                labels[k] = timescales.parse_iso(r[0])
            except ValueError as exc:
                raise IngestError(src.name, linenos[k], str(exc)) from None
    warnings = []
    frame = prof.frame
    if prof.name == "rgtops_csv":
        if "frame" in meta:
            try:
                frame = frames.canonical_frame(meta["frame"])
            except ValueError as exc:
                raise IngestError(src.name, 1, str(exc)) from None
        else:
            warnings.append("no '# frame:' line; GCRF assumed")
    if scale not in timescales.SCALES:
        raise IngestError(src.name, 1, f"time scale {scale!r} not supported", ", ".join(timescales.SCALES))
    obj = options.satellite or meta.get("object_id")
    if not obj:
        raise IngestError(src.name, 0, f"CSV profile {prof.name} names no object; give --satellite ID")
    d = np.diff(labels.astype(np.int64))
    if (d <= 0).any():
        k = int(np.flatnonzero(d <= 0)[0]) + 1
        raise IngestError(src.name, linenos[k], "epochs not strictly increasing")
    r = num[:, 0:3] * prof.position_to_m
    v = num[:, 3:6] * prof.velocity_to_mps
    tab = ephemeris_table(obj, labels, scale, r, v, frame, fmt=FORMAT, source_file=src.name,
                          source_sha256=src.sha256, orig_frame=meta.get("frame", prof.frame),
                          orig_time_scale=scale, source_line=linenos)
    utc = tab.column("epoch_utc").to_numpy().astype("datetime64[ns]")
    return ParseResult({"ephemeris": tab}, warnings, object_id=obj, time_start_utc=utc[0],
                       time_end_utc=utc[-1], meta={"format": f"csv_ephem:{prof.name}", "profile": prof.name})


def _dmy_hms(dates, times, linenos, src) -> np.ndarray:
    try:
        dmy = np.array([x.strip().split("/") for x in dates], dtype=np.int64)
        hms = np.array([x.strip().split(":") for x in times], dtype=float)
    except (ValueError, OverflowError):
        for k, (x, y) in enumerate(zip(dates, times)):
            try:
                ok = len(x.split("/")) == 3 and len(y.split(":")) == 3 \
                    and all(abs(int(p)) < 2**62 for p in x.strip().split("/")) \
                    and all(float(p) == float(p) for p in y.strip().split(":"))
            except ValueError:
                ok = False
            if not ok:
                raise IngestError(src.name, linenos[k], f"date/time unreadable: {x!r} {y!r}",
                                  "d/m/yyyy,hh:mm:ss") from None
        raise IngestError(src.name, 0, "date/time unreadable", "d/m/yyyy,hh:mm:ss") from None
    if dmy.ndim != 2 or dmy.shape[1] != 3 or hms.ndim != 2 or hms.shape[1] != 3:
        raise IngestError(src.name, 0, "date/time layout", "d/m/yyyy,hh:mm:ss")
    bad = ~np.isfinite(hms).all(axis=1) | (hms < 0).any(axis=1) | (dmy[:, 1] < 1) | (dmy[:, 1] > 12) | (dmy[:, 0] < 1) | (dmy[:, 0] > 31) | (hms[:, 0] > 23) \
        | (hms[:, 1] > 59) | (hms[:, 2] >= 61)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise IngestError(src.name, linenos[k], f"date/time out of range: {dates[k]} {times[k]}")
    return civil_to_labels(dmy[:, 2], dmy[:, 1], dmy[:, 0], hms[:, 0].astype(np.int64),
                           hms[:, 1].astype(np.int64), hms[:, 2])
