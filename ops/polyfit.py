"""Piecewise polynomial roll sets (GLAS memo, "Polynomial Fit to the Roll Profile" and Table 1).

A set is a list of consecutive segments [start, start + duration), each with a time tag (its start,
TT seconds here; UTC in the load), an order (degree) and coefficients in a numerically sound basis of
the scaled time

    τ = 2 (t − start) / duration − 1 ∈ [−1, 1],
    roll_arcsec(t) = Σ_k c_k T_k(τ)   (basis ``CHEBYSHEV``, T_k Chebyshev polynomials of the 1st kind,
                                       evaluated by Clenshaw's recurrence), or
    roll_arcsec(t) = Σ_k c_k τ^k      (basis ``POWER_TAU``, evaluated by Horner's rule).

The coefficients minimise the *maximum* deviation from the 1 Hz truth on the segment (``minimax``,
default: Lawson's iteratively reweighted least squares, converging to the best uniform approximation;
the GLAS requirement is a maximum deviation) or the squared deviation (``lsq``). Both are solved in the
Chebyshev basis on τ (well conditioned: the Chebyshev Vandermonde of 4320 samples on [−1, 1] has a
condition number of 3.3 / 4.5 / 5.6 for degrees 7 / 15 / 25, against 2e2 / 2e5 / 1e9 for powers of τ,
and the raw power basis in seconds over 1.2 h would be useless);
``POWER_TAU`` coefficients are converted from it. Each segment reports the RMS and maximum deviation
from the truth samples it covers.

- Fixed scheme (GLAS default): ``fit_fixed`` — consecutive ``segment_s`` segments (4320 s = 1.2 h) of
  one ``order`` (7): 20 × 8 = 160 coefficients for 24 h (memo: "20 sets of 7th order polynomial
  coefficients, with an associated start time tag", < 5 arcsec maximum deviation). On the memo's
  scenario: 3.0 arcsec max with minimax, 7.4 arcsec with least squares.
- Adaptive: ``fit_adaptive`` — for each candidate order (default 5, 7, ..., 15), a greedy cover: from
  the current start, the longest segment (doubling then bisection on the sample count, feasibility
  tested on every 10th sample against 0.9 × tolerance, then confirmed on all samples) whose maximum
  deviation stays below the tolerance; the order giving the fewest coefficients in total wins. Greedy
  is optimal for one order when feasibility is monotone in the segment length (a sub-interval of a
  feasible segment is feasible), which holds for these smooth profiles. Consecutive segments share
  their boundary instant (the boundary sample belongs to the next segment at evaluation).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import chebyshev as C
from numpy.polynomial import polynomial as P

BASES = ("CHEBYSHEV", "POWER_TAU")


@dataclass(frozen=True)
class RollSegment:
    start_tt_s: float
    duration_s: float
    order: int
    basis: str
    coefs: tuple[float, ...]          # arcsec, degree 0..order
    rms_error_arcsec: float
    max_error_arcsec: float
    n_samples: int

    @property
    def end_tt_s(self) -> float:
        return self.start_tt_s + self.duration_s


@dataclass(frozen=True)
class AdaptiveResult:
    segments: list[RollSegment]
    order: int
    n_coefficients: int
    tried: dict[int, int] = field(default_factory=dict)   # order → coefficient count (None if infeasible)


def tau_of(t_tt_s, start_tt_s: float, duration_s: float) -> np.ndarray:
    return 2.0 * (np.asarray(t_tt_s, float) - start_tt_s) / duration_s - 1.0


def eval_basis(coefs, tau, basis: str = "CHEBYSHEV") -> np.ndarray:
    """Σ c_k T_k(τ) (Clenshaw) or Σ c_k τ^k (Horner)."""
    if basis == "CHEBYSHEV":
        return C.chebval(tau, np.asarray(coefs, float))
    if basis == "POWER_TAU":
        return P.polyval(tau, np.asarray(coefs, float))
    raise ValueError(f"unknown basis {basis!r}; valid: {', '.join(BASES)}")


METHODS = ("minimax", "lsq")


def _vander(tau, order, basis):
    if basis == "CHEBYSHEV":
        return C.chebvander(tau, order)
    if basis == "POWER_TAU":
        return P.polyvander(tau, order)
    raise ValueError(f"unknown basis {basis!r}; valid: {', '.join(BASES)}")


def _wls_cheb(V, y, w=None):
    """Weighted least squares by the normal equations on the Chebyshev Vandermonde (cond(V) ≤ ~6 on
    [-1, 1] for degrees ≤ 25, so cond(VᵀV) ≤ ~40 loses nothing in double precision; Lawson weights
    raise it, which the 1e-12 weight floor bounds; this
    avoids LAPACK least squares, which is ~70× slower when BLAS threads are oversubscribed)."""
    Vw = V if w is None else V * w[:, None]
    try:
        return np.linalg.solve(Vw.T @ V, Vw.T @ y)
    except np.linalg.LinAlgError:
        if w is not None:
            raise
        return np.linalg.lstsq(V, y, rcond=None)[0]    # fewer distinct samples than coefficients


def _fit(tau, y, order, basis, method="minimax", iterations: int = 60):
    """Coefficients on τ: ``lsq`` = least squares; ``minimax`` = Lawson's iteratively reweighted least
    squares (Lawson 1961; Rice & Usow 1968), which converges to the best uniform (L∞) approximation —
    the requirement is a *maximum* deviation, so this is the right norm; it lowers the 7th-order, 1.2 h
    maximum deviation by a factor ~2.5 against least squares on the memo's profile. Best iterate kept.
    The fit is always done in the Chebyshev basis; ``POWER_TAU`` coefficients are converted from it
    (numpy ``cheb2poly``)."""
    if basis not in BASES:
        raise ValueError(f"unknown basis {basis!r}; valid: {', '.join(BASES)}")
    if method not in METHODS:
        raise ValueError(f"unknown fit method {method!r}; valid: {', '.join(METHODS)}")
    V = C.chebvander(tau, order)
    c = _wls_cheb(V, y)
    if method == "minimax":
        r = np.abs(V @ c - y)
        best_c, best_e = c, r.max()
        w = np.full(y.size, 1.0 / y.size)
        for _ in range(iterations):
            w = w * r
            tot = w.sum()
            if not np.isfinite(tot) or tot <= 0.0:
                break
            w = np.maximum(w / tot, 1e-12 * w.max() / tot)
            try:
                c = _wls_cheb(V, y, w)
            except np.linalg.LinAlgError:
                break
            r = np.abs(V @ c - y)
            e = r.max()
            if e < best_e:
                best_c, best_e = c, e
        c = best_c
    return C.cheb2poly(c) if basis == "POWER_TAU" else c


def fit_segment(t_tt_s, roll_arcsec, start_tt_s: float, duration_s: float, order: int,
                basis: str = "CHEBYSHEV", method: str = "minimax") -> RollSegment:
    """Least-squares fit of one segment to the samples with start ≤ t < start + duration (NaN skipped)."""
    t = np.asarray(t_tt_s, float)
    y = np.asarray(roll_arcsec, float)
    sel = (t >= start_tt_s) & (t < start_tt_s + duration_s) & np.isfinite(y)
    if sel.sum() < order + 1:
        raise ValueError(f"segment at {start_tt_s} s: {int(sel.sum())} valid samples for order {order}")
    tau = tau_of(t[sel], start_tt_s, duration_s)
    c = _fit(tau, y[sel], order, basis, method)
    res = eval_basis(c, tau, basis) - y[sel]
    return RollSegment(float(start_tt_s), float(duration_s), int(order), basis, tuple(float(x) for x in c),
                       float(np.sqrt(np.mean(res * res))), float(np.max(np.abs(res))), int(sel.sum()))


def evaluate(segments: list[RollSegment], t_tt_s) -> np.ndarray:
    """Roll (arcsec) of a set at TT epochs; NaN outside every segment. The last segment includes its end."""
    t = np.atleast_1d(np.asarray(t_tt_s, float))
    out = np.full(t.size, np.nan)
    for k, s in enumerate(segments):
        last = k == len(segments) - 1
        sel = (t >= s.start_tt_s) & ((t <= s.end_tt_s) if last else (t < s.end_tt_s))
        if sel.any():
            out[sel] = eval_basis(s.coefs, tau_of(t[sel], s.start_tt_s, s.duration_s), s.basis)
    return out


def fit_fixed(t_tt_s, roll_arcsec, start_tt_s: float, end_tt_s: float, segment_s: float = 4320.0,
              order: int = 7, basis: str = "CHEBYSHEV", method: str = "minimax") -> list[RollSegment]:
    """GLAS scheme: consecutive ``segment_s`` segments from ``start_tt_s`` to ``end_tt_s`` (the last one
    shortened if the span is not a multiple; a last piece with fewer than 2 (order + 1) valid samples
    is joined to the one before)."""
    if segment_s <= 0 or end_tt_s <= start_tt_s:
        raise ValueError("segment_s must be > 0 and end after start")
    n = int(np.ceil((end_tt_s - start_tt_s) / segment_s - 1e-9))
    bounds = [(start_tt_s + k * segment_s, min(start_tt_s + (k + 1) * segment_s, end_tt_s)) for k in range(n)]
    t = np.asarray(t_tt_s, float)
    y = np.asarray(roll_arcsec, float)
    if len(bounds) > 1:
        a, b = bounds[-1]
        if np.sum((t >= a) & (t < b) & np.isfinite(y)) < 2 * (order + 1):   # a sliver: join the previous
            bounds[-2:] = [(bounds[-2][0], b)]
    return [fit_segment(t, y, a, b - a, order, basis, method) for a, b in bounds]


def _max_err(t, y, i0, i1, order, basis, method, iterations, stride=1):
    """Max |fit − truth| of samples i0..i1-1 fitted as one segment [t[i0], t[i1-1]] (every ``stride``-th
    sample, both ends always included)."""
    stride = max(1, min(stride, (i1 - i0) // (3 * (order + 1))))     # keep >= 3 samples per coefficient
    idx = np.unique(np.concatenate([np.arange(i0, i1, stride), [i1 - 1]]))
    tt = t[idx]
    tau = 2.0 * (tt - t[i0]) / (t[i1 - 1] - t[i0]) - 1.0
    c = _fit(tau, y[idx], order, basis, method, iterations)
    return float(np.max(np.abs(eval_basis(c, tau, basis) - y[idx])))


def _greedy(t, y, tol, order, basis, method, min_len, max_len, stride):
    """Greedy cover with the longest feasible segments of one order (sample index bounds). The search
    tests feasibility on every ``stride``-th sample against 0.9 × tol; each chosen segment is then
    checked on all samples and shortened by 2 % until it meets tol."""
    n = t.size
    bounds = []
    i0 = 0
    search_tol = 0.9 * tol

    def feasible(L, full=False):
        if full:
            return _max_err(t, y, i0, i0 + L, order, basis, method, 60) < tol
        return _max_err(t, y, i0, i0 + L, order, basis, method, 15, stride) < search_tol

    while i0 < n - 1:
        rem = n - i0
        first = min(max(order + 2, min_len), rem)
        if not feasible(first, full=True):
            return None
        good, bad, L = first, None, first
        while bad is None:                          # doubling
            L2 = min(2 * L, rem, max_len)
            if L2 == L:
                break
            if feasible(L2):
                good = L = L2
            else:
                bad = L2
        if bad is not None:
            while bad - good > max(1, stride):      # bisection on the sample count
                mid = (good + bad) // 2
                if feasible(mid):
                    good = mid
                else:
                    bad = mid
        while good > first and not feasible(good, full=True):
            good = max(first, int(good * 0.98))
        # the next segment starts at the last sample of this one (segments share boundary instants)
        bounds.append((i0, i0 + good))
        i0 = i0 + good - 1
    return bounds


def fit_adaptive(t_tt_s, roll_arcsec, tolerance_arcsec: float, orders=range(5, 16, 2),
                 basis: str = "CHEBYSHEV", method: str = "minimax", min_segment_s: float = 60.0,
                 max_segment_s: float = 86400.0, end_tt_s: float | None = None,
                 search_stride: int = 10) -> AdaptiveResult:
    """Adaptive boundaries: the fewest coefficients whose every segment stays below ``tolerance_arcsec``
    (maximum deviation on the samples). Samples must be evenly spaced and finite (a gap-free profile).
    ``end_tt_s``: extend the last segment's validity to this instant (default: the last sample)."""
    t = np.asarray(t_tt_s, float)
    y = np.asarray(roll_arcsec, float)
    if not np.all(np.isfinite(y)):
        raise ValueError("adaptive fit needs a profile without gaps (non-ok epochs)")
    step = float(np.median(np.diff(t)))
    min_len = max(2, int(round(min_segment_s / step)) + 1)
    max_len = int(round(max_segment_s / step)) + 1
    best = None
    tried = {}
    for order in orders:
        b = _greedy(t, y, tolerance_arcsec, order, basis, method, min_len, max_len, search_stride)
        tried[int(order)] = None if b is None else len(b) * (order + 1)
        if b is not None and (best is None or len(b) * (order + 1) < best[0]):
            best = (len(b) * (order + 1), order, b)
    if best is None:
        raise ValueError(f"no order in {list(orders)} meets {tolerance_arcsec} arcsec")
    _, order, bounds = best
    segs = []
    for k, (i0, i1) in enumerate(bounds):
        s0 = t[i0]
        s1 = t[i1 - 1]
        tt, yy = t[i0:i1], y[i0:i1]
        tau = tau_of(tt, s0, s1 - s0)
        c = _fit(tau, yy, order, basis, method)
        res = eval_basis(c, tau, basis) - yy
        dur = (max(end_tt_s, s1) if (end_tt_s is not None and k == len(bounds) - 1) else s1) - s0
        if dur != s1 - s0:   # validity extended past the last sample: re-express on the longer τ
            c = _refit_on(c, basis, s0, s1 - s0, dur, order)
        segs.append(RollSegment(float(s0), float(dur), int(order), basis, tuple(float(x) for x in c),
                                float(np.sqrt(np.mean(res * res))), float(np.max(np.abs(res))), int(tt.size)))
    return AdaptiveResult(segs, int(order), int(best[0]), tried)


def _refit_on(c, basis, s0, dur_old, dur_new, order):
    """Same polynomial expressed on a longer τ interval (exact: interpolation at order+1 Chebyshev
    points inside the old interval)."""
    x = np.cos(np.pi * (np.arange(order + 1) + 0.5) / (order + 1))
    t = s0 + (x + 1.0) * 0.5 * dur_old
    v = eval_basis(c, x, basis)
    tau_new = tau_of(t, s0, dur_new)
    return np.linalg.solve(_vander(tau_new, order, basis), v)   # (order+1)² system, exact


def set_errors(segments: list[RollSegment], t_tt_s, roll_arcsec) -> tuple[float, float, int]:
    """(max, rms, n) deviation of a set from the truth at the truth's finite samples inside the set."""
    r = evaluate(segments, t_tt_s)
    y = np.asarray(roll_arcsec, float)
    ok = np.isfinite(r) & np.isfinite(y)
    d = r[ok] - y[ok]
    if d.size == 0:
        return float("nan"), float("nan"), 0
    return float(np.max(np.abs(d))), float(np.sqrt(np.mean(d * d))), int(d.size)
