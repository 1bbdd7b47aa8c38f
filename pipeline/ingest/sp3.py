"""SP3-a/b/c/d precise orbits (IGS "Extended Standard Product 3"; Hilla 2016 SP3-d, Remondi 1989 SP3-a).

Fixed columns, never split on blanks (fields touch: ``VL47-12395.3079485 -2538.6250110-75385.7480502``):

- line 1 ``#cV2018 12 24 21 56  0.00000000   13109 ORBIT ITRF  FIT CNES``: version col 2, P/V flag col 3,
  start epoch cols 4-31, number of epochs 33-39, coordinate system 47-51, agency 57-60;
- line 2 ``##``: GPS week, seconds of week, epoch interval [s] cols 25-38;
- ``+`` lines: number of satellites cols 4-6 (SP3-d: 3-6), ids from col 10 in 3-character slots;
- first ``%c`` line: time system cols 10-12 (GPS, GLO, GAL, TAI, UTC, BDT, QZS); SP3-a has none → GPS;
- ``*`` epoch lines (year 4-7, month 9-10, day 12-13, hour 15-16, minute 18-19, seconds 21-31);
- ``P`` records: id cols 2-4, x, y, z [km] cols 5-18, 19-32, 33-46 (%14.6f; Swarm writes 7 decimals in the
  same 14 columns), clock [µs] 47-60; ``V`` records: the same columns in dm/s (and 10⁻⁴ µs/s);
- ``EP``/``EV`` correlation records and ``/*`` comments are skipped; ``EOF`` ends the file (required).

Bad values: a position or velocity component of exactly ``0.000000`` marks the record bad (dropped, with a
warning); the clock (``999999.999999`` = bad) is not stored. Velocity units: dm/s by the standard; the unit
actually used is decided from the median ratio of |V| to the speed from differenced positions
(≈10 → dm/s, ≈1 → m/s as in the GRG Jason-2 file) and recorded as a warning. Header/body disagreements
(interval, number of epochs, start) are warnings; the body is trusted. SP3 states are Earth-fixed (the
coordinate-system label ITRF/IGS14/IGb14/WGS84 is kept as ``orig_frame``) and stored both as given (ITRF)
and in GCRF.
"""
from __future__ import annotations

import numpy as np

from pipeline.ephemeris_io import civil_to_labels, ephemeris_table
from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile

FORMAT = "sp3"
_SCALE = {"GPS": ("GPS", 0.0), "GAL": ("GPS", 0.0), "QZS": ("GPS", 0.0), "TAI": ("TAI", 0.0),
          "UTC": ("UTC", 0.0), "BDT": ("GPS", 14.0), "GLO": ("UTC", -3 * 3600.0)}
LAYOUT = ("SP3 P record: 'P' + satellite id (cols 2-4) + x, y, z in km in cols 5-18, 19-32, 33-46 "
          "(F14.6) + clock in cols 47-60")


def detect(head: bytes, name: str) -> bool:
    return (len(head) > 3 and head[:1] == b"#" and head[1:2] in b"abcd" and head[2:3] in b"PV"
            and head[1:2] != b"#")


class _Lines:
    """Line boundaries of a byte buffer, found with numpy (no per-line Python objects)."""

    def __init__(self, data: bytes):
        self.data = data
        self.arr = np.frombuffer(data, dtype=np.uint8)
        nl = np.flatnonzero(self.arr == 10)
        starts = np.concatenate([[0], nl + 1])
        ends = np.concatenate([nl, [len(data)]])
        if starts.size and starts[-1] == len(data):   # final newline: no empty last line
            starts, ends = starts[:-1], ends[:-1]
        cr = (ends > starts) & (self.arr[np.clip(ends - 1, 0, None)] == 13) if len(data) else ends > starts
        ends = ends - cr
        self.starts, self.lens, self.n = starts, ends - starts, int(starts.size)
        pad = np.concatenate([self.arr, np.zeros(2, dtype=np.uint8)])
        self.first = np.where(self.lens > 0, pad[starts], 0)
        self.second = np.where(self.lens > 1, pad[starts + 1], 0)

    def line(self, i: int) -> bytes:
        s = int(self.starts[i])
        return self.data[s:s + int(self.lens[i])]

    def gather(self, idx: np.ndarray, width: int) -> np.ndarray:
        """(N, width) 'S1' array of lines ``idx``: bytes beyond a line's end become blanks."""
        idx = np.asarray(idx, dtype=np.int64)
        col = np.arange(width)
        pos = self.starts[idx][:, None] + col[None, :]
        ok = col[None, :] < self.lens[idx][:, None]
        out = np.where(ok, self.arr[np.clip(pos, 0, max(len(self.data) - 1, 0))], 32).astype(np.uint8)
        return out.view("S1")


def _field(a: np.ndarray, c0: int, c1: int) -> np.ndarray:
    """0-based [c0, c1) columns of a fixed array as an (N,) bytes array."""
    return np.ascontiguousarray(a[:, c0:c1]).view(f"S{c1 - c0}").ravel()


def _floats(a, c0, c1, line_numbers, src, what):
    f = _field(a, c0, c1)
    try:
        out = f.astype(float)
    except ValueError:
        out = None
    if out is None or (np.char.strip(f) == b"").any():
        for k, s in enumerate(f):
            try:
                if not s.strip():
                    raise ValueError
                float(s)
            except ValueError:
                raise IngestError(src.name, int(line_numbers[k]),
                                  f"{what}: cannot read {s.decode('latin-1').strip()!r} in columns "
                                  f"{c0 + 1}-{c1}", LAYOUT) from None
    return out


def _ints(a, c0, c1, line_numbers, src, what):
    return np.round(_floats(a, c0, c1, line_numbers, src, what)).astype(np.int64)


def _norm_id(raw: bytes) -> str:
    s = raw.decode("latin-1")
    if s.strip().isascii() and s.strip().isdigit():   # SP3-a numeric PRN → GPS (ASCII digits only:
        return f"G{int(s.strip()):02d}"                 # str.isdigit also accepts '³', int() does not)
    letter, num = s[0], s[1:].strip()
    if letter == " ":
        letter = "G"
    return f"{letter}{int(num):02d}" if num.isascii() and num.isdigit() else s.strip()


def _header(lines: list[bytes], src: SourceFile, n_total: int | None = None) -> dict:
    l1 = lines[0].decode("latin-1")
    if len(l1) < 39:
        raise IngestError(src.name, 1, "SP3 first line too short",
                          "#cP2018  5  6  0  0  0.00000000     289 d+D   IGS14 FIT AIUB")
    h = {"version": l1[1], "pv": l1[2], "coord": l1[46:51].strip() or "ITRF", "agency": l1[56:60].strip()}
    try:
        h["n_epochs"] = int(l1[32:39])
    except ValueError:
        raise IngestError(src.name, 1, f"number of epochs unreadable in cols 33-39: {l1[32:39]!r}") from None
    try:
        y, mo, d, hh, mi = (int(l1[k:k + w]) for k, w in ((3, 4), (8, 2), (11, 2), (14, 2), (17, 2)))
        h["start"] = civil_to_labels([y], [mo], [d], [hh], [mi], [float(l1[20:31])])[0]
    except ValueError:
        raise IngestError(src.name, 1, f"start epoch unreadable: {l1[3:31]!r}") from None
    if len(lines) < 2 or not lines[1].startswith(b"##"):
        raise IngestError(src.name, 2, "second line must start with '##'", "## 2033 165360.00000000    60.00000000 ...")
    try:
        h["interval_s"] = float(lines[1][24:38])
    except ValueError:
        raise IngestError(src.name, 2, f"epoch interval unreadable in cols 25-38: {lines[1][24:38]!r}") from None
    ids, nsat, tsys, body = [], None, None, None
    for k, ln in enumerate(lines[2:], start=2):
        if ln.startswith(b"*"):
            body = k
            break
        if ln.startswith(b"+ ") or (ln.startswith(b"+") and not ln.startswith(b"++")):
            if nsat is None:
                try:
                    nsat = int(ln[2:6])
                except ValueError:
                    raise IngestError(src.name, k + 1, f"number of satellites unreadable: {ln[2:6]!r}") from None
            txt = ln[9:60].ljust(51)
            ids += [txt[i:i + 3] for i in range(0, 51, 3)]
        elif ln.startswith(b"%c") and tsys is None:
            tsys = ln[9:12].decode("latin-1").strip()
    if body is None:
        raise IngestError(src.name, n_total or len(lines), "no epoch ('*') line found: truncated SP3 file?")
    if nsat is None:
        raise IngestError(src.name, 3, "no '+' satellite-list line in the header")
    h["ids"] = [_norm_id(x) for x in ids[:nsat]]
    h["time_system"] = tsys
    h["body"] = body
    return h


def parse(data: bytes, source: SourceFile, options: IngestOptions) -> ParseResult:
    """Parse an SP3 file into ``ephemeris`` rows of one satellite (see module docstring)."""
    src = source
    L = _Lines(data)
    if L.n == 0 or not detect(L.line(0)[:4], src.name):
        raise IngestError(src.name, 1, "not an SP3 file", "#aP/#cV/#dP... first line")
    star = np.flatnonzero(L.first == ord("*"))
    n_head = int(star[0]) + 1 if star.size else min(L.n, 400)
    lines = [L.line(i) for i in range(n_head)]
    h = _header(lines, src, L.n)
    warnings: list[str] = []

    tsys = h["time_system"]
    if h["version"] == "a" or not tsys or tsys.lower() == "ccc":
        tsys = "GPS"
        if h["version"] != "a":
            warnings.append(f"SP3-{h['version']} header has no time system in '%c'; GPS assumed")
    if tsys not in _SCALE:
        pc = next((i + 1 for i, ln in enumerate(lines) if ln.startswith(b"%c")), 13)  # 13 in a well-formed file
        raise IngestError(src.name, pc, f"unsupported SP3 time system {tsys!r}",
                          "one of " + ", ".join(_SCALE))
    scale, shift_s = _SCALE[tsys]

    ids = h["ids"]
    sat = options.satellite
    if sat is None:
        if len(ids) != 1:
            raise IngestError(src.name, 3, f"file holds {len(ids)} satellites ({', '.join(ids[:8])}"
                              f"{', ...' if len(ids) > 8 else ''}); choose one with --satellite",
                              "--satellite ID")
        sat = ids[0]
    elif sat not in ids:
        alt = _norm_id(sat.encode().rjust(3)) if len(sat) <= 3 else sat
        if alt not in ids:
            raise IngestError(src.name, 3, f"satellite {sat!r} not in this file; it lists {', '.join(ids)}")
        sat = alt

    # ---- body: classify lines (vectorized over the byte buffer) -------------------------------
    start = h["body"]
    fc, sc = L.first[start:], L.second[start:]
    eof = np.flatnonzero((fc == ord("E")) & (sc == ord("O")))
    if eof.size == 0:
        raise IngestError(src.name, L.n, "file ends without the 'EOF' line (truncated?)")
    nb = int(eof[0])
    fc, sc = fc[:nb], sc[:nb]
    kinds = np.zeros(nb, dtype=np.int8)  # 0 skip, 1 epoch, 2 P, 3 V
    kinds[fc == ord("*")] = 1
    kinds[fc == ord("P")] = 2
    kinds[fc == ord("V")] = 3
    skip = ((fc == ord("E")) & ((sc == ord("P")) | (sc == ord("V")))) | (fc == ord("/")) | (fc == 0)
    odd = np.flatnonzero((kinds == 0) & ~skip)
    for k in odd:  # blank-looking lines are fine; anything else is an error
        if L.line(start + k).strip():
            raise IngestError(src.name, start + int(k) + 1,
                              f"unexpected record {L.line(start + k)[:10].decode('latin-1')!r}",
                              "'*' epoch, 'P'/'V'/'EP'/'EV' record, '/*' comment or 'EOF'")
    lineno = np.arange(start + 1, start + 1 + nb)   # 1-based line of body index k
    e_idx = np.flatnonzero(kinds == 1)
    if e_idx.size == 0:
        raise IngestError(src.name, start + 1, "no epochs in the file")
    rec_idx = np.flatnonzero(kinds >= 2)
    # the satellite of each P/V record (cols 2-4)
    ids_raw = _field(L.gather(start + rec_idx, 4), 1, 4)
    want = sat
    uniq, inv = np.unique(ids_raw, return_inverse=True)
    sel_mask = np.array([_norm_id(u.ljust(3)) == want for u in uniq], dtype=bool)[inv]
    sel = rec_idx[sel_mask]
    p_idx = sel[kinds[sel] == 2]
    v_idx = sel[kinds[sel] == 3]
    if p_idx.size == 0:
        raise IngestError(src.name, start + 1, f"no position records for satellite {want}")
    short = p_idx[L.lens[start + p_idx] < 46]  # blank fields are caught by _floats
    if short.size:
        raise IngestError(src.name, int(lineno[short[0]]), "position record shorter than 46 columns "
                          "(truncated line?)", LAYOUT)

    # ---- epochs ----------------------------------------------------------------------------
    E = L.gather(start + e_idx, 31)
    eln = lineno[e_idx]
    yy = _ints(E, 3, 7, eln, src, "epoch year")
    mo = _ints(E, 8, 10, eln, src, "epoch month")
    dd = _ints(E, 11, 13, eln, src, "epoch day")
    hh = _ints(E, 14, 16, eln, src, "epoch hour")
    mi = _ints(E, 17, 19, eln, src, "epoch minute")
    ss = _floats(E, 19, 31, eln, src, "epoch seconds")
    badcal = (mo < 1) | (mo > 12) | (dd < 1) | (dd > 31) | (hh > 23) | (mi > 59) | (ss < 0) | (ss >= 61)
    if badcal.any():
        k = int(np.flatnonzero(badcal)[0])
        raise IngestError(src.name, int(eln[k]), "epoch fields out of range", "*  YYYY MM DD hh mm ss.ssssssss")
    labels = civil_to_labels(yy, mo, dd, hh, mi, ss)
    if shift_s:
        labels = labels + np.timedelta64(int(round(shift_s * 1e9)), "ns")
    lab_ns = labels.astype(np.int64)
    if (np.diff(lab_ns) <= 0).any():
        k = int(np.flatnonzero(np.diff(lab_ns) <= 0)[0]) + 1
        raise IngestError(src.name, int(eln[k]), "epochs not strictly increasing")

    # ---- positions -------------------------------------------------------------------------
    P = L.gather(start + p_idx, 46)
    pln = lineno[p_idx]
    # SP3-c/d orbit-maneuver flag, P record column 79: a maneuver after the previous epoch or at this one
    man = (L.gather(start + p_idx, 79)[:, 78] == b"M") if h["version"] not in ("a", "b") else np.zeros(p_idx.size, bool)
    xyz_km = np.column_stack([_floats(P, c, c + 14, pln, src, "position") for c in (4, 18, 32)])
    p_epoch = np.searchsorted(e_idx, p_idx) - 1
    if (p_epoch < 0).any():
        raise IngestError(src.name, int(pln[0]), "position record before the first epoch line")
    if (np.diff(p_epoch) == 0).any():
        k = int(np.flatnonzero(np.diff(p_epoch) == 0)[0]) + 1
        raise IngestError(src.name, int(pln[k]), f"two position records for {want} in one epoch")
    vel = np.full_like(xyz_km, np.nan)
    if v_idx.size:
        V = L.gather(start + v_idx, 46)
        vln = lineno[v_idx]
        vraw = np.column_stack([_floats(V, c, c + 14, vln, src, "velocity") for c in (4, 18, 32)])
        v_epoch = np.searchsorted(e_idx, v_idx) - 1
        pos = np.searchsorted(p_epoch, v_epoch)
        ok = (pos < p_epoch.size) & (p_epoch[np.clip(pos, 0, p_epoch.size - 1)] == v_epoch)
        if not ok.all():
            k = int(np.flatnonzero(~ok)[0])
            raise IngestError(src.name, int(vln[k]), f"velocity record without a position record for {want}")
        vbad = (vraw == 0.0).any(axis=1)
        vraw[vbad] = np.nan
        vel[pos] = vraw
        if vbad.any():
            warnings.append(f"{int(vbad.sum())} velocity records with 0.000000 components treated as missing")
    pbad = (xyz_km == 0.0).any(axis=1)
    if pbad.any():
        warnings.append(f"{int(pbad.sum())} position records with 0.000000 components (bad/absent) dropped")
    keep = ~pbad
    kept = np.flatnonzero(keep)
    moved = np.searchsorted(kept, np.flatnonzero(man & pbad))   # a dropped record's flag moves to the next kept one
    man = man.copy()
    man[kept[moved[moved < kept.size]]] = True
    xyz_km, vel, p_epoch, pln, man = xyz_km[keep], vel[keep], p_epoch[keep], pln[keep], man[keep]
    if xyz_km.shape[0] == 0:
        raise IngestError(src.name, start + 1, f"no valid position records for satellite {want}")
    lab = labels[p_epoch]

    # ---- velocity units --------------------------------------------------------------------
    v_scale = 0.1
    if np.isfinite(vel).any():
        r_m = xyz_km * 1000.0
        dt = np.diff(lab.astype(np.int64)) / 1e9
        good = np.isfinite(vel[:-1]).all(1) & np.isfinite(vel[1:]).all(1) & (dt > 0) & (dt <= 900)
        if good.sum() >= 1:
            s_diff = np.linalg.norm(np.diff(r_m, axis=0), axis=1)[good] / dt[good]
            s_file = 0.5 * (np.linalg.norm(vel[:-1], axis=1) + np.linalg.norm(vel[1:], axis=1))[good]
            ratio = float(np.median(s_file / s_diff))
            if 7.0 < ratio < 14.0:
                v_scale = 0.1
            elif 0.7 < ratio < 1.4:
                v_scale = 1.0
                warnings.append(f"velocities read as m/s, not dm/s: median |V|/|dr/dt| = {ratio:.4f} "
                                f"over {int(good.sum())} epoch pairs (dm/s would give 10)")
            else:
                raise IngestError(src.name, int(lineno[v_idx[0]]), f"velocities inconsistent with positions: "
                                  f"median |V|/|dr/dt| = {ratio:.4g} (expected 10 for dm/s or 1 for m/s)")
        else:
            warnings.append("velocity unit could not be checked (no consecutive valid epochs); dm/s assumed")

    # ---- header versus body ----------------------------------------------------------------
    n_body = int(e_idx.size)
    if n_body != h["n_epochs"]:
        warnings.append(f"header declares {h['n_epochs']} epochs, body has {n_body}; body trusted")
    if n_body > 1:
        step = float(np.median(np.diff(lab_ns)) / 1e9)
        if abs(step - h["interval_s"]) > 1e-6:
            warnings.append(f"header interval {h['interval_s']:g} s, body interval {step:g} s; body trusted")
    start_hdr = h["start"] + (np.timedelta64(int(round(shift_s * 1e9)), "ns") if shift_s else np.timedelta64(0, "ns"))
    if start_hdr != labels[0]:
        warnings.append(f"header start {start_hdr} differs from first epoch {labels[0]}; body trusted")

    tab = ephemeris_table(want, lab, scale, xyz_km * 1000.0, vel * v_scale, "ITRF", fmt=FORMAT,
                          source_file=src.name, source_sha256=src.sha256, orig_frame=h["coord"],
                          orig_time_scale=tsys, source_line=pln,
                          maneuver_flag=None if h["version"] in ("a", "b") else man)
    utc = tab.column("epoch_utc").to_numpy().astype("datetime64[ns]")  # .as_py() fails on sub-µs epochs
    return ParseResult({"ephemeris": tab}, warnings, object_id=want,
                       time_start_utc=utc[0], time_end_utc=utc[-1],
                       meta={"velocity_unit": {0.1: "dm/s", 1.0: "m/s"}[v_scale] if v_idx.size else None,
                             "satellites": ids, "agency": h["agency"]})
