"""CCSDS Attitude Ephemeris Message (AEM), KVN form: writer and parser.

Standard: CCSDS 504.0-B-1 (ADM 1.0, 2008) section 4 and CCSDS 504.0-B-2 (ADM 2.0) section 5. The
writer produces one segment::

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


@dataclass
class AemFile:
    header: dict
    segments: list
    comments: list = field(default_factory=list)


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
    """AEM KVN text for N epochs (UTC labels, increasing) and (N,4) scalar-last ``q_B_A`` (A = GCRF).

    ``version`` "1.0" (CCSDS 504.0-B-1) or "2.0" (504.0-B-2). Raises ValueError for empty or
    non-finite input or non-increasing epochs."""
    if version not in VERSIONS:
        raise ValueError(f"AEM version {version!r}: valid {', '.join(VERSIONS)}")
    ep = np.asarray(epochs_utc).astype("datetime64[ns]")
    q = np.asarray(q_b_a, dtype=float)
    if ep.ndim != 1 or ep.size == 0 or q.shape != (ep.size, 4):
        raise ValueError("write_aem needs N >= 1 epochs and an (N,4) quaternion array")
    if not np.all(np.isfinite(q)):
        raise ValueError("write_aem: non-finite quaternion")
    if np.any(np.diff(ep.astype("int64")) <= 0):
        raise ValueError("write_aem: epochs must increase strictly")
    for what, v in (("object_name", object_name), ("object_id", object_id), ("originator", originator)):
        if not v or "\n" in v or "=" in v:
            raise ValueError(f"write_aem: {what} {v!r} is empty or holds '=' or a line break")
    created = np.datetime64("now", "us") if creation_utc is None else creation_utc
    lines = [f"CCSDS_AEM_VERS = {version}"]
    lines += [f"COMMENT {c}" for c in comments]
    lines += [f"CREATION_DATE = {_fmt_epoch(created)}", f"ORIGINATOR = {originator}", "",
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
        lines += ["INTERPOLATION_METHOD = LINEAR", "INTERPOLATION_DEGREE = 1"]
    lines += ["META_STOP", "", "DATA_START"]
    eps = _fmt_epochs(ep)
    # one format call per line: the same text as _fmt_num on each component (format(x, ".16e"))
    lines += list(map("{} {:.16e} {:.16e} {:.16e} {:.16e}".format, eps, *q.T.tolist()))
    lines += ["DATA_STOP", ""]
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


def verify_product(path, warehouse, date: str) -> tuple[bool, str]:
    """products.verify hook: parse ``path`` back and compare with ``attitude_quaternions`` of ``date``
    (same epochs to the microsecond, quaternions within 1e-12)."""
    from pathlib import Path

    path = Path(path)
    f = parse_aem(path.read_bytes(), path.name)
    if len(f.segments) != 1:
        return False, f"{len(f.segments)} segments, expected 1"
    seg = f.segments[0]
    tab = warehouse.read("attitude_quaternions", [date])
    ep = np.asarray(tab.column("epoch_utc").to_numpy()).astype("datetime64[us]").astype("datetime64[ns]")
    o = np.argsort(ep)
    q = np.stack([tab.column(c).to_numpy() for c in ("q_x", "q_y", "q_z", "q_w")], axis=1)[o]
    if seg.epochs_utc.size != ep.size or not np.array_equal(seg.epochs_utc, ep[o]):
        return False, f"AEM epochs ({seg.epochs_utc.size}) differ from attitude_quaternions ({ep.size})"
    err = float(np.abs(seg.quaternions_a2b() - q).max())
    ok = err < 1e-12
    return ok, f"AEM {f.header['CCSDS_AEM_VERS']}: {ep.size} quaternions vs attitude_quaternions, max |dq| {err:.1e}"
