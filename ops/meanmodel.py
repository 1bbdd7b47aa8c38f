"""The TMLA / Lee et al. analytical mean-element model: J2 secular rates + drag decay, and DLONG.

Mean nonsingular elements (a, e_x, e_y, i, Ω, λ = ω + M) evolve as (first-order J2, near-circular;
Lee et al. 1997, seed 001, eqs. 2, 3 and 14; Vallado eqs. 9-41..9-43):

    da/dt = −ρ(h, t) (C_d A / m) sqrt(μ a)                      (Lee eq. 14)
    de_x/dt = −ω̇ e_y,  de_y/dt = ω̇ e_x                          (J2 apsidal rotation)
    di/dt = 0,  dΩ/dt = Ω̇(a, e, i),  dλ/dt = Ṁ(a, e, i) + ω̇(a, e, i)

Ground-track shift per revolution (DLONG, TMLA seed 000 Table 5; Lee eq. 1):
S = P_n (ω_e − Ω̇), P_n the nodal period (Lee eq. 2, here 2π/(Ṁ + ω̇) which is Lee eq. 2 at e = 0),
Ω̇ Lee eq. 3. DLONG is positive: the ascending node moves *west* by DLONG each revolution. The relative
drift of Lee eq. 4 is δS = S − S_ideal. Units: SI, angles in radians unless the name says ``_deg``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ops.elements import (J2_EARTH, J4_EARTH, MU_EARTH_M3PS2, OMEGA_EARTH_RADPS, RE_EARTH_M, Nonsingular,
                          nodal_period_s, secular_rates)


def dlong_deg(a_m, i_rad, e=0.0, mu_m3ps2: float = MU_EARTH_M3PS2, j2: float = J2_EARTH,
              re_m: float = RE_EARTH_M, omega_earth_radps: float = OMEGA_EARTH_RADPS, theory: str = "first"):
    """DLONG [deg]: westward longitude shift between successive ascending nodes from *mean* a, i, e
    (Lee et al. eqs. 1-3; TMLA Table 5's DLONG). ``theory="brouwer"`` adds the J2² and J4 secular
    terms (:func:`ops.elements.brouwer_secular_rates`); i is relative to the true equator."""
    raan_dot, _, _ = secular_rates(a_m, e, i_rad, theory, mu_m3ps2, j2, re_m)
    P = nodal_period_s(a_m, e, i_rad, mu_m3ps2, j2, re_m, theory)
    return np.degrees(P * (omega_earth_radps - raan_dot))


def sma_for_dlong_m(dlong_target_deg, i_rad, e=0.0, mu_m3ps2: float = MU_EARTH_M3PS2,
                    j2: float = J2_EARTH, re_m: float = RE_EARTH_M,
                    omega_earth_radps: float = OMEGA_EARTH_RADPS, tol_m: float = 1e-6, theory: str = "first"):
    """Mean semi-major axis [m] giving a DLONG [deg] at mean inclination i, eccentricity e: the inverse
    of :func:`dlong_deg` by Newton iteration (DLONG is monotonic in a; dS/da ≈ 3S/(2a))."""
    S = np.asarray(dlong_target_deg, float)
    # Kepler + Earth rotation start: S = (2π/n)·ω_e
    period_s = np.radians(S) / omega_earth_radps
    a = (mu_m3ps2 * (period_s / (2 * np.pi)) ** 2) ** (1.0 / 3.0)
    for _ in range(50):
        f = dlong_deg(a, i_rad, e, mu_m3ps2, j2, re_m, omega_earth_radps, theory) - S
        h = 1.0
        df = (dlong_deg(a + h, i_rad, e, mu_m3ps2, j2, re_m, omega_earth_radps, theory)
              - dlong_deg(a - h, i_rad, e, mu_m3ps2, j2, re_m, omega_earth_radps, theory)) / (2 * h)
        step = f / df
        a = a - step
        if np.all(np.abs(step) < tol_m):
            return a
    raise ArithmeticError("sma_for_dlong_m did not converge")


def drag_decay_rate_mps(a_m, density_kgpm3, cd: float, area_m2: float, mass_kg: float,
                        mu_m3ps2: float = MU_EARTH_M3PS2):
    """Mean semi-major axis decay rate da/dt [m/s] = −ρ (C_d A/m) sqrt(μ a) (Lee et al. eq. 14)."""
    return -np.asarray(density_kgpm3, float) * (cd * area_m2 / mass_kg) * np.sqrt(mu_m3ps2 * np.asarray(a_m, float))


@dataclass
class MeanTrajectory:
    t_tt_s: np.ndarray
    elements: Nonsingular          # mean elements, u_rad = λ (mean argument of latitude)

    @property
    def altitude_m(self) -> np.ndarray:
        return self.elements.a_m - RE_EARTH_M


def propagate_mean(t0_tt_s: float, mean0: Nonsingular, t_out_tt_s, *, cd: float = 2.2, area_m2: float = 1.0,
                   mass_kg: float = 1000.0,
                   density_kgpm3: float | Callable[[np.ndarray, np.ndarray], np.ndarray] = 0.0,
                   mu_m3ps2: float = MU_EARTH_M3PS2, j2: float = J2_EARTH, re_m: float = RE_EARTH_M,
                   rtol: float = 1e-10, theory: str = "first", j4: float = J4_EARTH) -> MeanTrajectory:
    """Integrate the mean-element model from t0 to every t_out (TT s, increasing or decreasing).

    ``density_kgpm3`` is a constant [kg/m³] or a callable ``rho(h_m, t_tt_s)`` of the mean altitude
    above ``re_m`` and time (e.g. an ``ops.atmosphere`` model evaluated at the mean altitude, the
    TMLA/Lee simplification). ``theory``: "first" (J2, Lee eqs. 2-3) or "brouwer" (J2², J4 secular
    terms; ``j4`` only used there). Returns the mean elements at t_out.
    """
    from scipy.integrate import solve_ivp

    rho = density_kgpm3 if callable(density_kgpm3) else (lambda h, t, c=float(density_kgpm3): c)
    bc = cd * area_m2 / mass_kg
    x0 = np.asarray(mean0.as_array(), float).reshape(6)

    def f(t, x):
        a, ex, ey, i = x[0], x[1], x[2], x[3]
        e = np.hypot(ex, ey)
        Od, wd, Md = secular_rates(a, e, i, theory, mu_m3ps2, j2, re_m, j4)
        da = -float(rho(np.asarray(a - re_m), np.asarray(t))) * bc * np.sqrt(mu_m3ps2 * a)
        return [da, -wd * ey, wd * ex, 0.0, Od, Md + wd]

    t_out = np.atleast_1d(np.asarray(t_out_tt_s, float))
    span = (float(t0_tt_s), float(t_out[-1]) if t_out.size else float(t0_tt_s))
    if span[0] == span[1]:
        X = np.repeat(x0[None], t_out.size, axis=0)
    else:
        sol = solve_ivp(f, span, x0, method="DOP853", rtol=rtol, atol=[1e-6, 1e-12, 1e-12, 1e-14, 1e-12, 1e-10],
                        dense_output=True)
        if not sol.success:
            raise ArithmeticError(f"mean-element integration failed: {sol.message}")
        X = sol.sol(t_out).T
    X[:, 4] = np.mod(X[:, 4], 2 * np.pi)
    X[:, 5] = np.mod(X[:, 5], 2 * np.pi)
    return MeanTrajectory(t_out, Nonsingular.from_array(X))


def node_longitude_drift_deg(a_m, i_rad, e, dlong_ideal_deg):
    """Eastward drift of the ascending node relative to the fixed grid [deg/rev]: S_ideal − S
    (Lee eq. 4 with the sign turned to DESIGN.md's east-positive convention; a too-low orbit has a
    shorter period, a smaller westward shift S, and drifts east)."""
    return float(dlong_ideal_deg) - dlong_deg(a_m, i_rad, e)
