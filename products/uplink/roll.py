"""The roll polynomial set load (``LOAD_TYPE ROLL_POLYNOMIAL_SET``, columns in ``schemas/uplink.py``):
writer, parser and the pre-release verifier.

One record per segment: ``segment start_utc duration_s order basis c0_arcsec .. c{m-1}_arcsec`` with m the
largest order + 1 in the set (coefficients above a segment's order are written as zero and must parse as
zero). The on-board evaluation (and ours, ``ops.polyfit.evaluate``): for t in [start, start + duration)
— the last segment including its end — τ = 2 (t − start)/duration − 1, roll = Σ c_k T_k(τ) (CHEBYSHEV)
or Σ c_k τ^k (POWER_TAU), t in continuous (TT) seconds: ``start_utc`` is converted UTC → TT with the leap
second table, so a leap second inside a segment is counted.

Verification before release (DESIGN.md "Products", issue 4): the load *text* is parsed back (CRC, counts,
formats, segment numbering and contiguity, zero padding, validity window), the roll is reconstructed from
the parsed coefficients at every epoch of the 1 Hz truth inside the validity window and compared; the
load is released only when every truth epoch is covered and the maximum deviation is ≤ the tolerance
([pointing] tolerance_arcsec, 5 arcsec: GLAS requirement). The result says why otherwise.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ops import polyfit
from ops import timescales as ts
from products.uplink.format import LoadFormatError, LoadHeader, ParsedLoad, parse_load, write_load
from schemas.uplink import ROLL_POLYNOMIAL_SET

LOAD_TYPE = "ROLL_POLYNOMIAL_SET"
# [pointing] tolerance_arcsec's default (pipeline/missions/demo.toml; tests/test_layers.py holds them equal),
# used when a caller gives no mission config: this layer does not read configs (no pipeline import).
DEFAULT_TOLERANCE_ARCSEC = 5.0
_CONTIGUITY_S = 2e-6      # start_utc and duration_s carry microseconds


@dataclass(frozen=True)
class RollLoad:
    header: LoadHeader
    segments: list[polyfit.RollSegment]     # rms/max errors are NaN (not carried by the load)
    parsed: ParsedLoad


@dataclass(frozen=True)
class RollLoadVerification:
    released: bool
    reason: str                 # "" when released
    max_error_arcsec: float
    rms_error_arcsec: float
    n_samples: int
    n_segments: int
    n_coefficients: int
    tolerance_arcsec: float

    def message(self) -> str:
        head = "released" if self.released else f"NOT released: {self.reason}"
        return (f"roll load {head} (max {self.max_error_arcsec:.3f} arcsec, rms {self.rms_error_arcsec:.3f} "
                f"arcsec vs 1 Hz truth over {self.n_samples} samples, tolerance {self.tolerance_arcsec} arcsec; "
                f"{self.n_segments} segments, {self.n_coefficients} coefficients)")


def _utc_label(t_tt_s: float) -> np.datetime64:
    return ts.tt_s_to_utc(np.array([t_tt_s]))[0]


def write_roll_load(segments: list[polyfit.RollSegment], *, mission: str, spacecraft: str, load_id: str,
                    creation_utc, valid_from_utc=None, valid_to_utc=None) -> str:
    """Render a set as load text. Validity defaults to [first start, last end]."""
    if not segments:
        raise ValueError("a roll load needs at least one segment")
    width = max(s.order for s in segments) + 1
    cols = ROLL_POLYNOMIAL_SET.columns_for(width)
    recs = []
    for k, s in enumerate(segments):
        if len(s.coefs) != s.order + 1:
            raise ValueError(f"segment {k}: {len(s.coefs)} coefficients for order {s.order}")
        c = list(s.coefs) + [0.0] * (width - len(s.coefs))
        recs.append((k, _utc_label(s.start_tt_s), float(s.duration_s), int(s.order), s.basis, *c))
    hdr = LoadHeader(mission, spacecraft, LOAD_TYPE, load_id, creation_utc,
                     valid_from_utc if valid_from_utc is not None else _utc_label(segments[0].start_tt_s),
                     valid_to_utc if valid_to_utc is not None else _utc_label(segments[-1].end_tt_s))
    return write_load(hdr, cols, recs)


def parse_roll_load(text: str | bytes, file: str | None = None) -> RollLoad:
    """Parse and check a roll load; raises ``LoadFormatError`` (with the line) on any violation."""
    p = parse_load(text, file)
    if p.header.load_type != LOAD_TYPE:
        raise LoadFormatError(4, f"LOAD_TYPE is {p.header.load_type}, expected {LOAD_TYPE}", file)
    first_rec_line = 11   # FORMAT, 8 header lines, COLUMNS
    segs = []
    for k, r in enumerate(p.records):
        line = first_rec_line + k
        seg, start, dur, order, basis, *c = r
        if seg != k:
            raise LoadFormatError(line, f"segment number {seg}, expected {k} (consecutive from 0)", file)
        if basis not in polyfit.BASES:
            raise LoadFormatError(line, f"basis {basis!r} not one of {', '.join(polyfit.BASES)}", file)
        if not 0 <= order < len(c):
            raise LoadFormatError(line, f"order {order} outside 0..{len(c) - 1} (coefficient columns)", file)
        if any(x != 0.0 for x in c[order + 1:]):
            raise LoadFormatError(line, f"coefficients above order {order} must be zero", file)
        if not dur > 0.0:
            raise LoadFormatError(line, f"duration_s {dur} must be > 0", file)
        t0 = float(ts.utc_to_tt_s(np.array([start]))[0])
        if segs and abs(segs[-1].end_tt_s - t0) > _CONTIGUITY_S:
            raise LoadFormatError(line, f"segment {k} starts {t0 - segs[-1].end_tt_s:+.6f} s after the end of "
                                        f"segment {k - 1} (segments must be contiguous)", file)
        segs.append(polyfit.RollSegment(t0, float(dur), int(order), basis, tuple(c[:order + 1]),
                                        float("nan"), float("nan"), 0))
    if segs:
        v0 = float(ts.utc_to_tt_s(np.array([p.header.valid_from_utc]))[0])
        v1 = float(ts.utc_to_tt_s(np.array([p.header.valid_to_utc]))[0])
        if v0 < segs[0].start_tt_s - _CONTIGUITY_S or v1 > segs[-1].end_tt_s + _CONTIGUITY_S:
            raise LoadFormatError(7, "validity window [VALID_FROM_UTC, VALID_TO_UTC] is not covered by the "
                                     "segments", file)
    return RollLoad(p.header, segs, p)


def verify_roll_load(text: str | bytes, t_tt_s, roll_arcsec, tolerance_arcsec: float = 5.0,
                     file: str | None = None) -> RollLoadVerification:
    """Parse the load text and reconstruct the roll at the truth epochs (inside the validity window);
    released only if it parses, covers every finite truth sample and max |error| ≤ tolerance."""
    t = np.asarray(t_tt_s, float)
    y = np.asarray(roll_arcsec, float)
    nan = float("nan")
    try:
        load = parse_roll_load(text, file)
    except LoadFormatError as exc:
        return RollLoadVerification(False, f"load does not parse: {exc}", nan, nan, 0, 0, 0, tolerance_arcsec)
    segs = load.segments
    ncoef = sum(s.order + 1 for s in segs)
    if not segs:
        return RollLoadVerification(False, "load has no segments", nan, nan, 0, 0, 0, tolerance_arcsec)
    v0, v1 = (float(x) for x in ts.utc_to_tt_s(np.array([load.header.valid_from_utc,
                                                          load.header.valid_to_utc])))
    inside = (t >= v0 - 1e-6) & (t < v1 - 1e-6) & np.isfinite(y)
    if not inside.any():
        return RollLoadVerification(False, "no truth samples inside the validity window", nan, nan, 0,
                                    len(segs), ncoef, tolerance_arcsec)
    rec = polyfit.evaluate(segs, t[inside])
    if not np.all(np.isfinite(rec)):
        return RollLoadVerification(False, f"{int(np.sum(~np.isfinite(rec)))} truth epochs not covered by a "
                                    "segment", nan, nan, int(inside.sum()), len(segs), ncoef, tolerance_arcsec)
    d = rec - y[inside]
    mx, rms = float(np.max(np.abs(d))), float(np.sqrt(np.mean(d * d)))
    if not mx <= tolerance_arcsec:
        worst = int(np.argmax(np.abs(d)))
        when = ts.format_iso_utc(ts.tt_s_to_utc(t[inside][worst:worst + 1]), 3)[0]
        return RollLoadVerification(False, f"max deviation {mx:.3f} arcsec > tolerance {tolerance_arcsec} "
                                    f"arcsec (at {when})", mx, rms, int(inside.sum()), len(segs), ncoef,
                                    tolerance_arcsec)
    return RollLoadVerification(True, "", mx, rms, int(inside.sum()), len(segs), ncoef, tolerance_arcsec)


def verify_product(path, warehouse, date: str, config: dict | None = None) -> tuple[bool, str]:
    """``products.verify`` hook: re-parse ``roll_<date>.load`` and verify it against the stored 1 Hz
    truth (``roll_profile`` of ``date``) with the run's [pointing] tolerance_arcsec, else
    :data:`DEFAULT_TOLERANCE_ARCSEC` (5 arcsec, the default mission's)."""
    from pathlib import Path

    p = Path(path)
    if date not in warehouse.dates("roll_profile"):
        return False, f"no roll_profile stored for {date} to verify against"
    tab = warehouse.read("roll_profile", [date])
    t = tab.column("epoch_tt_s").to_numpy()
    y = np.asarray(tab.column("roll_arcsec").to_pylist(), dtype=float)
    tol = float(config["pointing"]["tolerance_arcsec"]) if config else DEFAULT_TOLERANCE_ARCSEC
    v = verify_roll_load(p.read_bytes(), t, y, tol, file=p.name)
    return v.released, v.message()
