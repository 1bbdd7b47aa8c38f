"""ILRS Consolidated Prediction Format (CPF) v1 and v2 (Ricklefs, ILRS CPF specification v1.01 and v2.0).

Records used: ``H1`` (``CPF``, format version, provider, production date, target name), ``H2`` (ids,
start/end, step [s], ..., reference frame: 0 = geocentric true body-fixed, i.e. ITRF), ``10`` position
records ``10 dir MJD SoD leap x y z`` (UTC MJD and seconds of day, Earth-fixed x, y, z in m),
``00`` comments and ``99`` end; other record types (velocity ``20``, corrections ``30``, ...) are skipped.
Only direction flag 0 (instantaneous vector) records are stored. The time scale is UTC.

CPF v1/v2 position-only predictions carry no velocity: velocities are **derived** as the time derivative of
the 10-point Lagrange interpolant through the neighbouring positions (centred window, shifted at the ends;
the ILRS recommends 10-point Lagrange interpolation for CPF), evaluated at each node, in ITRF, then
converted to GCRF like any Earth-fixed state. Those rows carry ``velocity_derived = true``.
Object id: ``--satellite`` if given, else the H1 target name.
"""
from __future__ import annotations

import numpy as np

from pipeline.ephemeris_io import ephemeris_table
from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile

FORMAT = "cpf"
LAGRANGE_POINTS = 10


def detect(head: bytes, name: str) -> bool:
    first = head.lstrip().split(b"\n", 1)[0].split()
    return len(first) >= 3 and first[0].upper() == b"H1" and first[1].upper() == b"CPF"


def lagrange_derivative_at_nodes(t_s: np.ndarray, y: np.ndarray, m: int = LAGRANGE_POINTS) -> np.ndarray:
    """dy/dt at every node of (t_s, y) from the m-point Lagrange polynomial through the nearest nodes.

    Differentiation matrix of the barycentric form (Berrut & Trefethen 2004, eq. 9.4):
    D_jk = (w_k / w_j) / (x_j - x_k) for k ≠ j, D_jj = Σ_{k≠j} 1 / (x_j - x_k). ``y`` is (N,) or (N,d)."""
    t = np.asarray(t_s, dtype=float)
    yy = np.asarray(y, dtype=float)
    n = t.size
    m = min(m, n)
    if m < 2:
        raise ValueError("need at least 2 nodes")
    start = np.clip(np.arange(n) - (m - 1) // 2, 0, n - m)
    idx = start[:, None] + np.arange(m)[None, :]          # (n, m) window
    j = np.arange(n) - start                               # position of the node in its window
    x = t[idx] - t[:, None]                                # centred for conditioning
    diff = x[:, :, None] - x[:, None, :]                   # (n, m, m)
    eye = np.eye(m, dtype=bool)[None]
    diff = np.where(eye, 1.0, diff)
    w = 1.0 / np.prod(diff, axis=2)                        # barycentric weights (n, m)
    xj = x[np.arange(n), j]
    dx = xj[:, None] - x                                   # (n, m)
    self_mask = np.arange(m)[None, :] == j[:, None]
    dx_safe = np.where(self_mask, 1.0, dx)
    wj = w[np.arange(n), j]
    D = np.where(self_mask, 0.0, (w / wj[:, None]) / dx_safe)
    D[np.arange(n), j] = np.where(self_mask, 0.0, 1.0 / dx_safe).sum(axis=1)
    yw = yy[idx]                                           # (n, m, d)
    return np.einsum("nm,nm...->n...", D, yw)


def parse(data: bytes, source: SourceFile, options: IngestOptions) -> ParseResult:
    src = source
    text = data.decode("ascii", errors="replace")
    version = None
    target = None
    frame_code = 0
    mjd, sod, xyz, lines, leaps = [], [], [], [], []
    ended = False
    dirs_skipped = 0
    for n, ln in enumerate(text.splitlines(), start=1):
        f = ln.split()
        if not f:
            continue
        rec = f[0].upper()
        if rec == "H1":
            if len(f) < 4 or f[1].upper() != "CPF":
                raise IngestError(src.name, n, "H1 record must start 'H1 CPF <version>'")
            version = f[2]
            if version not in ("1", "2"):
                raise IngestError(src.name, n, f"CPF version {version!r} not supported", "1 or 2")
            target = f[10] if version == "2" and len(f) > 10 else (f[9] if len(f) > 9 else f[-1])
        elif rec == "H2":
            try:
                frame_code = int(f[19]) if len(f) > 19 else 0
            except ValueError:
                raise IngestError(src.name, n, f"H2 reference frame unreadable: {f[19]!r}") from None
            if frame_code != 0:
                raise IngestError(src.name, n, f"CPF reference frame {frame_code} not supported",
                                  "0 (geocentric true body-fixed)")
        elif rec == "10":
            if version is None:
                raise IngestError(src.name, n, "position record before the H1 header")
            if len(f) < 8:
                raise IngestError(src.name, n, f"position record has {len(f)} fields, expected 8",
                                  "10 dir MJD SoD leap x y z")
            try:
                d = int(f[1])
                vals = (int(f[2]), float(f[3]), int(f[4]), float(f[5]), float(f[6]), float(f[7]))
            except ValueError:
                raise IngestError(src.name, n, f"position record unreadable: {ln.strip()[:80]!r}",
                                  "10 dir MJD SoD leap x y z") from None
            if not (15020 <= vals[0] <= 88069 and 0.0 <= vals[1] < 86401.0 and abs(vals[2]) <= 1):
                raise IngestError(src.name, n, f"MJD {vals[0]} / seconds of day {vals[1]} / leap flag {vals[2]} "
                                  "out of range", "MJD 15020..88069 (1900-2100), 0 <= SoD < 86401, leap -1..1")
            if d != 0:
                dirs_skipped += 1
                continue
            mjd.append(vals[0])
            sod.append(vals[1])
            leaps.append(vals[2])
            xyz.append(vals[3:6])
            lines.append(n)
        elif rec == "99":
            ended = True
            break
        elif rec in ("00", "H3", "H4", "H5", "H9", "20", "30", "40", "50", "60", "70"):
            continue
        else:
            raise IngestError(src.name, n, f"unknown CPF record type {f[0]!r}")
    if version is None:
        raise IngestError(src.name, 1, "no H1 header")
    if not ended:
        raise IngestError(src.name, len(text.splitlines()), "file ends without the '99' end record (truncated?)")
    if len(mjd) < 2:
        raise IngestError(src.name, 0, "fewer than 2 position records")
    warnings = [f"velocities derived from positions ({LAGRANGE_POINTS}-point Lagrange derivative)"]
    if dirs_skipped:
        warnings.append(f"{dirs_skipped} records with direction flag 1/2 (transmit/receive) skipped")
    if any(leaps):
        warnings.append("leap-second flag set on some records")
    day = (np.array(mjd, dtype=np.int64) - 40587).astype("datetime64[D]").astype("datetime64[ns]")
    labels = day + np.round(np.array(sod) * 1e9).astype(np.int64).astype("timedelta64[ns]")
    ns = labels.astype(np.int64)
    if (np.diff(ns) <= 0).any():
        k = int(np.flatnonzero(np.diff(ns) <= 0)[0]) + 1
        raise IngestError(src.name, lines[k], "epochs not strictly increasing")
    r = np.array(xyz, dtype=float)
    t_rel = (ns - ns[0]) / 1e9
    v = lagrange_derivative_at_nodes(t_rel, r)
    obj = options.satellite or target or "unknown"
    tab = ephemeris_table(obj, labels, "UTC", r, v, "ITRF", fmt=FORMAT, source_file=src.name,
                          source_sha256=src.sha256, orig_frame="ITRF (CPF frame 0)", orig_time_scale="UTC",
                          source_line=lines, velocity_derived=True)
    utc = tab.column("epoch_utc").to_numpy().astype("datetime64[ns]")
    return ParseResult({"ephemeris": tab}, warnings, object_id=obj, time_start_utc=utc[0],
                       time_end_utc=utc[-1], meta={"format": "cpf", "version": version})
