"""Batch least-squares orbit determination from GPS-derived positions (ops.propagator dynamics).

Estimated parameters: the GCRF state (r, v) at ``epoch_tt_s`` and, when the force model has drag,
a drag scale factor k (density multiplied by k, ``Spacecraft.drag_scale``), when it has solar
radiation pressure (``ops.srp``), the radiation-pressure coefficient C_R (``Spacecraft.cr``) and, when
asked (``estimate_along_accel``), a constant empirical along-track acceleration a_T [m/s²]
(``Spacecraft.along_accel_mps2``, ops.propagator).
Observations: GCRF positions [m] at TT epochs, equal weights.

Algorithm (Gauss-Newton, Montenbruck & Gill, *Satellite Orbits*, sect. 8.1, eqs. 8.15-8.22 without a
priori information; Tapley, Schutz & Born, *Statistical Orbit Determination*, sect. 4.3):

1. propagate the current estimate to every observation epoch (both sides of the epoch);
2. the design matrix H = ∂r(t_j)/∂x by one-sided finite differences — one extra propagation per
   parameter (δr = 1 m, δv = 1 mm/s, δk = 0.05, δC_R = 0.05, δa_T = 1e-9 m/s²: ~10 m along-track
   after a day, far above the integrator's noise and small enough to stay linear); recomputed only
   while the previous correction moved the position by more than ``REUSE_PARTIALS_M`` (10 m): below
   that the partials change by ~1e-6 of themselves (the dynamics are linear over 10 m), so the
   iteration converges to the same solution (a chord / frozen-Jacobian Gauss-Newton step; the
   state partials are J2 approximations anyway, ``partials_force``) and the fit costs 1-2
   propagations an iteration instead of 8-10;
3. solve the column-scaled linear least-squares problem H Δx = y − r(x) (numpy lstsq, SVD);
4. edit: after the first iteration, a point is rejected when one of its x/y/z residuals exceeds
   ``outlier_sigma`` times that axis's RMS over the accepted points (re-evaluated every iteration, so
   points come back when the orbit improves);
5. converged when the RMS changes by less than ``convergence_m`` and the position correction is below
   10·``convergence_m``.

Fails with :class:`OrbitFitError` (a ``ValueError``) when there are too few points, when the RMS grows
beyond 100 km and keeps growing (divergence) or when ``max_iterations`` pass without convergence.
Residuals are reported per axis in GCRF x/y/z and in the radial/along-track/cross-track (RTN) frame of
the fitted orbit at each observation.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ops import propagator as prop


class OrbitFitError(ValueError):
    """The batch fit could not produce an orbit (too few points, divergence, no convergence)."""

    def __init__(self, reason: str, history: list | None = None):
        super().__init__(reason)
        self.reason = reason
        self.history = history or []


@dataclass
class OrbitFitResult:
    epoch_tt_s: float
    r_gcrf_m: np.ndarray
    v_gcrf_mps: np.ndarray
    drag_scale: float
    iterations: int
    n_points: int
    n_used: int
    n_rejected: int
    rms_m: float                         # 3-D RMS of the accepted residuals
    rms_xyz_m: np.ndarray                # (3,) per GCRF axis
    rms_rtn_m: np.ndarray                # (3,) radial, along-track, cross-track
    residuals_gcrf_m: np.ndarray         # (N, 3) observed − computed, all points
    residuals_rtn_m: np.ndarray          # (N, 3)
    used: np.ndarray                     # (N,) bool
    estimate_drag_scale: bool
    status: str = "converged"
    history: list = field(default_factory=list)   # RMS per iteration [m]
    covariance: np.ndarray | None = None          # formal covariance of the parameters (scaled by σ²)
    cr: float = float("nan")                      # radiation-pressure coefficient (fitted or given)
    estimate_cr: bool = False
    along_accel_mps2: float = 0.0                 # empirical along-track acceleration [m/s²] (fitted or given)
    estimate_along_accel: bool = False


# the parameters beyond the state: Spacecraft attribute (also the OrbitFitResult field and the orbit_fit
# column) -> finite-difference step (module docstring)
FITTED_PARAMETERS = {"drag_scale": 0.05, "cr": 0.05, "along_accel_mps2": 1e-9}


def rtn_basis(r_m, v_mps) -> np.ndarray:
    """(N, 3, 3) rows R = r/|r|, T = N × R, N = r × v/|r × v| (radial, along-track, cross-track)."""
    r = np.atleast_2d(r_m)
    v = np.atleast_2d(v_mps)
    R = r / np.linalg.norm(r, axis=1)[:, None]
    h = np.cross(r, v)
    N = h / np.linalg.norm(h, axis=1)[:, None]
    T = np.cross(N, R)
    return np.stack([R, T, N], axis=1)


def to_rtn(d_gcrf, r_ref_m, v_ref_mps) -> np.ndarray:
    """Vectors (N, 3) in GCRF → radial/along/cross components in the RTN frame of the reference state."""
    B = rtn_basis(r_ref_m, v_ref_mps)
    return np.einsum("nij,nj->ni", B, np.atleast_2d(d_gcrf))


def _positions(epoch, x, t_obs, force, sc, space_weather, names, integrator):
    """Positions and velocities at ``t_obs`` for the parameter vector ``x`` (state, then ``names``)."""
    s = replace(sc, **{n: float(x[6 + j]) for j, n in enumerate(names)}) if names else sc
    tr = prop.propagate(epoch, x[:3], x[3:6], t_obs, force, s, space_weather=space_weather,
                        integrator=integrator)
    return tr.r_m, tr.v_mps


REUSE_PARTIALS_M = 10.0


def _design_matrix(epoch, x, t, rc, steps, force, partials_force, sc, space_weather, names, integrator):
    """H = ∂r(t_j)/∂x (N, 3, n_par) by one-sided finite differences (module docstring, step 2); the six
    state columns with ``partials_force`` when given, the others (and all without it) with ``force``
    about the nominal positions ``rc``."""
    n_par = len(x)
    H = np.empty((t.size, 3, n_par))
    rbase = None
    if partials_force is not None:
        rbase, _ = _positions(epoch, x, t, partials_force, sc, space_weather, names, integrator)
    for k in range(n_par):
        xk = x.copy()
        xk[k] += steps[k]
        cheap = k < 6 and partials_force is not None
        rk, _ = _positions(epoch, xk, t, partials_force if cheap else force, sc, space_weather, names, integrator)
        H[:, :, k] = (rk - (rbase if cheap else rc)) / steps[k]
    return H


def fit_orbit(t_obs_tt_s, r_obs_gcrf_m, epoch_tt_s: float, r0_gcrf_m, v0_gcrf_mps,
              force: "prop.ForceModel", spacecraft: "prop.Spacecraft", *, estimate_drag_scale: bool = True,
              max_iterations: int = 10, outlier_sigma: float = 4.0, convergence_m: float = 1e-3,
              min_points: int = 20, space_weather=None, integrator: str = "numba",
              partials_force: "prop.ForceModel | None" = None, estimate_cr: bool = True,
              estimate_along_accel: bool = False) -> OrbitFitResult:
    """Fit the GCRF state at ``epoch_tt_s`` (initial guess r0, v0) and optionally the drag scale,
    (``estimate_cr`` with ``force.srp_model`` set) C_R, starting from ``spacecraft.cr``, and
    (``estimate_along_accel``) the empirical along-track acceleration from ``spacecraft.along_accel_mps2``.

    t_obs_tt_s (N,) TT s; r_obs_gcrf_m (N, 3) m. ``outlier_sigma`` ≤ 0 disables editing.
    ``partials_force``: a cheaper force model (J2 only) for the six state partials — the Jacobian
    only steers the Gauss-Newton steps, so the solution is the same (residuals always use ``force``);
    the drag-scale partial always uses ``force``. Two-body partials are too crude over a day (J2
    moves the node and the along-track phase): the iterations then contract by only ~0.7 each.
    Returns :class:`OrbitFitResult`; raises :class:`OrbitFitError`."""
    t = np.asarray(t_obs_tt_s, float)
    y = np.asarray(r_obs_gcrf_m, float)
    ok = np.all(np.isfinite(y), axis=1) & np.isfinite(t)
    t, y = t[ok], y[ok]
    with_drag = bool(estimate_drag_scale) and force.drag_model != "none"
    with_cr = bool(estimate_cr) and force.srp_model != "none"
    names = tuple(n for n, on in (("drag_scale", with_drag), ("cr", with_cr),
                                  ("along_accel_mps2", bool(estimate_along_accel))) if on)
    n_par = 6 + len(names)
    if t.size < max(min_points, 2 * n_par):
        raise OrbitFitError(f"too few observations for an orbit fit: {t.size} (need {max(min_points, 2 * n_par)})")
    x = np.concatenate([np.asarray(r0_gcrf_m, float).reshape(3), np.asarray(v0_gcrf_mps, float).reshape(3),
                        [float(getattr(spacecraft, n)) for n in names]])
    steps = np.array([1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3] + [FITTED_PARAMETERS[n] for n in names])
    used = np.ones(t.size, bool)
    history: list[float] = []
    prev_rms = np.inf
    cov = None
    H, moved_m = None, np.inf
    for it in range(1, max_iterations + 1):
        rc, _ = _positions(epoch_tt_s, x, t, force, spacecraft, space_weather, names, integrator)
        res = y - rc
        if it > 1 and outlier_sigma and outlier_sigma > 0:
            ax_rms = np.sqrt(np.mean(res[used] ** 2, axis=0))
            used = np.all(np.abs(res) <= outlier_sigma * ax_rms[None, :], axis=1)
            if used.sum() < max(min_points, 2 * n_par):
                raise OrbitFitError(f"outlier editing left {used.sum()} points (of {t.size})", history)
        rms = float(np.sqrt(np.mean(np.sum(res[used] ** 2, axis=1))))
        history.append(rms)
        if not np.isfinite(rms) or (it > 1 and rms > 1e5 and rms > history[-2]):
            raise OrbitFitError(f"orbit fit diverged: RMS {rms:.3g} m at iteration {it}", history)
        if H is None or moved_m > REUSE_PARTIALS_M:
            H = _design_matrix(epoch_tt_s, x, t, rc, steps, force, partials_force, spacecraft, space_weather,
                               names, integrator)
        A = H[used].reshape(-1, n_par)
        b = res[used].reshape(-1)
        scale = np.linalg.norm(A, axis=0)
        scale[scale == 0] = 1.0
        dxs, *_ = np.linalg.lstsq(A / scale, b, rcond=None)
        dx = dxs / scale
        try:
            sigma2 = float(b @ b) / max(b.size - n_par, 1)
            cov = np.linalg.inv((A / scale).T @ (A / scale)) / np.outer(scale, scale) * sigma2
        except np.linalg.LinAlgError:
            cov = None
        x[:n_par] += dx
        moved_m = float(np.linalg.norm(dx[:3]))
        if abs(prev_rms - rms) < convergence_m and np.linalg.norm(dx[:3]) < 10 * convergence_m:
            break
        prev_rms = rms
    else:
        raise OrbitFitError(f"orbit fit did not converge in {max_iterations} iterations "
                            f"(RMS history {', '.join(f'{h:.4g}' for h in history)} m)", history)
    # final residuals at the solution
    rc, vc = _positions(epoch_tt_s, x, t, force, spacecraft, space_weather, names, integrator)
    res = y - rc
    rtn = to_rtn(res, rc, vc)
    fitted = {n: float(x[6 + j]) for j, n in enumerate(names)}
    r_used = res[used]
    return OrbitFitResult(
        epoch_tt_s=float(epoch_tt_s), r_gcrf_m=x[:3].copy(), v_gcrf_mps=x[3:6].copy(),
        drag_scale=fitted.get("drag_scale", float(spacecraft.drag_scale)), iterations=it,
        n_points=int(t.size), n_used=int(used.sum()), n_rejected=int((~used).sum()),
        rms_m=float(np.sqrt(np.mean(np.sum(r_used ** 2, axis=1)))),
        rms_xyz_m=np.sqrt(np.mean(r_used ** 2, axis=0)), rms_rtn_m=np.sqrt(np.mean(rtn[used] ** 2, axis=0)),
        residuals_gcrf_m=res, residuals_rtn_m=rtn, used=used, estimate_drag_scale=with_drag,
        history=history, covariance=cov, cr=fitted.get("cr", float(spacecraft.cr)), estimate_cr=with_cr,
        along_accel_mps2=fitted.get("along_accel_mps2", float(spacecraft.along_accel_mps2)),
        estimate_along_accel="along_accel_mps2" in fitted)


def initial_state_from_ephemeris(t_tt_s, r_gcrf_m, v_gcrf_mps, epoch_tt_s: float):
    """Initial guess at ``epoch_tt_s``: the tabulated state interpolated (Hermite with velocities, or
    Lagrange order 8 on positions) — only inside the table; else the nearest sample (its own epoch
    is then returned)."""
    from ops.interpolation import interpolate_states

    t = np.asarray(t_tt_s, float)
    if t[0] <= epoch_tt_s <= t[-1]:
        method = "hermite" if v_gcrf_mps is not None else "lagrange"
        r, v = interpolate_states(t, r_gcrf_m, v_gcrf_mps, np.array([epoch_tt_s]), method)
        return float(epoch_tt_s), r[0], v[0]
    k = int(np.argmin(np.abs(t - epoch_tt_s)))
    if v_gcrf_mps is None:
        from ops.interpolation import lagrange
        _, v = lagrange(t, r_gcrf_m, t[k:k + 1], min(9, t.size))
        return float(t[k]), np.asarray(r_gcrf_m)[k], v[0]
    return float(t[k]), np.asarray(r_gcrf_m)[k], np.asarray(v_gcrf_mps)[k]


def prediction_error_rtn(t_pred_tt_s, r_pred_gcrf_m, v_pred_gcrf_mps, t_obs_tt_s, r_obs_gcrf_m):
    """Observed − predicted position differences (N, 3) [m] in the RTN frame of the predicted state at
    the observation epochs (TT s). The prediction is interpolated with 6-point Hermite (positions and
    velocities; ~µm at 1-60 s steps), observation epochs outside it are dropped. Returns (t, d_rtn)."""
    from ops.interpolation import hermite

    tp = np.asarray(t_pred_tt_s, float)
    to = np.asarray(t_obs_tt_s, float)
    ok = (to >= tp[0]) & (to <= tp[-1])
    to = to[ok]
    if to.size == 0:
        return to, np.empty((0, 3))
    rp, vp = hermite(tp, np.asarray(r_pred_gcrf_m, float), np.asarray(v_pred_gcrf_mps, float), to)
    return to, to_rtn(np.asarray(r_obs_gcrf_m, float)[ok] - rp, rp, vp)


@dataclass
class VelocityJump:
    """An impulsive velocity change found in a residual series: epoch (TT s, midpoint of the interval
    holding it), Δv estimate (3,) [m/s] in the frame of the residuals, its norm, and the detection
    statistic (|Δv| over the robust noise of the series)."""

    t_tt_s: float
    dv_mps: np.ndarray
    dv_norm_mps: float
    snr: float
    noise_mps: float


def detect_velocity_jump(t_tt_s, res_m, min_dv_mps: float = 5e-4, k_sigma: float = 20.0, half_window: int = 8,
                         degree: int = 4):
    """The largest impulsive velocity change in position residuals (observed − fitted orbit).

    A burn Δv at t_b leaves a kink in the residuals: continuous position, derivative jumping by Δv.
    For every interval (t_k, t_k+1) the ``2·half_window`` residuals around it are fitted (least squares,
    per axis) with a polynomial of ``degree`` in t − t_m plus a kink term Δv·max(t − t_m, 0), t_m the
    interval's midpoint; the kink coefficient is the Δv estimate. The polynomial absorbs what is smooth
    over the window (±8 min at 60 s): a misfit of amplitude A at the orbital rate ω leaks
    ~A·ω·(ωT)⁴/4! into it (≈ 5e-5 m/s for A = 13 m), where plain second differences would leak A·ω²·Δt
    (≈ 1 mm/s). Accepted when |Δv| ≥ ``min_dv_mps`` and ≥ ``k_sigma`` × the robust σ (1.4826 · MAD) of
    the |Δv| series. Returns :class:`VelocityJump` or None."""
    t = np.asarray(t_tt_s, float)
    r = np.asarray(res_m, float)
    w = int(half_window)
    n = t.size
    if n < 2 * w + 2:
        return None
    est = np.zeros((n - 1, 3))
    tm_all = 0.5 * (t[:-1] + t[1:])
    dt = np.diff(t)
    uniform = np.allclose(dt, dt[0], rtol=1e-6, atol=1e-6)

    def kink_row(tt, tm):
        x = tt - tm
        scale = max(float(np.abs(x).max()), 1.0)
        A = np.column_stack([(x / scale) ** j for j in range(degree + 1)] + [np.maximum(x, 0.0)])
        return np.linalg.pinv(A)[-1]

    ks = np.arange(w - 1, n - w)                   # interval (k, k+1) with w samples each side
    if uniform:
        c = kink_row(t[:2 * w] - t[0], 0.5 * (t[w - 1] + t[w]) - t[0])
        for ax in range(3):
            est[ks, ax] = np.convolve(r[:, ax], c[::-1], mode="valid")[: ks.size]
    else:
        for k in ks:
            sl = slice(k - w + 1, k + w + 1)
            est[k] = kink_row(t[sl], tm_all[k]) @ r[sl]
    mag = np.linalg.norm(est[ks], axis=1)
    noise = 1.4826 * float(np.median(np.abs(mag - np.median(mag)))) + 1e-12
    j = int(np.argmax(mag))
    k = int(ks[j])
    if mag[j] < min_dv_mps or mag[j] < k_sigma * noise:
        return None
    return VelocityJump(float(tm_all[k]), est[k].copy(), float(mag[j]), float(mag[j] / noise), noise)
