"""Interpolation of tabulated ephemerides: Hermite (positions + velocities) and Lagrange (positions).

Pure numpy, vectorized over query epochs. Times are any continuous scale in seconds (callers use
``t_tt_s``); values are any frame/unit (callers pass GCRF metres and m/s). Each query uses a sliding
window of the ``n_points`` tabulated samples centred on it (clipped at the ends of the table), so the
tabulation need not be evenly spaced.

- Hermite: the osculating polynomial of degree 2m-1 matching m positions and m velocities
  (Burden & Faires, *Numerical Analysis*, sec. 3.4, eq. 3.4 written with Lagrange basis:
  ``H_j = [1 - 2 L_j'(t_j)(t - t_j)] L_j(t)^2``, ``K_j = (t - t_j) L_j(t)^2``). Its derivative is
  returned as the interpolated velocity, consistent with the interpolated position.
- Lagrange: the degree n-1 polynomial through n positions (order 8-10 means 9-11 points for 60 s
  LEO data; Burden & Faires sec. 3.1); its derivative is the interpolated velocity.

Fast path (``hermite``, ``lagrange``): Newton divided differences computed once per distinct window and
evaluated with a Horner-type recurrence for value and derivative; plain reference path
(``hermite_reference``, ``lagrange_reference``): the Lagrange-basis formulas above per query. They agree to
round-off (tests/test_nodes.py); bench/bench_nodes.py times them.

Neither extrapolates: a query outside [t_first, t_last] raises ``ValueError``.
"""
from __future__ import annotations

import numpy as np


def _windows(t_tab: np.ndarray, t_q: np.ndarray, n_points: int) -> np.ndarray:
    """Start index of the n_points window centred on each query (clipped to the table)."""
    n = t_tab.size
    if n < n_points:
        raise ValueError(f"interpolation needs at least {n_points} tabulated points, got {n}")
    if np.any(np.diff(t_tab) <= 0):
        raise ValueError("tabulated epochs must be strictly increasing")
    if np.any(t_q < t_tab[0] - 1e-9) or np.any(t_q > t_tab[-1] + 1e-9):
        raise ValueError(f"query epochs outside the tabulated span [{t_tab[0]}, {t_tab[-1]}] s (no extrapolation)")
    idx = np.searchsorted(t_tab, t_q, side="right") - 1          # interval containing t
    start = idx - (n_points // 2 - 1) if n_points % 2 == 0 else idx - n_points // 2
    return np.clip(start, 0, n - n_points)


def _lagrange_basis(tw: np.ndarray, tq: np.ndarray):
    """Lagrange basis L_j(t) and L_j'(t) for windows tw (Q, m) at tq (Q,). Returns (L, dL), each (Q, m)."""
    Q, m = tw.shape
    d = tq[:, None] - tw                                  # (Q, m): t - t_k
    diff = tw[:, :, None] - tw[:, None, :]                 # (Q, m, m): t_j - t_k
    eye = np.eye(m, dtype=bool)
    diff_ = np.where(eye, 1.0, diff)
    denom = np.prod(diff_, axis=2)                         # prod_{k!=j} (t_j - t_k)
    # numerator prod_{k != j} (t - t_k), without division (safe at the nodes)
    dd = np.broadcast_to(d[:, None, :], (Q, m, m))
    num = np.prod(np.where(eye, 1.0, dd), axis=2)
    L = num / denom
    # derivative: sum_{k != j} prod_{l != j, k} (t - t_l)
    dL = np.zeros_like(L)
    for k in range(m):
        mask = eye | (np.arange(m)[None, :] == k)          # exclude l == j and l == k
        prod = np.prod(np.where(mask, 1.0, dd), axis=2)    # (Q, m) over j
        contrib = np.where(np.arange(m) == k, 0.0, prod)   # k != j
        dL += contrib
    return L, dL / denom


def _prep(t_tab_s, values, t_q_s, n_points):
    t_tab = np.asarray(t_tab_s, dtype=float)
    y = np.asarray(values, dtype=float)
    tq = np.atleast_1d(np.asarray(t_q_s, dtype=float))
    if y.shape[0] != t_tab.size:
        raise ValueError(f"{y.shape[0]} values for {t_tab.size} epochs")
    start = _windows(t_tab, tq, n_points)
    win = start[:, None] + np.arange(n_points)[None, :]
    # centre and scale time for conditioning
    t0 = t_tab[win[:, n_points // 2]]
    h = np.maximum(t_tab[win[:, -1]] - t_tab[win[:, 0]], 1e-12)
    tw = (t_tab[win] - t0[:, None]) / h[:, None]
    s = (tq - t0) / h
    return y, win, tw, s, h


def hermite_reference(t_tab_s, r_tab, v_tab, t_q_s, n_points: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Plain reference path of :func:`hermite`: the Lagrange-basis form evaluated per query.

    t_tab_s (N,) strictly increasing seconds; r_tab (N, 3) [m]; v_tab (N, 3) [m/s] (d r / d t in the
    same frame); t_q_s (Q,). Uses n_points samples per query (polynomial degree 2·n_points − 1;
    6 points at 60 s reproduce a LEO orbit to ~1e-6 m). Returns (r (Q, 3) [m], v (Q, 3) [m/s]).
    """
    y, win, tw, s, h = _prep(t_tab_s, r_tab, t_q_s, n_points)
    vd = np.asarray(v_tab, dtype=float)
    L, dL = _lagrange_basis(tw, s)                       # in scaled time
    m = n_points
    eye = np.eye(m, dtype=bool)
    diff = tw[:, :, None] - tw[:, None, :]
    inv = np.where(eye, 0.0, 1.0 / np.where(eye, 1.0, diff))
    dLj_at_j = inv.sum(axis=2)                           # L_j'(t_j) in scaled time, (Q, m)
    dt = s[:, None] - tw                                 # (Q, m)
    a = 1.0 - 2.0 * dLj_at_j * dt
    H = a * L * L
    K = dt * L * L
    dH = -2.0 * dLj_at_j * L * L + a * 2.0 * L * dL
    dK = L * L + dt * 2.0 * L * dL
    yw = y[win]                                          # (Q, m, 3)
    vw = vd[win] * h[:, None, None]                      # velocity in scaled time units
    r = np.einsum("qm,qmk->qk", H, yw) + np.einsum("qm,qmk->qk", K, vw)
    v = (np.einsum("qm,qmk->qk", dH, yw) + np.einsum("qm,qmk->qk", dK, vw)) / h[:, None]
    return r, v


def lagrange_reference(t_tab_s, r_tab, t_q_s, n_points: int = 9) -> tuple[np.ndarray, np.ndarray]:
    """Plain reference path of :func:`lagrange`: the Lagrange-basis form evaluated per query.

    t_tab_s (N,) seconds; r_tab (N, k) any unit; t_q_s (Q,). Returns (value (Q, k), derivative (Q, k)
    per second), the derivative being that of the interpolating polynomial.
    """
    y, win, tw, s, h = _prep(t_tab_s, r_tab, t_q_s, n_points)
    L, dL = _lagrange_basis(tw, s)
    yw = y[win]
    return np.einsum("qm,qmk->qk", L, yw), np.einsum("qm,qmk->qk", dL, yw) / h[:, None]


def _divided_differences(z: np.ndarray, f: np.ndarray, df: np.ndarray | None) -> np.ndarray:
    """Newton divided-difference coefficients per window (Burden & Faires alg. 3.2 / 3.3 for repeated
    nodes). z (U, K) nodes (each node twice for Hermite), f (U, K, D) values, df (U, K, D) derivatives
    at repeated nodes or None. Returns c (U, K, D) with p(x) = Σ c_k Π_{j<k} (x − z_j)."""
    U, K, D = f.shape
    c = f.copy()
    out = np.empty_like(c)
    out[:, 0] = c[:, 0]
    for k in range(1, K):
        dz = z[:, k:] - z[:, :-k]                          # (U, K-k)
        num = c[:, 1:K - k + 1] - c[:, :K - k]
        if k == 1 and df is not None:
            rep = dz == 0
            c_new = np.where(rep[:, :, None], df[:, 1:], num / np.where(rep, 1.0, dz)[:, :, None])
        else:
            c_new = num / dz[:, :, None]
        c = c_new
        out[:, k] = c[:, 0]
    return out


def _newton_eval(coef: np.ndarray, z: np.ndarray, x: np.ndarray):
    """Value and derivative of the Newton form at x. coef (Q, K, D), z (Q, K), x (Q,)."""
    K = coef.shape[1]
    p = coef[:, K - 1].copy()
    dp = np.zeros_like(p)
    for k in range(K - 2, -1, -1):
        w = (x - z[:, k])[:, None]
        dp = dp * w + p
        p = p * w + coef[:, k]
    return p, dp


def _windowed(t_tab_s, y, dy, t_q_s, n_points):
    """Shared fast path: one Newton polynomial per distinct window, evaluated at its queries."""
    t_tab = np.asarray(t_tab_s, dtype=float)
    y = np.asarray(y, dtype=float)
    tq = np.atleast_1d(np.asarray(t_q_s, dtype=float))
    if y.shape[0] != t_tab.size:
        raise ValueError(f"{y.shape[0]} values for {t_tab.size} epochs")
    start = _windows(t_tab, tq, n_points)
    uniq, inv = np.unique(start, return_inverse=True)
    win = uniq[:, None] + np.arange(n_points)[None, :]      # (U, m)
    t0 = t_tab[win[:, n_points // 2]]
    h = np.maximum(t_tab[win[:, -1]] - t_tab[win[:, 0]], 1e-12)
    s = (t_tab[win] - t0[:, None]) / h[:, None]             # scaled nodes, (U, m)
    if dy is None:
        z, f, df = s, y[win], None
    else:
        z = np.repeat(s, 2, axis=1)
        f = np.repeat(y[win], 2, axis=1)
        df = np.repeat(np.asarray(dy, float)[win] * h[:, None, None], 2, axis=1)
    coef = _divided_differences(z, f, df)
    x = (tq - t0[inv]) / h[inv]
    # evaluated in blocks of queries: coef[inv] for a 2-day 1 Hz grid is (172 800, 12, 3) — 50 MB with
    # its temporaries ~190 MB a call; per query the arithmetic is the same, so are the results
    p = np.empty((tq.size, y.shape[1]))
    dp = np.empty_like(p)
    for a in range(0, tq.size, _BLOCK):
        k = inv[a:a + _BLOCK]
        p[a:a + _BLOCK], d = _newton_eval(coef[k], z[k], x[a:a + _BLOCK])
        dp[a:a + _BLOCK] = d / h[k][:, None]
    return p, dp


_BLOCK = 8192      # queries per block of _windowed's evaluation


def hermite(t_tab_s, r_tab, v_tab, t_q_s, n_points: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Hermite interpolation of positions with their velocities, vectorized over queries.

    t_tab_s (N,) strictly increasing seconds; r_tab (N, 3) [m]; v_tab (N, 3) [m/s] (d r / d t in the
    same frame); t_q_s (Q,). Uses n_points samples per query (polynomial degree 2·n_points − 1;
    6 points at 60 s reproduce a LEO orbit to ~1e-7 m). Newton form with confluent divided differences
    computed once per distinct window (Burden & Faires alg. 3.3); :func:`hermite_reference` is the
    plain per-query Lagrange-basis path (tests/test_nodes.py checks they agree).
    Returns (r (Q, 3) [m], v (Q, 3) [m/s]).
    """
    return _windowed(t_tab_s, r_tab, v_tab, t_q_s, n_points)


def lagrange(t_tab_s, r_tab, t_q_s, n_points: int = 9) -> tuple[np.ndarray, np.ndarray]:
    """Lagrange interpolation of positions (order n_points − 1; 9-11 points = order 8-10), vectorized.

    t_tab_s (N,) seconds; r_tab (N, k) any unit; t_q_s (Q,). Returns (value (Q, k), derivative (Q, k)
    per second). Newton divided differences once per distinct window; :func:`lagrange_reference` is the
    plain path.
    """
    return _windowed(t_tab_s, r_tab, None, t_q_s, n_points)


def interpolate_states(t_tab_s, r_tab, v_tab, t_q_s, method: str = "hermite",
                       n_points: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Dispatch: ``method`` "hermite" (positions + velocities, default 6 points) or "lagrange"
    (positions only, default 9 points = order 8; velocities from its derivative)."""
    if method == "hermite":
        if v_tab is None:
            raise ValueError("Hermite interpolation needs tabulated velocities; use method='lagrange'")
        return hermite(t_tab_s, r_tab, v_tab, t_q_s, n_points or 6)
    if method == "lagrange":
        return lagrange(t_tab_s, r_tab, t_q_s, n_points or 9)
    raise ValueError(f"unknown interpolation method {method!r}; expected 'hermite' or 'lagrange'")
