"""CCSDS OEM 2.0 KVN writer (CCSDS 502.0-B-2 §5.2): one segment, EARTH centre, km and km/s.

``write_oem`` is used by ``rgtops export ephemeris --format oem`` and by the predicted-ephemeris product;
its output parses back through :mod:`pipeline.ingest.oem` to the same states (positions to 1 µm,
velocities to 1 nm/s: 9 and 12 decimals in km and km/s; epochs to the microsecond).
"""
from __future__ import annotations

import datetime as _dt
from pathlib import Path

import numpy as np

from ops import frames, timescales

# frame names written in REF_FRAME (SANA/CCSDS names, all readable by ops.frames.canonical_frame)
REF_FRAME_NAMES = {"GCRF": "GCRF", "EME2000": "EME2000", "ITRF": "ITRF", "TEME": "TEME"}


def format_epochs(t_tt_s, time_system: str = "UTC", digits: int = 6, z: bool = False) -> list[str]:
    """TT seconds since J2000.0 → ISO 8601 labels in ``time_system`` rounded to ``digits`` decimals."""
    lab = timescales.tt_s_to_labels(np.asarray(t_tt_s, dtype=float), time_system).astype(np.int64)
    q = 10 ** (9 - digits)
    lab = ((lab + q // 2) // q * q).astype("datetime64[ns]")
    out = timescales.format_iso_utc(lab, digits)
    return out if z else [s[:-1] for s in out]


def write_oem(path_or_none, object_name: str, object_id: str, frame: str, t_tt_s, r_m, v_mps,
              time_system: str = "UTC", *, a_mps2=None, creation_date: str | None = None,
              originator: str = "rgtops", comments: list[str] | tuple = ()) -> str:
    """Write an OEM 2.0 KVN text (and the file if ``path_or_none`` is a path); returns the text.

    ``t_tt_s`` (N,) TT s since J2000.0; ``r_m`` (N,3) m, ``v_mps`` (N,3) m/s, optional ``a_mps2`` (N,3), all in
    ``frame`` (GCRF, EME2000, ITRF, TEME); epochs are written in ``time_system`` (UTC, TAI, TT, GPS).
    ``creation_date`` defaults to now (pass one for byte-reproducible files)."""
    f = frames.canonical_frame(frame)
    t = np.asarray(t_tt_s, dtype=float)
    r = np.asarray(r_m, dtype=float).reshape(-1, 3) / 1e3
    v = np.asarray(v_mps, dtype=float).reshape(-1, 3) / 1e3
    if t.size == 0 or r.shape[0] != t.size or v.shape[0] != t.size:
        raise ValueError("write_oem needs N >= 1 epochs with (N,3) positions and velocities")
    if not (np.isfinite(r).all() and np.isfinite(v).all()):
        raise ValueError("write_oem: non-finite position or velocity (OEM requires all six components)")
    order = np.argsort(t, kind="stable")
    t, r, v = t[order], r[order], v[order]
    a = None if a_mps2 is None else np.asarray(a_mps2, dtype=float).reshape(-1, 3)[order] / 1e3
    ep = format_epochs(t, time_system)
    if creation_date is None:
        creation_date = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S")
    out = ["CCSDS_OEM_VERS = 2.0", f"CREATION_DATE = {creation_date}", f"ORIGINATOR = {originator}", "",
           "META_START", f"OBJECT_NAME = {object_name}", f"OBJECT_ID = {object_id}", "CENTER_NAME = EARTH",
           f"REF_FRAME = {REF_FRAME_NAMES[f]}", f"TIME_SYSTEM = {time_system}", f"START_TIME = {ep[0]}",
           f"STOP_TIME = {ep[-1]}", "META_STOP", ""]
    out += [f"COMMENT {c}" for c in comments]
    for k in range(t.size):
        row = f"{ep[k]} {r[k, 0]:.9f} {r[k, 1]:.9f} {r[k, 2]:.9f} {v[k, 0]:.12f} {v[k, 1]:.12f} {v[k, 2]:.12f}"
        if a is not None:
            row += f" {a[k, 0]:.15e} {a[k, 1]:.15e} {a[k, 2]:.15e}"
        out.append(row)
    text = "\n".join(out) + "\n"
    if path_or_none is not None:
        Path(path_or_none).write_text(text)
    return text
