"""CCSDS Orbit Ephemeris Message (OEM), KVN and XML, versions 1.0/2.0/3.0 (CCSDS 502.0-B-2/-B-3, ch. 5;
NDM/XML 505.0-B).

Read:

- KVN: header keywords; any number of segments ``META_START``..``META_STOP`` each with its own
  OBJECT_NAME/OBJECT_ID/CENTER_NAME/REF_FRAME/TIME_SYSTEM; ``COMMENT`` lines anywhere; data lines
  ``epoch x y z vx vy vz [ax ay az]`` (km, km/s, km/s²); ``COVARIANCE_START``..``COVARIANCE_STOP`` blocks
  with several ``EPOCH``/``COV_REF_FRAME`` matrices of 21 lower-triangular values (blank lines allowed).
- XML: ``<oem>`` alone or inside ``<ndm>`` (namespaces ignored), ``<segment><metadata>..<data>`` with
  ``<stateVector>`` (optional ``X_DDOT``..) and ``<covarianceMatrix>`` (``CX_X``..``CZ_DOT_Z_DOT``);
  ``units`` attributes (km, m, km/s, m/s, km/s**2, m/s**2) are honoured. Parsed with ``defusedxml``.
- Epochs ``YYYY-MM-DDThh:mm:ss[.f][Z]`` or day-of-year ``YYYY-DDDThh:mm:ss[.f][Z]``; time systems UTC, TAI,
  TT, GPS (others refused). Frames EME2000/J2000, ICRF/GCRF, ITRF*, TEME (:func:`ops.frames.canonical_frame`);
  CENTER_NAME must be EARTH (an ephemeris about another body is refused with that reason).
- Uneven spacing is kept. A repeated epoch (segment boundary, or a repeated last line) keeps the later
  record and is reported as a warning; a decreasing epoch inside a segment is an error.

Rows go to ``ephemeris`` (GCRF and ITRF, SI) and ``oem_covariance`` (m², m²/s, m²/s², as given in the
matrix's frame). Accelerations are kept in the segment's frame, in m/s².
"""
from __future__ import annotations

import re

import numpy as np
import pyarrow as pa

from ops import frames, timescales
from pipeline.ephemeris_io import ephemeris_table
from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile
from schemas.oem_covariance import COV_ELEMENTS

FORMAT = "oem"
SCALES = ("UTC", "TAI", "TT", "GPS")
VERSIONS = ("1.0", "2.0", "3.0")
_XML_RE = re.compile(rb"<(?:[A-Za-z_][\w.-]*:)?oem[\s>]")
_NAMES = ["X", "Y", "Z", "X_DOT", "Y_DOT", "Z_DOT"]
_XML_COV = [f"C{_NAMES[i]}_{_NAMES[j]}" for i in range(6) for j in range(i + 1)]
_UNIT_FACTOR = {"km": 1e3, "m": 1.0, "km/s": 1e3, "m/s": 1.0, "km/s**2": 1e3, "km/s^2": 1e3, "km/s2": 1e3,
                "m/s**2": 1.0, "m/s^2": 1.0, "m/s2": 1.0}
DATA_LAYOUT = "EPOCH X Y Z X_DOT Y_DOT Z_DOT [X_DDOT Y_DDOT Z_DDOT]  (km, km/s, km/s**2)"


def detect(head: bytes, name: str) -> bool:
    text = head.lstrip(b"\xef\xbb\xbf")
    for ln in text.splitlines():
        s = ln.strip()
        if not s or s.startswith(b"COMMENT"):
            continue
        if s.startswith(b"CCSDS_OEM_VERS"):
            return True
        break
    return text.lstrip().startswith(b"<") and bool(_XML_RE.search(text))


class _Segment:
    def __init__(self, index: int, line: int):
        self.index, self.line = index, line
        self.meta: dict[str, str] = {}
        self.epochs: list[str] = []
        self.values: list[list[float]] = []
        self.lines: list[int] = []
        self.covs: list[dict] = []
        self.comments: list[str] = []


def _kvn(lines: list[str], src: SourceFile) -> tuple[dict, list[_Segment]]:
    header: dict[str, str] = {}
    segs: list[_Segment] = []
    state = "header"
    seg = None
    cov = None
    for n, raw in enumerate(lines, start=1):
        s = raw.strip()
        if not s:
            continue
        if s.startswith("COMMENT"):
            if seg is not None:
                seg.comments.append(s[7:].strip())
            continue
        if s == "META_START":
            if state in ("meta", "cov"):
                raise IngestError(src.name, n, f"META_START inside {'metadata' if state == 'meta' else 'a covariance block'}")
            seg = _Segment(len(segs), n)
            segs.append(seg)
            state = "meta"
            continue
        if s == "META_STOP":
            if state != "meta":
                raise IngestError(src.name, n, "META_STOP without META_START")
            state = "data"
            continue
        if s == "COVARIANCE_START":
            if state != "data":
                raise IngestError(src.name, n, "COVARIANCE_START outside a segment's data")
            state, cov = "cov", None
            continue
        if s == "COVARIANCE_STOP":
            if state != "cov":
                raise IngestError(src.name, n, "COVARIANCE_STOP without COVARIANCE_START")
            if cov is not None and len(cov["values"]) != 21:
                raise IngestError(src.name, n, f"covariance matrix at line {cov['line']} has {len(cov['values'])} "
                                  "values, expected 21 (lower triangle of 6x6)")
            state = "data"
            continue
        if state in ("header", "meta") or (state == "cov" and "=" in s):
            if "=" not in s:
                raise IngestError(src.name, n, f"expected KEY = value, got {s[:40]!r}")
            k, v = (x.strip() for x in s.split("=", 1))
            v = re.sub(r"\s*\[[^\]]*\]\s*$", "", v)  # optional [units]
            if state == "header":
                header[k] = v
            elif state == "meta":
                seg.meta[k] = v
            else:
                if k == "EPOCH":
                    if cov is not None and len(cov["values"]) != 21:
                        raise IngestError(src.name, n, f"covariance matrix at line {cov['line']} has "
                                          f"{len(cov['values'])} values, expected 21")
                    cov = {"epoch": v, "frame": None, "values": [], "line": n}
                    seg.covs.append(cov)
                elif k == "COV_REF_FRAME":
                    if cov is None:
                        raise IngestError(src.name, n, "COV_REF_FRAME before EPOCH in covariance block")
                    cov["frame"] = v
                else:
                    raise IngestError(src.name, n, f"unexpected keyword {k!r} in covariance block")
            continue
        if state == "cov":
            if cov is None:
                raise IngestError(src.name, n, "covariance values before EPOCH")
            try:
                cov["values"] += [float(x) for x in s.split()]
            except ValueError:
                raise IngestError(src.name, n, f"covariance value unreadable: {s[:60]!r}") from None
            continue
        # a data line
        parts = s.split()
        if len(parts) not in (7, 10):
            raise IngestError(src.name, n, f"data line has {len(parts)} fields, expected 7 or 10", DATA_LAYOUT)
        try:
            vals = [float(x) for x in parts[1:]]
        except ValueError:
            raise IngestError(src.name, n, f"number unreadable in {s[:80]!r}", DATA_LAYOUT) from None
        if len(vals) == 6:
            vals += [np.nan] * 3
        seg.epochs.append(parts[0])
        seg.values.append(vals)
        seg.lines.append(n)
    if state == "meta":
        raise IngestError(src.name, len(lines), "file ends inside a metadata block (truncated?)")
    if state == "cov":
        raise IngestError(src.name, len(lines), "file ends inside a covariance block (truncated?)")
    return header, segs


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1].split(":")[-1]


def _xml(data: bytes, src: SourceFile) -> tuple[dict, list[_Segment]]:
    from defusedxml import ElementTree as DET
    from xml.etree.ElementTree import ParseError

    try:
        # no DTD at all (an OEM needs none): refuses external DTD references as well as entity declarations
        root = DET.fromstring(data, forbid_dtd=True)
    except ParseError as exc:
        line = exc.position[0] if getattr(exc, "position", None) else 0
        raise IngestError(src.name, line, f"malformed XML: {exc}") from None
    except Exception as exc:  # defusedxml refusals (DTDs, entities, external references)
        line = data[:max(data.find(b"<!"), 0)].count(b"\n") + 1 if b"<!" in data else 0
        raise IngestError(src.name, line, f"XML refused by the safe parser (no DTD/entities): "
                          f"{type(exc).__name__}: {exc}") from None
    oems = [root] if _local(root.tag) == "oem" else [e for e in root.iter() if _local(e.tag) == "oem"]
    if not oems:
        raise IngestError(src.name, 1, "no <oem> element", "<oem> or <ndm><oem>...</oem></ndm>")
    nl = np.flatnonzero(np.frombuffer(data, dtype=np.uint8) == 10)
    sv_pos = [m.start() for m in re.finditer(rb"<(?:[\w.-]+:)?stateVector\b", data)]
    sv_lines = list(np.searchsorted(nl, sv_pos) + 1)
    cv_pos = [m.start() for m in re.finditer(rb"<(?:[\w.-]+:)?covarianceMatrix\b", data)]
    cv_lines = list(np.searchsorted(nl, cv_pos) + 1)
    sg_pos = [m.start() for m in re.finditer(rb"<(?:[\w.-]+:)?segment\b", data)]
    sg_lines = list(np.searchsorted(nl, sg_pos) + 1)
    header: dict[str, str] = {}
    segs: list[_Segment] = []
    isv = icv = 0
    for oem in oems:
        header.setdefault("CCSDS_OEM_VERS", oem.get("version", ""))
        for child in oem:
            if _local(child.tag) == "header":
                for e in child:
                    header.setdefault(_local(e.tag), (e.text or "").strip())
        for seg_el in (e for e in oem.iter() if _local(e.tag) == "segment"):
            seg = _Segment(len(segs), int(sg_lines[len(segs)]) if len(segs) < len(sg_lines) else 0)
            segs.append(seg)
            for part in seg_el:
                tag = _local(part.tag)
                if tag == "metadata":
                    for e in part:
                        if _local(e.tag) != "COMMENT":
                            seg.meta[_local(e.tag)] = (e.text or "").strip()
                elif tag == "data":
                    for e in part:
                        et = _local(e.tag)
                        if et == "COMMENT":
                            seg.comments.append((e.text or "").strip())
                        elif et == "stateVector":
                            line = int(sv_lines[isv]) if isv < len(sv_lines) else 0
                            isv += 1
                            f = {_local(x.tag): x for x in e}
                            if "EPOCH" not in f:
                                raise IngestError(src.name, line, "stateVector without EPOCH")
                            vals = []
                            for k, key in enumerate(_NAMES + ["X_DDOT", "Y_DDOT", "Z_DDOT"]):
                                x = f.get(key)
                                if x is None:
                                    if k < 6:
                                        raise IngestError(src.name, line, f"stateVector without {key}")
                                    vals.append(np.nan)
                                    continue
                                unit = (x.get("units") or ("km" if k < 3 else "km/s" if k < 6 else "km/s**2"))
                                if unit.strip() not in _UNIT_FACTOR:
                                    raise IngestError(src.name, line, f"unknown units {unit!r} on {key}")
                                try:
                                    vals.append(float(x.text) * _UNIT_FACTOR[unit.strip()] / 1e3)
                                except (TypeError, ValueError):
                                    raise IngestError(src.name, line, f"{key} unreadable: {x.text!r}") from None
                            seg.epochs.append((f["EPOCH"].text or "").strip())
                            seg.values.append(vals)
                            seg.lines.append(line)
                        elif et == "covarianceMatrix":
                            line = int(cv_lines[icv]) if icv < len(cv_lines) else 0
                            icv += 1
                            f = {_local(x.tag): x for x in e}
                            try:
                                values = [float(f[k].text) for k in _XML_COV]
                            except KeyError as exc:
                                raise IngestError(src.name, line, f"covarianceMatrix without {exc.args[0]}") from None
                            except (TypeError, ValueError):
                                raise IngestError(src.name, line, "covariance value unreadable") from None
                            seg.covs.append({"epoch": (f["EPOCH"].text or "").strip() if "EPOCH" in f else "",
                                             "frame": (f["COV_REF_FRAME"].text or "").strip()
                                             if "COV_REF_FRAME" in f else None,
                                             "values": values, "line": line})
    return header, segs


def _epochs(texts: list[str], lines: list[int], scale: str, src: SourceFile) -> np.ndarray:
    out = np.empty(len(texts), dtype="datetime64[ns]")
    for k, (t, n) in enumerate(zip(texts, lines)):
        try:
            out[k] = timescales.parse_iso(t)
        except ValueError as exc:
            raise IngestError(src.name, n, str(exc)) from None
    return out


def parse(data: bytes, source: SourceFile, options: IngestOptions) -> ParseResult:
    """Parse a KVN or XML OEM into ``ephemeris`` (+ ``oem_covariance``) rows (see module docstring)."""
    src = source
    is_xml = data.lstrip(b"\xef\xbb\xbf").lstrip().startswith(b"<")
    if is_xml:
        header, segs = _xml(data, src)
    else:
        text = data.decode("utf-8-sig", errors="replace")
        header, segs = _kvn(text.splitlines(), src)
        if "CCSDS_OEM_VERS" not in header:
            raise IngestError(src.name, 1, "missing CCSDS_OEM_VERS", "CCSDS_OEM_VERS = 2.0")
    fmt = "oem_xml" if is_xml else "oem_kvn"
    ver = header.get("CCSDS_OEM_VERS", "").strip()
    if ver not in VERSIONS:
        raise IngestError(src.name, 1, f"unsupported OEM version {ver!r}", "1.0, 2.0 or 3.0")
    if not segs:
        raise IngestError(src.name, 0, "no segment (META_START ... META_STOP) in the file")
    warnings: list[str] = []
    want = options.satellite
    eph_parts, cov_rows = [], []
    for seg in segs:
        m = seg.meta
        for key in ("OBJECT_ID", "CENTER_NAME", "REF_FRAME", "TIME_SYSTEM"):
            if not m.get(key):
                raise IngestError(src.name, seg.line, f"segment {seg.index + 1}: metadata lacks {key}")
        if want and want not in (m["OBJECT_ID"], m.get("OBJECT_NAME")):
            continue
        if m["CENTER_NAME"].strip().upper() != "EARTH":
            raise IngestError(src.name, seg.line, f"segment {seg.index + 1}: CENTER_NAME {m['CENTER_NAME']!r}; "
                              "only Earth-centred ephemerides are stored", "CENTER_NAME = EARTH")
        scale = m["TIME_SYSTEM"].strip().upper()
        if scale not in SCALES:
            raise IngestError(src.name, seg.line, f"segment {seg.index + 1}: TIME_SYSTEM {scale!r} not supported",
                              ", ".join(SCALES))
        try:
            frame = frames.canonical_frame(m["REF_FRAME"])
        except ValueError as exc:
            raise IngestError(src.name, seg.line, f"segment {seg.index + 1}: {exc}") from None
        if m.get("REF_FRAME_EPOCH") and frame == "TEME":
            warnings.append(f"segment {seg.index + 1}: REF_FRAME_EPOCH ignored for TEME (TEME of date used)")
        if not seg.epochs:
            warnings.append(f"segment {seg.index + 1} has no state vectors")
            continue
        lab = _epochs(seg.epochs, seg.lines, scale, src)
        d = np.diff(lab.astype(np.int64))
        if (d < 0).any():
            k = int(np.flatnonzero(d < 0)[0]) + 1
            raise IngestError(src.name, seg.lines[k], f"segment {seg.index + 1}: epoch earlier than the previous one")
        vals = np.asarray(seg.values, dtype=float)
        r, v, a = vals[:, 0:3] * 1e3, vals[:, 3:6] * 1e3, vals[:, 6:9] * 1e3
        has_acc = np.isfinite(a).any()
        t = timescales.labels_to_tt_s(lab, scale)
        part = ephemeris_table(m["OBJECT_ID"], None, scale, r, v, frame, fmt=fmt, source_file=src.name,
                               source_sha256=src.sha256, orig_frame=m["REF_FRAME"], orig_time_scale=scale,
                               orig_center="EARTH", segment_index=seg.index, source_line=seg.lines,
                               acc_mps2=a if has_acc else None, t_tt_s=t)
        eph_parts.append(part)
        for c in seg.covs:
            try:
                ce = timescales.parse_iso(c["epoch"])
            except ValueError as exc:
                raise IngestError(src.name, c["line"], f"covariance EPOCH: {exc}") from None
            if not np.isfinite(np.asarray(c["values"], dtype=float) * 1e6).all():  # finite also in m²
                raise IngestError(src.name, c["line"], "covariance matrix holds a non-finite value",
                                  "21 finite lower-triangular values")
            ct = float(timescales.labels_to_tt_s(np.array([ce]), scale)[0])
            row = {"object_id": m["OBJECT_ID"], "epoch_tt_s": ct,
                   "epoch_utc": timescales.tt_s_to_utc(np.array([ct]))[0],
                   "cov_ref_frame": c["frame"] or m["REF_FRAME"], "segment_index": seg.index,
                   "source_file": src.name, "source_sha256": src.sha256}
            for i, name in enumerate(COV_ELEMENTS):
                row[name] = c["values"][i] * 1e6  # km² (km²/s, km²/s²) → m² (m²/s, m²/s²)
            cov_rows.append(row)
    if not eph_parts:
        ids = sorted({s.meta.get("OBJECT_ID", "?") for s in segs})
        raise IngestError(src.name, 0, f"no state vectors{' for ' + want if want else ''}; objects: {', '.join(ids)}")
    eph = pa.concat_tables(_unify(eph_parts))
    eph, nrep = _dedupe_keep_last(eph)
    if nrep:
        warnings.append(f"{nrep} repeated epoch(s) (segment boundary or repeated line): later record kept")
    tables = {"ephemeris": eph}
    if cov_rows:
        cols = {k: [r[k] for r in cov_rows] for k in cov_rows[0]}
        cols["epoch_utc"] = pa.array(np.array(cols["epoch_utc"], dtype="datetime64[ns]"),
                                     type=pa.timestamp("ns", tz="UTC"))
        cols["segment_index"] = pa.array(cols["segment_index"], pa.int32())
        tables["oem_covariance"] = pa.table(cols)
    steps = np.diff(np.sort(eph.column("epoch_tt_s").to_numpy()))
    if steps.size and (steps.max() - steps.min()) > 1e-3:
        warnings.append(f"uneven spacing: steps from {steps.min():.6g} s to {steps.max():.6g} s "
                        f"(median {np.median(steps):.6g} s)")
    utc = eph.column("epoch_utc").to_numpy().astype("datetime64[ns]")
    ids = sorted(set(eph.column("object_id").to_pylist()))
    return ParseResult(tables, warnings, object_id=ids[0] if len(ids) == 1 else None,
                       time_start_utc=utc.min(), time_end_utc=utc.max(),
                       meta={"format": fmt, "version": ver, "segments": len(segs),
                             "comments": [c for s in segs for c in s.comments]})


def _unify(parts: list[pa.Table]) -> list[pa.Table]:
    """Give every part the same columns (acceleration columns null where absent)."""
    names = []
    for p in parts:
        names += [n for n in p.column_names if n not in names]
    out = []
    for p in parts:
        for n in names:
            if n not in p.column_names:
                p = p.append_column(n, pa.nulls(p.num_rows, pa.float64()))
        out.append(p.select(names))
    return out


def _dedupe_keep_last(t: pa.Table) -> tuple[pa.Table, int]:
    """One row per (object, epoch to the µs); the later row in file order wins."""
    tt = t.column("epoch_tt_s").to_numpy()
    ids = np.array(t.column("object_id").to_pylist(), dtype=object)
    key = np.round(tt * 1e6).astype(np.int64)
    _, inv = np.unique(ids, return_inverse=True)
    order = np.lexsort((-np.arange(tt.size), key, inv))
    k2 = np.stack([inv[order], key[order]], axis=1)
    first = np.ones(order.size, dtype=bool)
    first[1:] = (k2[1:] != k2[:-1]).any(axis=1)
    keep = np.sort(order[first])
    return t.take(pa.array(keep)), int(tt.size - keep.size)
