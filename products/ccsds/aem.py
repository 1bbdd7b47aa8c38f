"""CCSDS Attitude Ephemeris Message (AEM), KVN form: writer and parser.

Standard: CCSDS 504.0-B-1 (ADM 1.0, 2008) section 4 and CCSDS 504.0-B-2 (ADM 2.0) section 5. :func:`write_aem`
writes one segment (every epoch given, ``LINEAR``), :func:`write_aem_segments` several, each with its
own interpolation. The daily product uses the latter (:func:`compact_segments`): the smooth nominal
attitude every ``step_s`` with ``LAGRANGE`` interpolation, slews and target tracks at every epoch with
``LINEAR``, split where the attitude's rate jumps (flagged, or found where the interpolation fails: the
orbit frame turns at an impulsive burn). One segment reads::

    CCSDS_AEM_VERS = 1.0            (or 2.0)
    COMMENT ...
    CREATION_DATE = 2025-10-01T00:00:00.000000
    ORIGINATOR = RGTOPS
    META_START
    OBJECT_NAME = ...
    OBJECT_ID = ...
    CENTER_NAME = EARTH
    REF_FRAME_A = GCRF
    REF_FRAME_B = SC_BODY_1
    ATTITUDE_DIR = A2B
    TIME_SYSTEM = UTC
    START_TIME = ...
    STOP_TIME = ...
    ATTITUDE_TYPE = QUATERNION
    QUATERNION_TYPE = LAST          (1.0 only: ADM 2.0 dropped the keyword, its quaternions are
                                     always written scalar last, Q1 Q2 Q3 QC)
    INTERPOLATION_METHOD = LINEAR
    INTERPOLATION_DEGREE = 1
    META_STOP
    DATA_START
    <epoch> Q1 Q2 Q3 QC             (one line per epoch, 17 significant digits: float64 round-trips)
    DATA_STOP

Interpolation (:meth:`AemSegment.interpolate`): the standard names the method and degree
(``INTERPOLATION_METHOD`` / ``INTERPOLATION_DEGREE``, 504.0-B-1 table 4-3) but not how quaternions are
interpolated; here ``LAGRANGE`` of degree d interpolates each component over the d + 1 nearest records
(centred; the stencil's signs aligned with its first record) and normalises; ``LINEAR`` is the degree-1
case. Orekit, reading the same file, interpolates the rotation its own way; ``tests/test_aem.py``
compares the two on a product.

``ATTITUDE_DIR = A2B`` with the quaternion ``q_B_A`` of DESIGN.md (the rotation from frame A to frame
B; Orekit's ``Rotation`` from A to B has the same numbers). Epochs are UTC labels written with
microseconds (ISO ``YYYY-MM-DDThh:mm:ss.ffffff``, no ``Z`` in CCSDS KVN).

The parser reads any number of segments, COMMENT lines, either QUATERNION_TYPE, either direction
(``quaternions_a2b()`` returns scalar-last A→B quaternions in every case) and refuses what the standard
does not allow with :class:`AemFormatError` (file and 1-based line).
"""
from __future__ import annotations

import collections
import itertools
import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from ops.pointing import lagrange_quaternions   # the LAGRANGE interpolation of the segments

VERSIONS = ("1.0", "2.0")
HEADER_KEYS = ("CCSDS_AEM_VERS", "CREATION_DATE", "ORIGINATOR", "MESSAGE_ID")
META_KEYS = ("OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME_A", "REF_FRAME_B", "ATTITUDE_DIR",
             "TIME_SYSTEM", "START_TIME", "USEABLE_START_TIME", "USEABLE_STOP_TIME", "STOP_TIME",
             "ATTITUDE_TYPE", "QUATERNION_TYPE", "EULER_ROT_SEQ", "RATE_FRAME", "ANGVEL_FRAME",
             "INTERPOLATION_METHOD", "INTERPOLATION_DEGREE")
META_REQUIRED = ("OBJECT_NAME", "OBJECT_ID", "REF_FRAME_A", "REF_FRAME_B", "TIME_SYSTEM", "START_TIME",
                 "STOP_TIME", "ATTITUDE_TYPE")
_KV_RE = re.compile(r"^\s*([A-Z0-9_]+)\s*=\s*(.*?)\s*$")
_EPOCH_RE = re.compile(r"^\d{4}-(\d{2}-\d{2}|\d{3})T\d{2}:\d{2}:\d{2}(\.\d+)?Z?$")


class AemFormatError(ValueError):
    """An AEM text violates the standard: ``file``, 1-based ``line`` and ``reason``."""

    def __init__(self, file: str, line: int, reason: str):
        self.file, self.line, self.reason = file, line, reason
        super().__init__(f"{file}:{line}: {reason}" if line else f"{file}: {reason}")


@dataclass
class AemSegment:
    metadata: dict
    epochs_utc: np.ndarray             # datetime64[ns] labels in metadata TIME_SYSTEM
    values: np.ndarray                 # (N,4) as written in the file
    comments: list = field(default_factory=list)

    def quaternions_a2b(self) -> np.ndarray:
        """(N,4) scalar-last quaternions of the A→B rotation (``q_B_A``), whatever the file's order/direction."""
        q = np.asarray(self.values, float)
        if self.metadata.get("QUATERNION_TYPE", "LAST") == "FIRST":
            q = q[:, [1, 2, 3, 0]]
        if self.metadata.get("ATTITUDE_DIR", "A2B") == "B2A":
            q = q * np.array([-1.0, -1.0, -1.0, 1.0])
        return q

    def interpolation(self) -> tuple[str, int]:
        """(method, degree) of the segment: ``LINEAR`` (degree 1) when the metadata names none."""
        method = self.metadata.get("INTERPOLATION_METHOD", "LINEAR").upper()
        degree = int(self.metadata.get("INTERPOLATION_DEGREE", 1)) if method != "LINEAR" else 1
        return method, degree

    def interpolate(self, epochs) -> np.ndarray:
        """(M,4) A→B quaternions at ``epochs`` (datetime64 labels in the segment's TIME_SYSTEM, inside
        START_TIME..STOP_TIME's data span) by the segment's interpolation (module doc). Raises
        ValueError for a method other than LINEAR / LAGRANGE or an epoch outside the records."""
        method, degree = self.interpolation()
        if method not in ("LINEAR", "LAGRANGE"):
            raise ValueError(f"INTERPOLATION_METHOD {method}: LINEAR or LAGRANGE for quaternions")
        t_rec = (self.epochs_utc.astype("datetime64[ns]") - self.epochs_utc[0]).astype(np.int64) * 1e-9
        t = (np.asarray(epochs).astype("datetime64[ns]") - self.epochs_utc[0]).astype(np.int64) * 1e-9
        if t.size and (t.min() < -1e-9 or t.max() > t_rec[-1] + 1e-9):
            raise ValueError("interpolation epoch outside the segment's records")
        return lagrange_quaternions(t_rec, self.quaternions_a2b(), t, degree)


@dataclass
class AemFile:
    header: dict
    segments: list
    comments: list = field(default_factory=list)


@dataclass
class AemBlock:
    """One segment to write: increasing UTC labels, (N,4) ``q_B_A`` and its interpolation."""
    epochs_utc: np.ndarray
    q: np.ndarray
    method: str = "LINEAR"
    degree: int = 1


def compact_segments(t_s, q, smooth, *, step_s: float, degree: int, tolerance_rad: float,
                     max_splits: int = 32) -> list:
    """The daily AEM's segments as (record indices, method, degree), from N epochs ``t_s`` (s,
    increasing), their (N,4) quaternions and a boolean ``smooth`` per epoch (False where the attitude's
    rate may jump: slews, target tracks, epochs without roll).

    Each maximal run of smooth epochs becomes a ``LAGRANGE`` segment of ``degree`` holding one epoch
    every ``step_s`` (on the run's own grid) and its last, kept only if that interpolation gives every
    epoch of the run back within ``tolerance_rad``. A run that does not is split at its worst epoch,
    which is treated as non-smooth (a kink the flags do not know of: the orbit frame turns with the
    velocity at an impulsive burn), and its parts are tried again, up to ``max_splits`` times a day;
    what still fails, and runs too short, are written at every epoch, ``LINEAR``. Each run of
    non-smooth epochs becomes a ``LINEAR`` segment at every epoch, widened by one epoch on each side, so
    consecutive segments share their boundary epochs and the segments cover t_s[0]..t_s[-1] without a
    gap. ``step_s`` <= 0: one LINEAR segment of every epoch."""
    t = np.asarray(t_s, float)
    q = np.asarray(q, float)
    n = t.size
    if n == 0:
        return []
    if step_s <= 0:
        return [(np.arange(n), "LINEAR", 1)]
    sm = np.asarray(smooth, bool).copy()
    for _ in range(max_splits):
        segs, worst = _segments(t, q, sm, step_s, degree, tolerance_rad)
        if not worst:
            return segs
        sm[worst] = False
    return _segments(t, q, sm, step_s, degree, tolerance_rad, give_up=True)[0]


def _segments(t, q, sm, step_s, degree, tolerance_rad, give_up=False):
    """One pass of :func:`compact_segments`: (segments, the worst epoch of every smooth run whose
    LAGRANGE check failed — empty when none did; with ``give_up`` those runs are LINEAR instead)."""
    from ops.pointing import quat_angle_rad

    n = t.size
    cuts = np.flatnonzero(sm[1:] != sm[:-1]) + 1
    out, worst = [], []
    for a, b in zip(np.r_[0, cuts], np.r_[cuts, n]):
        if not sm[a]:
            out.append((np.arange(max(a - 1, 0), min(b + 1, n)), "LINEAR", 1))
            continue
        run = np.arange(a, b)
        k = np.floor((t[run] - t[a]) / step_s + 1e-9)
        keep = np.r_[True, k[1:] != k[:-1]]
        keep[-1] = True
        idx = run[keep]
        if idx.size > degree:
            back = lagrange_quaternions(t[idx], q[idx], t[run], degree)
            err = quat_angle_rad(back, q[run])
            if float(np.max(err)) <= tolerance_rad:
                out.append((idx, "LAGRANGE", int(degree)))
                continue
            if not give_up:
                worst.append(int(run[int(np.argmax(err))]))
                continue
        out.append((run, "LINEAR", 1))
    return out, worst


def _fmt_epoch(label) -> str:
    ns = np.datetime64(label, "ns").astype("int64")
    us = (int(ns) + 500) // 1000
    return np.datetime_as_string(np.datetime64(us, "us"), unit="us")


def _fmt_epochs(labels) -> list:
    ns = np.asarray(labels).astype("datetime64[ns]").astype("int64")
    us = (ns + 500) // 1000
    return list(np.datetime_as_string(us.astype("datetime64[us]"), unit="us"))


def _fmt_num(x: float) -> str:
    return format(float(x), ".16e")


def write_aem(epochs_utc, q_b_a, *, object_name: str, object_id: str, version: str = "1.0",
              originator: str = "RGTOPS", creation_utc=None, ref_frame_a: str = "GCRF",
              ref_frame_b: str = "SC_BODY_1", center_name: str = "EARTH", comments=()) -> str:
    """AEM KVN text for N epochs (UTC labels, increasing) and (N,4) scalar-last ``q_B_A`` (A = GCRF):
    one ``LINEAR`` segment (:func:`write_aem_segments`)."""
    return write_aem_segments([AemBlock(epochs_utc, q_b_a)], object_name=object_name, object_id=object_id,
                              version=version, originator=originator, creation_utc=creation_utc,
                              ref_frame_a=ref_frame_a, ref_frame_b=ref_frame_b, center_name=center_name,
                              comments=comments)


def write_aem_segments(blocks, *, object_name: str, object_id: str, version: str = "1.0",
                       originator: str = "RGTOPS", creation_utc=None, ref_frame_a: str = "GCRF",
                       ref_frame_b: str = "SC_BODY_1", center_name: str = "EARTH", comments=()) -> str:
    """AEM KVN text of one segment per :class:`AemBlock` (each: N >= 1 increasing UTC labels, (N,4)
    scalar-last ``q_B_A``, ``LINEAR`` or ``LAGRANGE`` and its degree; the interpolation keywords are
    written for N > 1). ``version`` "1.0" (CCSDS 504.0-B-1) or "2.0" (504.0-B-2). Raises ValueError for
    no segment, empty or non-finite input, non-increasing epochs or an unknown method."""
    if version not in VERSIONS:
        raise ValueError(f"AEM version {version!r}: valid {', '.join(VERSIONS)}")
    for what, v in (("object_name", object_name), ("object_id", object_id), ("originator", originator)):
        if not v or "\n" in v or "=" in v:
            raise ValueError(f"write_aem: {what} {v!r} is empty or holds '=' or a line break")
    blocks = list(blocks)
    if not blocks:
        raise ValueError("write_aem needs at least one segment")
    created = np.datetime64("now", "us") if creation_utc is None else creation_utc
    lines = [f"CCSDS_AEM_VERS = {version}"]
    lines += [f"COMMENT {c}" for c in comments]
    lines += [f"CREATION_DATE = {_fmt_epoch(created)}", f"ORIGINATOR = {originator}"]
    for blk in blocks:
        ep = np.asarray(blk.epochs_utc).astype("datetime64[ns]")
        q = np.asarray(blk.q, dtype=float)
        if ep.ndim != 1 or ep.size == 0 or q.shape != (ep.size, 4):
            raise ValueError("write_aem needs N >= 1 epochs and an (N,4) quaternion array")
        if not np.all(np.isfinite(q)):
            raise ValueError("write_aem: non-finite quaternion")
        if np.any(np.diff(ep.astype("int64")) <= 0):
            raise ValueError("write_aem: epochs must increase strictly")
        if blk.method not in ("LINEAR", "LAGRANGE") or int(blk.degree) < 1:
            raise ValueError(f"write_aem: interpolation {blk.method} {blk.degree}: LINEAR or LAGRANGE, degree >= 1")
        lines += ["",
                  "META_START",
                  f"OBJECT_NAME = {object_name}",
                  f"OBJECT_ID = {object_id}",
                  f"CENTER_NAME = {center_name}",
                  f"REF_FRAME_A = {ref_frame_a}",
                  f"REF_FRAME_B = {ref_frame_b}",
                  "ATTITUDE_DIR = A2B",
                  "TIME_SYSTEM = UTC",
                  f"START_TIME = {_fmt_epoch(ep[0])}",
                  f"STOP_TIME = {_fmt_epoch(ep[-1])}",
                  "ATTITUDE_TYPE = QUATERNION"]
        if version == "1.0":
            lines.append("QUATERNION_TYPE = LAST")
        if ep.size > 1:
            lines += [f"INTERPOLATION_METHOD = {blk.method}", f"INTERPOLATION_DEGREE = {int(blk.degree)}"]
        lines += ["META_STOP", "", "DATA_START"]
        eps = _fmt_epochs(ep)
        # one format call per line: the same text as _fmt_num on each component (format(x, ".16e"))
        lines += list(map("{} {:.16e} {:.16e} {:.16e} {:.16e}".format, eps, *q.T.tolist()))
        lines += ["DATA_STOP"]
    lines += [""]
    return "\n".join(lines)


def _parse_epoch(text: str, file: str, line: int) -> np.datetime64:
    if not _EPOCH_RE.match(text):
        raise AemFormatError(file, line, f"epoch {text!r} is not YYYY-MM-DDThh:mm:ss[.d] or YYYY-DDDThh:mm:ss[.d]")
    from ops.timescales import parse_iso

    try:
        return parse_iso(text)
    except ValueError as exc:
        raise AemFormatError(file, line, str(exc)) from None


_CAL_RE = re.compile(r"^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}(\.\d{1,9})?Z?$")


_SEP_26 = {4: ord("-"), 7: ord("-"), 10: ord("T"), 13: ord(":"), 16: ord(":"), 19: ord(".")}
_DIGITS_26 = [k for k in range(26) if k not in _SEP_26]


def _fixed_width_epochs(eps: list) -> np.ndarray | None:
    """``YYYY-MM-DDThh:mm:ss.ffffff`` epochs (the writer's form) → datetime64[ns], parsed as one
    (N, 26) byte array; None unless every epoch has exactly that form with a valid calendar date and
    hh < 24, mm < 60, ss < 60 (anything else takes the general path, with its checks and messages)."""
    n = len(eps)
    try:
        raw = "".join(eps).encode("ascii")
    except UnicodeEncodeError:
        return None
    if n == 0 or len(raw) != 26 * n:
        return None
    u = np.frombuffer(raw, dtype=np.uint8).reshape(n, 26)
    for k, c in _SEP_26.items():
        if np.any(u[:, k] != c):
            return None
    d = u[:, _DIGITS_26].astype(np.int64) - 48
    if np.any((d < 0) | (d > 9)):
        return None

    def num(a, b):  # digits a..b-1 of the 20 digit columns
        out = np.zeros(n, dtype=np.int64)
        for j in range(a, b):
            out = out * 10 + d[:, j]
        return out

    year, month, day = num(0, 4), num(4, 6), num(6, 8)
    hh, mm, ss, us = num(8, 10), num(10, 12), num(12, 14), num(14, 20)
    if np.any((month < 1) | (month > 12) | (day < 1) | (hh > 23) | (mm > 59) | (ss > 59)):
        return None
    first = ((year - 1970) * 12 + month - 1).astype("datetime64[M]")
    dim = ((first + 1).astype("datetime64[D]") - first.astype("datetime64[D]")).astype(np.int64)
    if np.any(day > dim):
        return None
    days = first.astype("datetime64[D]").astype(np.int64) + day - 1
    ns = (((days * 24 + hh) * 60 + mm) * 60 + ss) * 1_000_000_000 + us * 1000
    return ns.astype("datetime64[ns]")


_NUM_TEXT_RE = re.compile(r"[0-9.eE+\- ]*")


def _values_fast(rows: list) -> np.ndarray | None:
    """The (N, 4) numbers of the data rows parsed in C (``numpy.fromstring``, correctly rounded like
    ``float``) when the text holds only decimal-number characters and gives exactly 4 numbers per row;
    None otherwise (the general path parses field by field, with its messages)."""
    text = " ".join(itertools.chain.from_iterable(r[1:] for r in rows))
    if not _NUM_TEXT_RE.fullmatch(text):
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")      # a malformed number stops the parse: the count tells
            v = np.fromstring(text, dtype=float, sep=" ")
    except ValueError:                           # numpy 2: unparsed text left over
        return None
    if v.size != 4 * len(rows) or any(len(r) != 5 for r in rows):
        return None
    return v.reshape(len(rows), 4)


def _convert_rows(rows: list, row_lines: list, file: str) -> tuple[np.ndarray, np.ndarray]:
    """Epochs (datetime64[ns]) and (N,4) values of a data section; vectorized for calendar epochs."""
    eps = [r[0] for r in rows]
    ep = _fixed_width_epochs(eps)
    if ep is not None:
        pass
    elif all(_CAL_RE.match(e) for e in eps):
        try:
            ep = np.array([e.rstrip("Z") for e in eps], dtype="datetime64[ns]")
        except ValueError:
            ep = None
        if ep is not None:
            back = np.datetime_as_string(ep, unit="s")
            bad = np.flatnonzero(back != np.array([e[:19] for e in eps]))
            if bad.size:  # numpy normalises e.g. 2025-02-30 or hour 24; the standard does not
                raise AemFormatError(file, row_lines[int(bad[0])], f"epoch {eps[int(bad[0])]!r} is not a valid calendar time")
    else:
        ep = None
    if ep is None:
        ep = np.array([_parse_epoch(e, file, ln) for e, ln in zip(eps, row_lines)], dtype="datetime64[ns]")
    vals = _values_fast(rows)
    try:
        if vals is None:
            vals = np.array([r[1:] for r in rows], dtype=float)
    except ValueError:
        for r, ln in zip(rows, row_lines):
            try:
                [float(x) for x in r[1:]]
            except ValueError:
                raise AemFormatError(file, ln, f"not a number in {' '.join(r)[:60]!r}") from None
        raise
    fin = ~np.all(np.isfinite(vals), axis=1)
    if fin.any():
        raise AemFormatError(file, row_lines[int(np.argmax(fin))], "non-finite quaternion component")
    nrm = np.linalg.norm(vals, axis=1)
    bad = np.abs(nrm - 1.0) > 1e-6
    if bad.any():
        k = int(np.argmax(bad))
        raise AemFormatError(file, row_lines[k], f"quaternion norm {nrm[k]:.9f} is not 1")
    return ep, vals


def _data_block(lines: list, start: int):
    """Fast path of a data section beginning at 0-based index ``start`` (the line after DATA_START):
    (rows, 1-based line numbers) when every line up to an exact ``DATA_STOP`` line is an epoch and
    four fields (what the line-by-line loop accepts there); None otherwise (blank or COMMENT lines,
    defects: the loop reads them one by one, with its messages)."""
    try:
        stop = lines.index("DATA_STOP", start)
    except ValueError:
        return None
    rows = [ln.split() for ln in lines[start:stop]]
    if not all(len(r) == 5 and r[0][:1].isdigit() for r in rows):
        return None
    return rows, list(range(start + 1, stop + 1))


def parse_aem(text: str | bytes, file: str = "aem") -> AemFile:
    """Parse AEM KVN text (quaternion segments). Raises :class:`AemFormatError`."""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise AemFormatError(file, text[:exc.start].count(b"\n") + 1, "not UTF-8/ASCII text") from None
    lines = text.splitlines()
    header: dict = {}
    comments: list = []
    segments: list = []
    state = "header"
    meta: dict = {}
    seg_comments: list = []
    rows: list = []
    row_lines: list = []
    it = enumerate(lines, start=1)
    for i, raw in it:
        s = raw.strip()
        if not s:
            continue
        if s.startswith("COMMENT"):
            (comments if state == "header" else seg_comments).append(s[7:].strip())
            continue
        if state == "header":
            if s == "META_START":
                missing = [k for k in ("CCSDS_AEM_VERS", "CREATION_DATE", "ORIGINATOR") if k not in header]
                if missing:
                    raise AemFormatError(file, i, f"header lacks {', '.join(missing)} before META_START")
                state, meta, seg_comments = "meta", {}, []
                continue
            m = _KV_RE.match(s)
            if not m:
                raise AemFormatError(file, i, f"expected KEY = value in the header, found {s[:40]!r}")
            k, v = m.groups()
            if k not in HEADER_KEYS:
                raise AemFormatError(file, i, f"{k} is not an AEM header keyword ({', '.join(HEADER_KEYS)})")
            if not header and k != "CCSDS_AEM_VERS":
                raise AemFormatError(file, i, "the first keyword must be CCSDS_AEM_VERS")
            if k == "CCSDS_AEM_VERS" and v not in VERSIONS:
                raise AemFormatError(file, i, f"CCSDS_AEM_VERS {v!r}: supported {', '.join(VERSIONS)}")
            header[k] = v
        elif state == "meta":
            if s == "META_STOP":
                missing = [k for k in META_REQUIRED if k not in meta]
                if missing:
                    raise AemFormatError(file, i, f"metadata lacks {', '.join(missing)}")
                if meta["ATTITUDE_TYPE"] != "QUATERNION":
                    raise AemFormatError(file, i, f"ATTITUDE_TYPE {meta['ATTITUDE_TYPE']} not supported "
                                                  "(QUATERNION only)")
                if header["CCSDS_AEM_VERS"] == "1.0" and "QUATERNION_TYPE" not in meta:
                    raise AemFormatError(file, i, "AEM 1.0 with ATTITUDE_TYPE = QUATERNION needs QUATERNION_TYPE")
                if meta.get("ATTITUDE_DIR", "A2B") not in ("A2B", "B2A"):
                    raise AemFormatError(file, i, f"ATTITUDE_DIR {meta['ATTITUDE_DIR']!r}: A2B or B2A")
                state = "between"
                continue
            m = _KV_RE.match(s)
            if not m:
                raise AemFormatError(file, i, f"expected KEY = value in the metadata, found {s[:40]!r}")
            k, v = m.groups()
            if k not in META_KEYS:
                raise AemFormatError(file, i, f"{k} is not an AEM metadata keyword")
            if k == "QUATERNION_TYPE" and v not in ("FIRST", "LAST"):
                raise AemFormatError(file, i, f"QUATERNION_TYPE {v!r}: FIRST or LAST")
            if k == "INTERPOLATION_METHOD" and v.upper() not in ("LINEAR", "LAGRANGE", "HERMITE"):
                raise AemFormatError(file, i, f"INTERPOLATION_METHOD {v!r}: LINEAR, LAGRANGE or HERMITE")
            if k == "INTERPOLATION_DEGREE" and not (v.isdigit() and int(v) >= 1):
                raise AemFormatError(file, i, f"INTERPOLATION_DEGREE {v!r} is not a positive integer")
            if k in ("START_TIME", "STOP_TIME", "USEABLE_START_TIME", "USEABLE_STOP_TIME"):
                _parse_epoch(v, file, i)
            meta[k] = v
        elif state == "between":
            if s != "DATA_START":
                raise AemFormatError(file, i, f"expected DATA_START after META_STOP, found {s[:40]!r}")
            state, rows, row_lines = "data", [], []
            block = _data_block(lines, i)
            if block is not None:   # the whole section at once; DATA_STOP is the next line read
                rows, row_lines = block
                collections.deque(itertools.islice(it, len(rows)), maxlen=0)
        elif state == "data":
            if s == "DATA_STOP":
                if not rows:
                    raise AemFormatError(file, i, "empty data section")
                ep, vals = _convert_rows(rows, row_lines, file)
                if np.any(np.diff(ep.astype("int64")) < 0):
                    j = int(np.argmax(np.diff(ep.astype("int64")) < 0)) + 1
                    raise AemFormatError(file, row_lines[j], "epochs go backwards")
                t0 = _parse_epoch(meta["START_TIME"], file, 0)
                t1 = _parse_epoch(meta["STOP_TIME"], file, 0)
                if ep[0] < t0 or ep[-1] > t1:
                    raise AemFormatError(file, row_lines[0] if ep[0] < t0 else row_lines[-1],
                                         "data epoch outside START_TIME..STOP_TIME")
                segments.append(AemSegment(dict(meta), ep, vals, seg_comments))
                state = "after"
                continue
            parts = s.split()
            if len(parts) != 5:
                raise AemFormatError(file, i, f"quaternion line needs an epoch and 4 numbers, found {len(parts)} fields")
            rows.append(parts)
            row_lines.append(i)
        else:  # after a segment
            if s == "META_START":
                state, meta, seg_comments = "meta", {}, []
                continue
            raise AemFormatError(file, i, f"expected META_START or end of file, found {s[:40]!r}")
    if state != "after":
        raise AemFormatError(file, len(lines), f"file ends inside the {state} section" if segments or state != "header"
                             else "no segment (META_START missing)")
    return AemFile(header, segments, comments)


DEFAULT_TOLERANCE_ARCSEC = 0.01   # [attitude] aem_tolerance_arcsec's default (demo.toml; tests/test_layers.py)
ARCSEC_PER_RAD = 180.0 * 3600.0 / np.pi


def check_against(f: AemFile, epochs_utc, q, tolerance_arcsec: float) -> tuple[bool, str, dict]:
    """An AEM against the stored attitude it was written from (N UTC labels, (N,4) ``q_B_A``):
    every record equals the stored quaternion at its epoch (max |dq| < 1e-12: the text carries every
    bit), every stored epoch lies in a segment, and each segment's interpolation (module doc) gives the
    stored attitude back within ``tolerance_arcsec`` (rotation angle). Returns (ok, message, figures)."""
    from ops.pointing import quat_angle_rad

    ep = np.asarray(epochs_utc).astype("datetime64[us]").astype("datetime64[ns]")
    q = np.asarray(q, float)
    covered = np.zeros(ep.size, bool)
    rec_err, interp_err, records, problems = 0.0, 0.0, 0, []
    for k, seg in enumerate(f.segments):
        idx = np.searchsorted(ep, seg.epochs_utc)
        idx_c = np.clip(idx, 0, max(ep.size - 1, 0))
        records += seg.epochs_utc.size
        if ep.size == 0 or not np.array_equal(ep[idx_c], seg.epochs_utc):
            problems.append(f"segment {k + 1}: a record has no stored quaternion at its epoch")
            continue
        rec_err = max(rec_err, float(np.abs(seg.quaternions_a2b() - q[idx_c]).max()))
        inside = np.flatnonzero((ep >= seg.epochs_utc[0]) & (ep <= seg.epochs_utc[-1]))
        covered[inside] = True
        try:
            back = seg.interpolate(ep[inside])
        except ValueError as exc:
            problems.append(f"segment {k + 1}: {exc}")
            continue
        interp_err = max(interp_err, float(np.max(quat_angle_rad(back, q[inside]), initial=0.0)) * ARCSEC_PER_RAD)
    if not covered.all():
        problems.append(f"{int((~covered).sum())} stored epochs outside every segment")
    figs = {"segments": len(f.segments), "records": records, "epochs_checked": int(covered.sum()),
            "max_record_dq": rec_err, "max_interpolation_error_arcsec": interp_err,
            "tolerance_arcsec": float(tolerance_arcsec)}
    ok = not problems and rec_err < 1e-12 and interp_err <= tolerance_arcsec
    msg = (f"AEM {f.header.get('CCSDS_AEM_VERS')}: {len(f.segments)} segment(s), {records} records vs "
           f"{ep.size} stored quaternions, max |dq| {rec_err:.1e}; interpolated at {int(covered.sum())} stored "
           f"epochs: max {interp_err:.1e} arcsec (tolerance {tolerance_arcsec})" + "".join(f"; {p}" for p in problems))
    return ok, msg, figs


def verify_product(path, warehouse, date: str, config: dict | None = None) -> tuple[bool, str]:
    """products.verify hook: parse ``path`` back and check it against ``attitude_quaternions`` of ``date``
    (:func:`check_against`, with the run's [attitude] aem_tolerance_arcsec, else
    :data:`DEFAULT_TOLERANCE_ARCSEC`)."""
    from pathlib import Path

    path = Path(path)
    f = parse_aem(path.read_bytes(), path.name)
    tab = warehouse.read("attitude_quaternions", [date])
    ep = np.asarray(tab.column("epoch_utc").to_numpy()).astype("datetime64[us]").astype("datetime64[ns]")
    o = np.argsort(ep)
    q = np.stack([tab.column(c).to_numpy() for c in ("q_x", "q_y", "q_z", "q_w")], axis=1)[o]
    tol = float(config["attitude"]["aem_tolerance_arcsec"]) if config else DEFAULT_TOLERANCE_ARCSEC
    ok, msg, _ = check_against(f, ep[o], q, tol)
    return ok, msg
