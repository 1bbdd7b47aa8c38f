"""Orbital elements: Cartesian ↔ Keplerian ↔ nonsingular, J2 secular rates, nodal period, mean elements.

All functions are vectorized over leading array dimensions; positions in metres, velocities in m/s,
angles in radians (``_rad``), ``mu_m3ps2`` is an argument (default WGS84/EGM GM). The frame is that of
the input state (GCRF in rgtops); for J2 quantities its z axis is taken as the Earth's pole (the
precession of the pole since J2000, ~0.3°, is ignored, as first-order theories and Orekit's
Eckstein-Hechler propagator do).

Element sets (Vallado, *Fundamentals of Astrodynamics*, 4th ed., algorithms 9 and 10):
- Keplerian: a, e, i, Ω (raan), ω (argp), ν (true anomaly), M (mean anomaly).
- Nonsingular (near-circular; Eckstein & Hechler 1970, the ``CircularOrbit`` of Orekit):
  a, e_x = e cos ω, e_y = e sin ω, i, Ω, u = ω + ν (true argument of latitude) and λ = ω + M (mean
  argument of latitude).

Mean elements: the J2 first-order mean (short-period-free) elements, computed here by *averaging* the
osculating nonsingular elements over one draconic period of an accurately integrated J2 orbit centred
on the epoch (the defining property of first-order Eckstein-Hechler/Brouwer mean elements: the
short-period terms in u have zero mean). Compared with Orekit's Eckstein-Hechler mean elements in
tests/test_elements.py. The inverse (mean → osculating) is a fixed-point iteration on the forward map.
J2 secular rates: Vallado eqs. 9-41 (Ω̇), 9-42 (ω̇), 9-43 (Ṁ); nodal period P_n = 2π / (Ṁ + ω̇), which
for e → 0 is Lee et al. (seed 001) eq. 2; Brouwer's (1959) second-order J2 + first-order J4 secular rates
as an option (``theory="brouwer"``). For quantities tied to the Earth's rotation use
:func:`osculating_to_mean_true_equator` (elements about the CIP, not the GCRF pole).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MU_EARTH_M3PS2 = 3.986004418e14      # WGS84 / EGM2008 GM
RE_EARTH_M = 6378137.0               # EGM2008 reference radius
J2_EARTH = 1.0826266835531513e-3     # EGM2008 tide-free: -sqrt(5)·C̄20, C̄20 = -4.84165143790815e-4
OMEGA_EARTH_RADPS = 7.292115146706979e-5   # mean sidereal rotation rate (IERS)

TWO_PI = 2.0 * np.pi


def _wrap_2pi(x):
    return np.mod(x, TWO_PI)


# --------------------------------------------------------------------------------------------- Kepler
def solve_kepler(M_rad, e, tol: float = 1e-15, max_iter: int = 50):
    """Eccentric anomaly E from mean anomaly M: M = E − e sin E (Newton; e < 1)."""
    M = np.asarray(M_rad, float)
    e = np.asarray(e, float)
    E = np.where(e < 0.8, M + e * np.sin(M), np.pi + 0 * M)
    for _ in range(max_iter):
        d = (E - e * np.sin(E) - M) / (1.0 - e * np.cos(E))
        E = E - d
        if np.all(np.abs(d) < tol):
            break
    return E


def true_from_eccentric(E_rad, e):
    return 2.0 * np.arctan2(np.sqrt(1 + e) * np.sin(E_rad / 2), np.sqrt(1 - e) * np.cos(E_rad / 2))


def eccentric_from_true(nu_rad, e):
    return 2.0 * np.arctan2(np.sqrt(1 - e) * np.sin(nu_rad / 2), np.sqrt(1 + e) * np.cos(nu_rad / 2))


def mean_from_true(nu_rad, e):
    E = eccentric_from_true(nu_rad, e)
    return E - e * np.sin(E)


def true_from_mean(M_rad, e):
    return true_from_eccentric(solve_kepler(M_rad, e), e)


@dataclass
class Keplerian:
    a_m: np.ndarray
    e: np.ndarray
    i_rad: np.ndarray
    raan_rad: np.ndarray
    argp_rad: np.ndarray
    nu_rad: np.ndarray       # true anomaly

    @property
    def M_rad(self):
        return _wrap_2pi(mean_from_true(self.nu_rad, self.e))


@dataclass
class Nonsingular:
    """a, e_x = e cos ω, e_y = e sin ω, i, Ω, u = ω + ν (true argument of latitude)."""
    a_m: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    i_rad: np.ndarray
    raan_rad: np.ndarray
    u_rad: np.ndarray

    @property
    def e(self):
        return np.hypot(self.ex, self.ey)

    @property
    def argp_rad(self):
        return _wrap_2pi(np.arctan2(self.ey, self.ex))

    @property
    def lambda_rad(self):
        """Mean argument of latitude λ = ω + M."""
        return _wrap_2pi(u_true_to_mean(self.u_rad, self.ex, self.ey))

    def as_array(self) -> np.ndarray:
        return np.stack([self.a_m, self.ex, self.ey, self.i_rad, self.raan_rad, self.u_rad], axis=-1)

    @classmethod
    def from_array(cls, x) -> "Nonsingular":
        x = np.asarray(x, float)
        return cls(*(x[..., k] for k in range(6)))


def u_true_to_mean(u_rad, ex, ey):
    """True argument of latitude u = ω + ν → mean λ = ω + M (no singularity at e = 0)."""
    e = np.hypot(ex, ey)
    w = np.arctan2(ey, ex)
    return w + mean_from_true(u_rad - w, e)


def u_mean_to_true(lambda_rad, ex, ey):
    """Mean argument of latitude λ = ω + M → true u = ω + ν."""
    e = np.hypot(ex, ey)
    w = np.arctan2(ey, ex)
    return w + true_from_mean(lambda_rad - w, e)


def cartesian_to_keplerian(r_m, v_mps, mu_m3ps2: float = MU_EARTH_M3PS2) -> Keplerian:
    """State (…, 3) → classical elements (Vallado algorithm 9). Singular ω, ν for e = 0 or i = 0:
    use :func:`cartesian_to_nonsingular` for near-circular orbits."""
    r = np.asarray(r_m, float)
    v = np.asarray(v_mps, float)
    rn = np.linalg.norm(r, axis=-1)
    v2 = np.sum(v * v, axis=-1)
    h = np.cross(r, v)
    hn = np.linalg.norm(h, axis=-1)
    a = 1.0 / (2.0 / rn - v2 / mu_m3ps2)
    evec = np.cross(v, h) / mu_m3ps2 - r / rn[..., None]
    e = np.linalg.norm(evec, axis=-1)
    i = np.arccos(np.clip(h[..., 2] / hn, -1, 1))
    nvec = np.stack([-h[..., 1], h[..., 0], np.zeros_like(hn)], axis=-1)
    raan = _wrap_2pi(np.arctan2(nvec[..., 1], nvec[..., 0]))
    # argument of perigee and true anomaly in the orbit plane, via the node line and its normal
    p_hat = np.stack([np.cos(raan), np.sin(raan), np.zeros_like(raan)], axis=-1)
    w_hat = h / hn[..., None]
    q_hat = np.cross(w_hat, p_hat)
    argp = _wrap_2pi(np.arctan2(np.sum(evec * q_hat, -1), np.sum(evec * p_hat, -1)))
    u = np.arctan2(np.sum(r * q_hat, -1), np.sum(r * p_hat, -1))
    nu = _wrap_2pi(u - argp)
    return Keplerian(a, e, i, raan, argp, nu)


def keplerian_to_cartesian(a_m, e, i_rad, raan_rad, argp_rad, nu_rad,
                           mu_m3ps2: float = MU_EARTH_M3PS2) -> tuple[np.ndarray, np.ndarray]:
    """Classical elements (true anomaly) → (r (…, 3) m, v (…, 3) m/s) (Vallado algorithm 10)."""
    a, e, i, O, w, nu = (np.asarray(x, float) for x in (a_m, e, i_rad, raan_rad, argp_rad, nu_rad))
    p = a * (1 - e * e)
    rn = p / (1 + e * np.cos(nu))
    u = w + nu
    cO, sO, ci, si, cu, su = np.cos(O), np.sin(O), np.cos(i), np.sin(i), np.cos(u), np.sin(u)
    P = np.stack([cO * cu - sO * su * ci, sO * cu + cO * su * ci, su * si], axis=-1)    # radial
    Q = np.stack([-cO * su - sO * cu * ci, -sO * su + cO * cu * ci, cu * si], axis=-1)  # along
    sq = np.sqrt(mu_m3ps2 / p)
    vr = sq * e * np.sin(nu)
    vt = sq * (1 + e * np.cos(nu))
    r = rn[..., None] * P
    v = vr[..., None] * P + vt[..., None] * Q
    return r, v


def cartesian_to_nonsingular(r_m, v_mps, mu_m3ps2: float = MU_EARTH_M3PS2) -> Nonsingular:
    """State → nonsingular elements (a, e_x, e_y, i, Ω, u); regular at e = 0 (i must not be 0 or π)."""
    r = np.asarray(r_m, float)
    v = np.asarray(v_mps, float)
    rn = np.linalg.norm(r, axis=-1)
    v2 = np.sum(v * v, axis=-1)
    h = np.cross(r, v)
    hn = np.linalg.norm(h, axis=-1)
    a = 1.0 / (2.0 / rn - v2 / mu_m3ps2)
    i = np.arccos(np.clip(h[..., 2] / hn, -1, 1))
    raan = _wrap_2pi(np.arctan2(h[..., 0], -h[..., 1]))
    p_hat = np.stack([np.cos(raan), np.sin(raan), np.zeros_like(raan)], axis=-1)
    q_hat = np.cross(h / hn[..., None], p_hat)
    evec = np.cross(v, h) / mu_m3ps2 - r / rn[..., None]
    ex = np.sum(evec * p_hat, -1)
    ey = np.sum(evec * q_hat, -1)
    u = _wrap_2pi(np.arctan2(np.sum(r * q_hat, -1), np.sum(r * p_hat, -1)))
    return Nonsingular(a, ex, ey, i, raan, u)


def nonsingular_to_cartesian(el: Nonsingular, mu_m3ps2: float = MU_EARTH_M3PS2):
    """Nonsingular elements (true u) → (r m, v m/s)."""
    w = np.arctan2(el.ey, el.ex)
    return keplerian_to_cartesian(el.a_m, el.e, el.i_rad, el.raan_rad, w, el.u_rad - w, mu_m3ps2)


# ------------------------------------------------------------------------------------- J2 secular
def j2_secular_rates(a_m, e, i_rad, mu_m3ps2: float = MU_EARTH_M3PS2, j2: float = J2_EARTH,
                     re_m: float = RE_EARTH_M):
    """First-order J2 secular rates of mean elements, rad/s: (Ω̇, ω̇, Ṁ) with Ṁ including n.

    Vallado eqs. 9-41..9-43; Lee et al. (seed 001) eq. 3 is Ω̇.
    """
    a, e, i = (np.asarray(x, float) for x in (a_m, e, i_rad))
    n = np.sqrt(mu_m3ps2 / a ** 3)
    p = a * (1 - e * e)
    k = 1.5 * j2 * (re_m / p) ** 2 * n
    ci2 = np.cos(i) ** 2
    raan_dot = -k * np.cos(i)
    argp_dot = 0.5 * k * (5 * ci2 - 1)
    M_dot = n + 0.5 * k * np.sqrt(1 - e * e) * (3 * ci2 - 1)
    return raan_dot, argp_dot, M_dot


J4_EARTH = -1.6196215913670001e-06   # EGM2008: -3·C̄40, C̄40 = 5.39873863789e-07


def brouwer_secular_rates(a_m, e, i_rad, mu_m3ps2: float = MU_EARTH_M3PS2, j2: float = J2_EARTH,
                          j4: float = 0.0, re_m: float = RE_EARTH_M):
    """Secular rates (Ω̇, ω̇, Ṁ) [rad/s] to second order in J2 and first order in J4 (Brouwer 1959,
    AJ 64, eqs. for dl''/dt, dg''/dt, dh''/dt; γ2 = J2/2 (Re/a)², γ4 = −3/8 J4 (Re/a)⁴,
    γ' = γ/η⁴, γ4' = γ4/η⁸, η = sqrt(1 − e²), θ = cos i). Reduces to :func:`j2_secular_rates` at first
    order; measured against Orekit's numerical J2 propagation in tests/test_meanmodel.py."""
    a, e, i = (np.asarray(x, float) for x in (a_m, e, i_rad))
    n = np.sqrt(mu_m3ps2 / a ** 3)
    eta = np.sqrt(1 - e * e)
    th = np.cos(i)
    th2, th4 = th ** 2, th ** 4
    g2p = j2 / 2 * (re_m / a) ** 2 / eta ** 4
    g4p = -3.0 / 8.0 * j4 * (re_m / a) ** 4 / eta ** 8
    e2 = eta * eta
    l_dot = 1 + 1.5 * g2p * eta * (3 * th2 - 1) \
        + 3 / 32 * g2p ** 2 * eta * (-15 + 16 * eta + 25 * e2 + (30 - 96 * eta - 90 * e2) * th2
                                     + (105 + 144 * eta + 25 * e2) * th4) \
        + 15 / 16 * g4p * eta * e * e * (3 - 30 * th2 + 35 * th4)
    g_dot = 1.5 * g2p * (5 * th2 - 1) \
        + 3 / 32 * g2p ** 2 * (-35 + 24 * eta + 25 * e2 + (90 - 192 * eta - 126 * e2) * th2
                               + (385 + 360 * eta + 45 * e2) * th4) \
        + 5 / 16 * g4p * (21 - 9 * e2 + (-270 + 126 * e2) * th2 + (385 - 189 * e2) * th4)
    h_dot = -3 * g2p * th + 3 / 8 * g2p ** 2 * ((-5 + 12 * eta + 9 * e2) * th + (-35 - 36 * eta - 5 * e2) * th ** 3) \
        + 5 / 4 * g4p * (5 - 3 * e2) * th * (3 - 7 * th2)
    return h_dot * n, g_dot * n, l_dot * n


def secular_rates(a_m, e, i_rad, theory: str = "first", mu_m3ps2: float = MU_EARTH_M3PS2,
                  j2: float = J2_EARTH, re_m: float = RE_EARTH_M, j4: float = J4_EARTH):
    """(Ω̇, ω̇, Ṁ): ``theory`` "first" (J2 first order, Lee et al. eqs. 2-3) or "brouwer" (J2², J4)."""
    if theory == "first":
        return j2_secular_rates(a_m, e, i_rad, mu_m3ps2, j2, re_m)
    if theory == "brouwer":
        return brouwer_secular_rates(a_m, e, i_rad, mu_m3ps2, j2, j4, re_m)
    raise ValueError(f"theory {theory!r}: expected 'first' or 'brouwer'")


def nodal_period_s(a_m, e, i_rad, mu_m3ps2: float = MU_EARTH_M3PS2, j2: float = J2_EARTH,
                   re_m: float = RE_EARTH_M, theory: str = "first"):
    """Nodal (draconic) period from mean elements: 2π / (Ṁ + ω̇) (Lee et al. eq. 2 when e = 0 and
    theory = "first")."""
    _, wd, Md = secular_rates(a_m, e, i_rad, theory, mu_m3ps2, j2, re_m)
    return TWO_PI / (Md + wd)


def sun_synchronous_inclination_rad(a_m, e=0.0, mu_m3ps2: float = MU_EARTH_M3PS2, j2: float = J2_EARTH,
                                    re_m: float = RE_EARTH_M):
    """Inclination with Ω̇ = 2π per tropical year (Vallado eq. 11-16)."""
    rate = TWO_PI / (365.2421897 * 86400.0)
    a = np.asarray(a_m, float)
    n = np.sqrt(mu_m3ps2 / a ** 3)
    p = a * (1 - e * e)
    return np.arccos(-rate / (1.5 * j2 * (re_m / p) ** 2 * n))


# ---------------------------------------------------------------------------------- mean elements
def _j2_rhs(mu, j2, re):
    def f(_t, y):
        Y = y.reshape(-1, 6)
        r = Y[:, :3]
        rn2 = np.sum(r * r, axis=1)
        rn = np.sqrt(rn2)
        z2 = (r[:, 2] ** 2) / rn2
        k = 1.5 * j2 * mu * re * re / rn2 ** 2 / rn
        acc = -mu * r / (rn ** 3)[:, None]
        acc[:, 0] += -k * r[:, 0] * (1 - 5 * z2)
        acc[:, 1] += -k * r[:, 1] * (1 - 5 * z2)
        acc[:, 2] += -k * r[:, 2] * (3 - 5 * z2)
        return np.concatenate([Y[:, 3:], acc], axis=1).ravel()
    return f


def _average_nonsingular(r_m, v_mps, mu, j2, re, n_samples: int = 256) -> np.ndarray:
    """Average of the osculating nonsingular elements over one draconic period centred on the epoch,
    in a J2-only field. Returns (N, 6) [a, ex, ey, i, Ω, u] with u the *true* argument of latitude."""
    from scipy.integrate import solve_ivp

    r = np.atleast_2d(np.asarray(r_m, float))
    v = np.atleast_2d(np.asarray(v_mps, float))
    osc = cartesian_to_nonsingular(r, v, mu)
    T = nodal_period_s(osc.a_m, osc.e, osc.i_rad, mu, j2, re)
    result = None
    for _ in range(2):                       # refine the period with the mean a, e, i
        # integrate every state in its own scaled time: τ in [−1/2, 1/2] periods
        tau = (np.arange(n_samples) + 0.5) / n_samples - 0.5          # midpoint rule = exact for periodic
        rhs = _j2_rhs(mu, j2, re)
        y0 = np.concatenate([r, v], axis=1)
        Ts = T[:, None]

        def g(s, y, Ts=Ts):
            # d/ds with t = s·T (per state); s dimensionless
            return (rhs(0.0, y).reshape(-1, 6) * Ts).ravel()

        fwd = solve_ivp(g, (0.0, 0.5), y0.ravel(), method="DOP853", rtol=1e-12, atol=1e-9,
                        t_eval=tau[tau > 0], dense_output=False)
        bwd = solve_ivp(g, (0.0, -0.5), y0.ravel(), method="DOP853", rtol=1e-12, atol=1e-9,
                        t_eval=tau[tau < 0][::-1], dense_output=False)
        Y = np.concatenate([bwd.y[:, ::-1], fwd.y], axis=1).reshape(-1, 6, n_samples)  # (N, 6, S)
        rs = np.moveaxis(Y[:, :3, :], 1, 2)
        vs = np.moveaxis(Y[:, 3:, :], 1, 2)
        el = cartesian_to_nonsingular(rs, vs, mu)
        # unwrap angles around the epoch value so the average is continuous
        O = osc.raan_rad[:, None] + np.angle(np.exp(1j * (el.raan_rad - osc.raan_rad[:, None])))
        uu = np.unwrap(el.u_rad, axis=1)
        # shift so the unwrapped u is continuous through the centre: its τ ≈ 0 branch near osc.u
        mid = n_samples // 2
        uu = uu - (np.round((uu[:, mid] - osc.u_rad) / TWO_PI) * TWO_PI)[:, None]
        result = np.stack([el.a_m.mean(1), el.ex.mean(1), el.ey.mean(1), el.i_rad.mean(1),
                           O.mean(1), uu.mean(1)], axis=1)
        T = nodal_period_s(result[:, 0], np.hypot(result[:, 1], result[:, 2]), result[:, 3], mu, j2, re)
    result[:, 4] = _wrap_2pi(result[:, 4])
    result[:, 5] = _wrap_2pi(result[:, 5])
    return result


def osculating_to_mean(r_m, v_mps, mu_m3ps2: float = MU_EARTH_M3PS2, j2: float = J2_EARTH,
                       re_m: float = RE_EARTH_M) -> Nonsingular:
    """J2 first-order mean nonsingular elements of osculating states (N, 3), (N, 3).

    The returned ``u_rad`` is the mean of the osculating *true* argument of latitude over the period,
    i.e. the mean argument of latitude λ (for the mean orbit the difference true/mean is O(e) periodic,
    which the average removes): compare it with Eckstein-Hechler's mean α_M.
    """
    return Nonsingular.from_array(_average_nonsingular(r_m, v_mps, mu_m3ps2, j2, re_m))


def osculating_to_mean_true_equator(t_tt_s, r_gcrf_m, v_gcrf_mps, mu_m3ps2: float = MU_EARTH_M3PS2,
                                    j2: float = J2_EARTH, re_m: float = RE_EARTH_M) -> Nonsingular:
    """J2 mean elements about the *true* equator: the GCRF states are first rotated into CIRS
    (``ops.frames.earth_orientation(t).rc2i``: z = the CIP, the axis the Earth spins and J2 acts about;
    Ω counted from the CIO). Use these for anything tied to the Earth's rotation (DLONG, ground-track
    drift, the inclination of a Sun-synchronous orbit): in GCRF the pole is off by the precession since
    J2000 (0.1° in 2018), which biased Sentinel-3A's DLONG-paired mean SMA by ~160 m
    (tests/test_meanmodel.py). The small rotation rate of Q is neglected in the velocity (< 1e-9 m/s)."""
    from ops import frames

    t = np.atleast_1d(np.asarray(t_tt_s, float))
    Q = frames.earth_orientation(t).rc2i
    r = np.einsum("nij,nj->ni", Q, np.atleast_2d(r_gcrf_m))
    v = np.einsum("nij,nj->ni", Q, np.atleast_2d(v_gcrf_mps))
    return osculating_to_mean(r, v, mu_m3ps2, j2, re_m)


def mean_to_osculating(mean: Nonsingular, mu_m3ps2: float = MU_EARTH_M3PS2, j2: float = J2_EARTH,
                       re_m: float = RE_EARTH_M, tol_m: float = 1e-4, max_iter: int = 10):
    """Osculating state (r m, v m/s) whose J2 mean elements are ``mean`` (u = mean argument of
    latitude λ). Fixed-point iteration on :func:`osculating_to_mean`; converges to ``tol_m`` in a
    (and the equivalent in the angles) in 3-5 iterations for LEO."""
    target = np.atleast_2d(mean.as_array())
    x = target.copy()
    # start: treat λ as the true u of a circular-ish orbit
    for _ in range(max_iter):
        el = Nonsingular.from_array(x)
        el.u_rad = u_mean_to_true(el.u_rad, el.ex, el.ey)
        r, v = nonsingular_to_cartesian(el, mu_m3ps2)
        m = _average_nonsingular(r, v, mu_m3ps2, j2, re_m)
        d = target - m
        d[:, 4:] = np.angle(np.exp(1j * d[:, 4:]))
        x = x + d
        scale = np.array([1.0, target[0, 0], target[0, 0], target[0, 0], target[0, 0], target[0, 0]])
        if np.max(np.abs(d) * scale) < tol_m:
            break
    el = Nonsingular.from_array(x)
    el.u_rad = u_mean_to_true(el.u_rad, el.ex, el.ey)
    return nonsingular_to_cartesian(el, mu_m3ps2)
