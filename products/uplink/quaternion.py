"""Quaternion table uplink load (load type ``QUATERNION_TABLE`` of ``schemas/uplink.py``): writer,
parser and verifier against the stored ``attitude_quaternions``.

Records: ``epoch_utc q_x q_y q_z q_w mode`` with ``q = q_B_GCRF`` scalar last (DESIGN.md), written as
``sci16`` (17 significant digits, so every float64 comes back exactly). The spacecraft interpolates
between consecutive records by SLERP. :func:`select_records` chooses which epochs of the 1 Hz table go
in: every epoch whose mode is not ``nominal`` (targets, slews), every epoch of a yaw slew, the first and
last, the epochs either side of every mode change, and nominal epochs every ``load_step_s``.

Verification (:func:`verify_quaternion_load`), before release:
1. the load parses (format, CRC, columns; ``products.uplink.format.parse_load``);
2. every record equals the stored quaternion at its epoch (angle < 1e-9 arcsec: the text is exact);
3. the SLERP reconstruction at every stored epoch in the load's validity window is compared with the
   stored (truth) quaternion: the worst boresight direction error must be within ``tolerance_arcsec``
   ([attitude] load_tolerance_arcsec); the worst full-attitude error is reported too (it includes yaw
   about the boresight, which does not move the laser spot).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ops import attitude as A
from ops import timescales as ts
from products.uplink.format import LoadHeader, parse_load, write_load
from schemas.uplink import QUATERNION_TABLE

ARCSEC_PER_RAD = 180.0 * 3600.0 / np.pi
# [attitude] load_tolerance_arcsec's default (pipeline/missions/demo.toml; tests/test_layers.py holds them
# equal), used when a caller gives no mission config: this layer does not read configs (no pipeline import).
DEFAULT_LOAD_TOLERANCE_ARCSEC = 5.0


def select_records(t_tt_s, mode, yaw_deg, regime_yaw_deg, load_step_s: float) -> np.ndarray:
    """Indices of the 1 Hz table rows that go into the load (see the module doc)."""
    t = np.asarray(t_tt_s, float)
    n = t.size
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    mode = np.asarray(mode, dtype=object)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    keep |= mode != "nominal"
    keep |= np.abs(A.wrap_deg(np.asarray(yaw_deg, float) - np.asarray(regime_yaw_deg, float))) > 1e-9
    change = np.flatnonzero(mode[1:] != mode[:-1])
    keep[change] = True
    keep[change + 1] = True
    if load_step_s and load_step_s > 0:
        k = np.floor((t - t[0]) / load_step_s + 1e-9)
        keep[np.r_[True, k[1:] != k[:-1]]] = True
    return np.flatnonzero(keep)


def write_quaternion_load(epochs_utc, q_b_gcrf, mode, *, mission: str, spacecraft: str, load_id: str,
                          creation_utc=None) -> str:
    """The load text for the given records (UTC labels, (N,4) scalar-last q_B_GCRF, mode tokens)."""
    ep = np.asarray(epochs_utc).astype("datetime64[ns]")
    q = np.asarray(q_b_gcrf, float)
    if ep.size == 0:
        raise ValueError("a quaternion load needs at least one record")
    if q.shape != (ep.size, 4) or np.any(np.abs(np.linalg.norm(q, axis=1) - 1.0) > 1e-12):
        raise ValueError("quaternions must be (N,4) unit quaternions, one per epoch")
    q = np.where(q[:, 3:4] < 0.0, -q, q)  # q_w >= 0, same attitude, bits otherwise unchanged
    created = np.datetime64("now", "ns") if creation_utc is None else creation_utc
    header = LoadHeader(mission, spacecraft, QUATERNION_TABLE.name, load_id, created, ep[0], ep[-1])
    records = [(e, float(a), float(b), float(c), float(d), str(m))
               for e, (a, b, c, d), m in zip(ep, q, mode)]
    return write_load(header, QUATERNION_TABLE.columns_for(0), records)


def parse_quaternion_load(text: str | bytes, file: str | None = None) -> dict:
    """Parse a QUATERNION_TABLE load: ``{"header", "epochs_utc", "q", "mode", "crc32"}``.

    Raises ``products.uplink.format.LoadFormatError`` (with the line) for any defect."""
    from products.uplink.format import LoadFormatError

    p = parse_load(text, file)
    if p.header.load_type != QUATERNION_TABLE.name:
        raise LoadFormatError(4, f"LOAD_TYPE {p.header.load_type} is not {QUATERNION_TABLE.name}", file)
    ep = np.array(p.column("epoch_utc"), dtype="datetime64[ns]")
    q = np.stack([np.array(p.column(c), float) for c in ("q_x", "q_y", "q_z", "q_w")], axis=1) \
        if p.records else np.zeros((0, 4))
    if q.size:
        nrm = np.linalg.norm(q, axis=1)
        bad = np.flatnonzero(np.abs(nrm - 1.0) > 1e-12)
        if bad.size:
            raise LoadFormatError(11 + int(bad[0]), f"quaternion norm {nrm[bad[0]]:.15f} is not 1", file)
        back = np.flatnonzero(np.diff(ep.astype("int64")) <= 0)
        if back.size:
            raise LoadFormatError(12 + int(back[0]), "record epochs must increase strictly", file)
    return {"header": p.header, "epochs_utc": ep, "q": q, "mode": p.column("mode"), "crc32": p.crc32}


def slerp_table(t_rec_tt_s, q_rec, t_tt_s) -> np.ndarray:
    """SLERP of the load records at epochs ``t_tt_s`` (inside the record span)."""
    tr = np.asarray(t_rec_tt_s, float)
    t = np.asarray(t_tt_s, float)
    if tr.size == 1:
        return np.repeat(q_rec[:1], t.size, axis=0)
    k = np.clip(np.searchsorted(tr, t, side="right") - 1, 0, tr.size - 2)
    f = (t - tr[k]) / (tr[k + 1] - tr[k])
    return A.quat_slerp(q_rec[k], q_rec[k + 1], f)


def verify_quaternion_load(text: str | bytes, t_truth_tt_s, q_truth, *, tolerance_arcsec: float,
                           boresight_body=(0.0, 0.0, 1.0), file: str | None = None) -> tuple[bool, str, dict]:
    """Verify a load against the stored 1 Hz quaternions (module doc). Returns (ok, message, figures)."""
    try:
        d = parse_quaternion_load(text, file)
    except ValueError as exc:
        return False, f"parse failed: {exc}", {}
    t_truth = np.asarray(t_truth_tt_s, float)
    q_truth = np.asarray(q_truth, float)
    t_rec = ts.utc_to_tt_s(d["epochs_utc"])
    idx = np.searchsorted(t_truth, t_rec)
    idx_c = np.clip(idx, 0, max(t_truth.size - 1, 0))
    if t_truth.size == 0 or np.any(np.abs(t_truth[idx_c] - t_rec) > 1e-6):
        return False, "a load record has no stored quaternion at its epoch", {}
    rec_err = float(np.max(A.quat_angle_rad(d["q"], q_truth[idx_c]))) * ARCSEC_PER_RAD
    inside = (t_truth >= t_rec[0]) & (t_truth <= t_rec[-1])
    q_rec = slerp_table(t_rec, d["q"], t_truth[inside])
    full = float(np.max(A.quat_angle_rad(q_rec, q_truth[inside]), initial=0.0)) * ARCSEC_PER_RAD
    b1 = A.boresight_gcrf(q_rec, boresight_body)
    b0 = A.boresight_gcrf(q_truth[inside], boresight_body)
    bore = float(np.max(np.arctan2(np.linalg.norm(np.cross(b1, b0), axis=1), np.einsum("ij,ij->i", b1, b0)),
                        initial=0.0)) * ARCSEC_PER_RAD
    figs = {"records": int(t_rec.size), "epochs_checked": int(inside.sum()), "crc32": f"{d['crc32']:08x}",
            "max_record_error_arcsec": rec_err, "max_slerp_error_arcsec": full,
            "max_boresight_error_arcsec": bore, "tolerance_arcsec": float(tolerance_arcsec)}
    ok = rec_err < 1e-9 and bore <= tolerance_arcsec
    msg = (f"{t_rec.size} records, CRC {figs['crc32']}; records vs stored {rec_err:.1e} arcsec; SLERP vs "
           f"{inside.sum()} stored epochs: boresight {bore:.3f} arcsec (tolerance {tolerance_arcsec}), "
           f"full attitude {full:.3f} arcsec")
    return ok, msg, figs


def verify_product(path: Path, warehouse, date: str, config: dict | None = None) -> tuple[bool, str]:
    """products.verify hook: re-parse ``path`` and verify it against ``attitude_quaternions`` of ``date``
    with the run's [attitude] load_tolerance_arcsec, else :data:`DEFAULT_LOAD_TOLERANCE_ARCSEC`."""

    path = Path(path)
    tab = warehouse.read("attitude_quaternions", [date])
    t = tab.column("epoch_tt_s").to_numpy()
    order = np.argsort(t)
    q = np.stack([tab.column(c).to_numpy() for c in ("q_x", "q_y", "q_z", "q_w")], axis=1)[order]
    tol = float(config["attitude"]["load_tolerance_arcsec"]) if config else DEFAULT_LOAD_TOLERANCE_ARCSEC
    ok, msg, _ = verify_quaternion_load(path.read_bytes(), t[order], q, tolerance_arcsec=tol, file=path.name)
    return ok, msg
