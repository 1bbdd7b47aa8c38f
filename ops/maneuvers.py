"""Ground-track acquisition and maintenance maneuver planning (Lee, Eun & Webb 1997; TMLA Hohmann pair).

Pure computation on floats / numpy arrays, SI units (m, s, kg, N, rad unless a name says ``_deg``),
no I/O. Equation numbers are those of Lee et al. 1997 (seed 001) unless stated otherwise.

Sign conventions
----------------
- Lee's shift per revolution ``S`` (eq. 1) and its drift ``δS`` (eq. 4) are **westward positive**
  (rad/rev). The project's ground-track offset ``d`` is **east positive**, metres at the equator, so
  the offset changes by ``-R_e·δS`` per revolution (eq. 35 with the project's sign).
- Eccentricity vector ``(e_x, e_y) = e (cos ω, sin ω)`` (eq. 16); burns are placed by their argument of
  latitude ``u = ω + f``; ΔV components are RTN (radial, transverse, normal) in m/s.

Model summary
-------------
- Drift: eqs. 1-4; linearized drift change vs ``R = Δa/a`` (eqs. 5-13) with the second-order
  coefficients of the binomial series (the printed 3/2 in eq. 10 and 9/2 in eq. 11 are twice the series
  values; the printed ``C2C3`` of eq. 12 is read as ``A2C3``). The quadratic is solved in the
  cancellation-free form of eq. 13.
- Decay: eq. 14 (density) or a least-squares fit of the osculating SMA of an ephemeris with the
  once- to four-times-per-revolution terms removed (:func:`decay_rate_from_ephemeris`).
- Maintenance (section 4.2): with a constant decay the offset is a parabola in the revolution count,
  ``d(N) = d_e - v N + κ N²/2``; starting at the east restart point ``d_e`` it turns at the west turn
  point ``d_w`` when ``v = sqrt(2 κ (d_e - d_w))`` and returns to ``d_e`` after ``2 v / κ`` revs.
  The bias above the ideal SMA that gives the initial drift ``v`` comes from eq. 13, the Δa that
  restarts the cycle is the SMA lost in one cycle and the transverse ΔV is eq. 25.
- Burn location: at an apsis (eqs. 26-28, 30 with f = 0 or 180°) or the TMLA Hohmann pair (seed 000:
  first half at the ascending node, second half half an orbit later), both leave a frozen
  eccentricity vector in place.
- Acquisition (section 4.1): the Δa of N burns spaced by a fixed number of revolutions, chosen as the
  smallest non-negative set that ends on the target SMA and the target offset (two linear constraints
  of the drift model, refined on the non-linear eqs. 1-4 and 15); each burn's argument of latitude
  from eq. 30, both solutions of eq. 31, limited by eq. 32.
- Sizing: eq. 33 (rocket equation, g0 = 9.80665 m/s²), eq. 34 (duration with the mean mass), plus the
  exact constant-thrust duration ``Δm g0 Isp / T`` and the burn arc, for the finite-burn view.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, asdict

import numpy as np

from ops.frames import OMEGA_EARTH_RAD_S
from ops.geodesy import WGS84_A_M, WGS84_GM_M3PS2

G0_MPS2 = 9.80665                  # standard gravity (eq. 33)
MU_M3PS2 = WGS84_GM_M3PS2
RE_M = WGS84_A_M
J2 = 1.08262668e-3                 # EGM2008 C20 unnormalized (-C20·sqrt(5) = 1.0826267e-3)
OMEGA_E_RADPS = OMEGA_EARTH_RAD_S


@dataclass(frozen=True)
class EarthModel:
    """Constants of the analytic drift model (SI)."""
    mu_m3ps2: float = MU_M3PS2
    re_m: float = RE_M
    j2: float = J2
    omega_e_radps: float = OMEGA_E_RADPS


EARTH = EarthModel()


# ------------------------------------------------------------------------------------------------
# Drift model, eqs. 1-4
def nodal_period_s(sma_m, inc_rad, earth: EarthModel = EARTH):
    """Nodal period P_n (s), Lee eq. 2, from the mean SMA (m) and inclination (rad)."""
    a = np.asarray(sma_m, dtype=float)
    return (2.0 * np.pi * np.sqrt(a ** 3 / earth.mu_m3ps2)
            * (1.0 - 1.5 * earth.j2 * (earth.re_m / a) ** 2 * (4.0 * np.cos(inc_rad) ** 2 - 1.0)))


def nodal_rate_radps(sma_m, ecc, inc_rad, earth: EarthModel = EARTH):
    """Secular J2 node rate dΩ/dt (rad/s), Lee eq. 3."""
    a = np.asarray(sma_m, dtype=float)
    return (-1.5 * earth.j2 * np.sqrt(earth.mu_m3ps2 / a ** 3) * (earth.re_m / a) ** 2 * np.cos(inc_rad)
            / (1.0 - np.asarray(ecc, dtype=float) ** 2) ** 2)


def track_shift_rad_per_rev(sma_m, ecc, inc_rad, earth: EarthModel = EARTH):
    """Ground-track shift per revolution S = P_n (ω_e - dΩ/dt) (rad/rev, westward positive), Lee eq. 1."""
    return nodal_period_s(sma_m, inc_rad, earth) * (earth.omega_e_radps - nodal_rate_radps(sma_m, ecc, inc_rad, earth))


def drift_rate_rad_per_rev(sma_m, ecc, inc_rad, ideal_sma_m, ideal_ecc, ideal_inc_rad, earth: EarthModel = EARTH):
    """Drift δS = S - S_ideal (rad/rev, westward positive), Lee eq. 4."""
    return (track_shift_rad_per_rev(sma_m, ecc, inc_rad, earth)
            - track_shift_rad_per_rev(ideal_sma_m, ideal_ecc, ideal_inc_rad, earth))


def offset_rate_m_per_rev(sma_m, ecc, inc_rad, ideal_sma_m, ideal_ecc, ideal_inc_rad, earth: EarthModel = EARTH):
    """East-positive offset change per revolution at the equator (m/rev): ``-R_e δS`` (eqs. 4, 35)."""
    return -earth.re_m * drift_rate_rad_per_rev(sma_m, ecc, inc_rad, ideal_sma_m, ideal_ecc, ideal_inc_rad, earth)


# ------------------------------------------------------------------------------------------------
# Linearization, eqs. 5-13
@dataclass(frozen=True)
class DriftLinearization:
    """Coefficients of Lee eqs. 7-12 about an orbit of SMA ``sma0_m`` (SI: s, rad/s, rad/rev)."""
    sma0_m: float
    A1: float   # ω_e - dΩ/dt_0 (rad/s), eq. 7
    A2: float   # P_n0 (s), eq. 7
    B1: float   # 2π/sqrt(μ), eq. 8
    B2: float   # 3π J2 Re² (4cos²i - 1)/sqrt(μ), eq. 8
    B3: float   # -3/2 J2 Re² cos i sqrt(μ)/(1-e²)², eq. 9
    C1: float   # 3 B1 a^1.5 + B2 a^-0.5 (s), eq. 10
    C2: float   # second-order term of eq. 10 (s)
    C3: float   # -7/2 B3 a^-3.5 (rad/s), eq. 11
    D1: float   # R² coefficient of eq. 12 (rad/rev)
    D2: float   # R coefficient of eq. 12 (rad/rev)

    def delta_drift_rad_per_rev(self, R):
        """ΔδS(R) = D1 R² + D2 R (rad/rev), eq. 12."""
        R = np.asarray(R, dtype=float)
        return self.D1 * R ** 2 + self.D2 * R

    def solve_R(self, delta_drift_rad_per_rev):
        """R = Δa/a0 for a wanted change of drift ΔδS (rad/rev, westward positive), eq. 13.

        The root of small |R| (the physical one), in the form 2c/(D2 + sign(D2) sqrt(D2² + 4 D1 c)),
        which equals eq. 13's (-D2 + sqrt(D2² + 4 D1 ΔδS))/(2 D1) without its cancellation."""
        c = np.asarray(delta_drift_rad_per_rev, dtype=float)
        disc = self.D2 ** 2 + 4.0 * self.D1 * c
        if np.any(disc < 0):
            raise ValueError("eq. 13: no real solution for this drift change (discriminant < 0)")
        return 2.0 * c / (self.D2 + math.copysign(1.0, self.D2) * np.sqrt(disc))

    def delta_sma_m(self, delta_drift_rad_per_rev):
        """Δa (m) for a wanted change of drift (rad/rev), eq. 13 times a0."""
        return self.solve_R(delta_drift_rad_per_rev) * self.sma0_m

    @property
    def dS_da_rad_per_rev_per_m(self) -> float:
        """Slope of the drift with SMA at the linearization point, D2/a0 ((rad/rev)/m)."""
        return self.D2 / self.sma0_m


def linearize_drift(sma0_m: float, ecc: float, inc_rad: float, earth: EarthModel = EARTH) -> DriftLinearization:
    """Lee eqs. 5-12 about (a0, e, i). ΔP = ½(C1 R + C2 R²) and ΔΩ̇ = C3 (R - (9/4) R²), second order.

    C2 = (3/4)(B1 a^1.5 - B2 a^-0.5) and the 9/4 are the binomial-series values of the expansions the
    paper describes (its printed 3/2 and 9/2 are twice these); D2 = ½A1C1 - A2C3 (printed ``C2C3``)."""
    mu, re, j2 = earth.mu_m3ps2, earth.re_m, earth.j2
    a = float(sma0_m)
    ci = math.cos(inc_rad)
    B1 = 2.0 * math.pi / math.sqrt(mu)
    B2 = 3.0 * math.pi / math.sqrt(mu) * j2 * re ** 2 * (4.0 * ci ** 2 - 1.0)
    B3 = -1.5 * j2 * re ** 2 * ci * math.sqrt(mu) / (1.0 - ecc ** 2) ** 2
    A2 = float(nodal_period_s(a, inc_rad, earth))
    A1 = earth.omega_e_radps - B3 * a ** -3.5
    C1 = 3.0 * B1 * a ** 1.5 + B2 * a ** -0.5
    C2 = 0.75 * (B1 * a ** 1.5 - B2 * a ** -0.5)
    C3 = -3.5 * B3 * a ** -3.5
    # ΔδS = A1 ΔP - A2 ΔΩ̇ = ½A1(C1 R + C2 R²) - A2 C3 (R - 9/4 R²)
    D1 = 0.5 * A1 * C2 + 2.25 * A2 * C3
    D2 = 0.5 * A1 * C1 - A2 * C3
    return DriftLinearization(a, A1, A2, B1, B2, B3, C1, C2, C3, D1, D2)


def ideal_sma_for_shift(shift_rad_per_rev: float, ecc: float, inc_rad: float, guess_m: float = 7.0e6,
                        earth: EarthModel = EARTH) -> float:
    """The mean SMA whose eq. 1 shift equals ``shift_rad_per_rev`` (e.g. 2π·days/revs of a repeat
    orbit), by Newton iteration on eqs. 1-3 with the eq. 12 slope."""
    a = float(guess_m)
    for _ in range(50):
        f = float(track_shift_rad_per_rev(a, ecc, inc_rad, earth)) - shift_rad_per_rev
        da = -f / linearize_drift(a, ecc, inc_rad, earth).dS_da_rad_per_rev_per_m
        a += da
        if abs(da) < 1e-6:
            return a
    raise ValueError("ideal_sma_for_shift: no convergence")


# ------------------------------------------------------------------------------------------------
# Decay, eqs. 14-15
def decay_rate_mps(sma_m, area_m2: float, mass_kg: float, cd: float, density_kgpm3, earth: EarthModel = EARTH):
    """Mean SMA decay rate da/dt = -(A/m) Cd ρ sqrt(μ a) (m/s, negative), Lee eq. 14."""
    return -(area_m2 / mass_kg) * cd * np.asarray(density_kgpm3, dtype=float) * np.sqrt(earth.mu_m3ps2 * np.asarray(sma_m, dtype=float))


@dataclass(frozen=True)
class DecayFit:
    decay_mps: float          # mean SMA rate (m/s)
    sma_mean_m: float         # fitted mean SMA at t_ref_tt_s (m)
    t_ref_tt_s: float
    rms_m: float              # residual RMS of the osculating SMA after the fit (m)
    n_points: int

    @property
    def decay_m_per_day(self) -> float:
        return self.decay_mps * 86400.0


def orbit_mean_density_kgpm3(t0_tt_s: float, sma_m: float, inc_rad: float, raan_rad: float, model: str,
                             f107_sfu: float = 150.0, f107a_sfu: float = 150.0, ap: float = 15.0,
                             hp_n: float = 6.0, n_points: int = 72) -> float:
    """Mean density (kg/m³) over one circular revolution (GCRF, node ``raan_rad`` at ``t0_tt_s``) for the
    ρ of eq. 14: ``harris_priester`` (``hp_n``) or ``nrlmsise00`` (F10.7 of the previous day, its 81-day
    mean, daily Ap) from ``ops.atmosphere``; positions to ITRF with ``ops.frames``."""
    from ops import atmosphere, frames, sun

    per = float(nodal_period_s(sma_m, inc_rad))
    t = t0_tt_s + np.arange(n_points) * per / n_points
    u = 2 * np.pi * np.arange(n_points) / n_points
    om, ci, si = raan_rad, math.cos(inc_rad), math.sin(inc_rad)
    r = sma_m * np.stack([math.cos(om) * np.cos(u) - math.sin(om) * np.sin(u) * ci,
                          math.sin(om) * np.cos(u) + math.cos(om) * np.sin(u) * ci, np.sin(u) * si], axis=1)
    vd = np.stack([-math.cos(om) * np.sin(u) - math.sin(om) * np.cos(u) * ci,
                   -math.sin(om) * np.sin(u) + math.cos(om) * np.cos(u) * ci, np.cos(u) * si], axis=1)
    ri, _ = frames.transform_state(t, r, vd * math.sqrt(MU_M3PS2 / sma_m), "GCRF", "ITRF")
    if model == "harris_priester":
        s_g = sun.sun_position_gcrf(t)
        s_i, _ = frames.transform_state(t, s_g, np.zeros_like(s_g), "GCRF", "ITRF")
        rho = atmosphere.harris_priester_density(ri, s_i, hp_n)
    elif model == "nrlmsise00":
        rho = atmosphere.nrlmsise00_density(t, ri, f107_sfu, f107a_sfu, ap)
    else:
        raise ValueError(f"orbit_mean_density_kgpm3: model {model!r} (harris_priester | nrlmsise00)")
    return float(np.mean(rho))


def decay_rate_from_ephemeris(t_tt_s, r_m, v_mps, mu_m3ps2: float = MU_M3PS2, harmonics: int = 4) -> DecayFit:
    """Mean SMA and its rate from an inertial (GCRF) ephemeris (arrays (N,), (N,3), (N,3), SI).

    Osculating SMA by vis-viva, a = 1/(2/r - v²/μ), least-squares fit of
    a(t) = a0 + ȧ (t - t_ref) + Σ_{k=1..harmonics} (c_k cos k u + s_k sin k u)
    with u the osculating argument of latitude: the J2 short-period terms (mostly at 2u) are absorbed by
    the harmonics and ȧ is the secular (drag) rate that eq. 15 propagates. Use at least a day of data."""
    t = np.asarray(t_tt_s, dtype=float)
    r = np.asarray(r_m, dtype=float)
    v = np.asarray(v_mps, dtype=float)
    if t.ndim != 1 or r.shape != (t.size, 3) or v.shape != (t.size, 3) or t.size < 4 * harmonics + 4:
        raise ValueError("decay_rate_from_ephemeris: need (N,) times and (N,3) states with N large enough")
    rn = np.linalg.norm(r, axis=1)
    a = 1.0 / (2.0 / rn - np.einsum("ij,ij->i", v, v) / mu_m3ps2)
    h = np.cross(r, v)
    node = np.cross(np.array([0.0, 0.0, 1.0]), h)
    node /= np.linalg.norm(node, axis=1)[:, None]
    hhat = h / np.linalg.norm(h, axis=1)[:, None]
    cu = np.einsum("ij,ij->i", r, node) / rn
    su = np.einsum("ij,ij->i", np.cross(node, r), hhat) / rn
    u = np.arctan2(su, cu)
    t_ref = 0.5 * (t[0] + t[-1])
    cols = [np.ones_like(t), t - t_ref]
    for k in range(1, harmonics + 1):
        cols += [np.cos(k * u), np.sin(k * u)]
    A = np.stack(cols, axis=1)
    coef, *_ = np.linalg.lstsq(A, a, rcond=None)
    res = a - A @ coef
    return DecayFit(float(coef[1]), float(coef[0]), float(t_ref), float(np.sqrt(np.mean(res ** 2))), int(t.size))


def predict_offset_m(t_s, offset0_m: float, sma0_m: float, decay_mps: float, ecc: float, inc_rad: float,
                     ideal_sma_m: float, ideal_ecc: float, ideal_inc_rad: float, earth: EarthModel = EARTH):
    """East-positive ground-track offset (m at the equator) at times ``t_s`` (s from the start, sorted,
    starting at 0) with a(t) = a0 + ȧ t (eq. 15), integrating d' = -R_e δS(a(t)) / P_n(a(t))
    (eqs. 1-4, 35) by the trapezoid rule on a grid of at most 1/20 revolution."""
    t = np.asarray(t_s, dtype=float)
    if t.size == 0:
        return t.copy()
    p0 = float(nodal_period_s(sma0_m, inc_rad, earth))
    n = max(2, int(math.ceil((t[-1] - min(t[0], 0.0)) / (p0 / 20.0))) + 1)
    grid = np.linspace(min(t[0], 0.0), t[-1], n)
    a = sma0_m + decay_mps * grid
    rate = (offset_rate_m_per_rev(a, ecc, inc_rad, ideal_sma_m, ideal_ecc, ideal_inc_rad, earth)
            / nodal_period_s(a, inc_rad, earth))
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(grid))])
    cum -= np.interp(0.0, grid, cum)
    return offset0_m + np.interp(t, grid, cum)


# ------------------------------------------------------------------------------------------------
# Maneuver model, eqs. 17-34
def dv_transverse_mps(delta_sma_m, sma_m, mu_m3ps2: float = MU_M3PS2):
    """Transverse ΔV for a change of SMA, ΔV_t = ½ (Δa/a0) sqrt(μ/a0) (m/s), Lee eq. 25."""
    a = np.asarray(sma_m, dtype=float)
    return 0.5 * np.asarray(delta_sma_m, dtype=float) / a * np.sqrt(mu_m3ps2 / a)


def delta_sma_from_dv_m(dv_t_mps, sma_m, mu_m3ps2: float = MU_M3PS2):
    """Δa = 2 a0 sqrt(a0/μ) ΔV_t (m), Lee eq. 22."""
    a = np.asarray(sma_m, dtype=float)
    return 2.0 * a * np.sqrt(a / mu_m3ps2) * np.asarray(dv_t_mps, dtype=float)


def delta_ecc_vector(dv_t_mps, arg_lat_rad, sma_m, dv_r_mps=0.0, mu_m3ps2: float = MU_M3PS2):
    """(Δe_x, Δe_y) of an impulse at argument of latitude u, Lee eqs. 23-24 (26-27 when ΔV_r = 0)."""
    k = math.sqrt(sma_m / mu_m3ps2)
    su, cu = np.sin(arg_lat_rad), np.cos(arg_lat_rad)
    return (su * k * dv_r_mps + 2.0 * cu * k * dv_t_mps, -cu * k * dv_r_mps + 2.0 * su * k * dv_t_mps)


def max_argp_change_rad(dv_t_mps: float, ecc0: float, sma_m: float, mu_m3ps2: float = MU_M3PS2) -> float:
    """Largest change of ω one transverse burn can make, sin Δω_max = (2ΔV_t/e0) sqrt(a0/μ), Lee eq. 32
    (π/2 when the right-hand side exceeds 1: any ω is reachable)."""
    s = 2.0 * abs(dv_t_mps) / ecc0 * math.sqrt(sma_m / mu_m3ps2) if ecc0 > 0 else math.inf
    return math.pi / 2 if s >= 1.0 else math.asin(s)


def burn_arg_lat_solutions(dv_t_mps: float, ex0: float, ey0: float, argp1_rad: float, sma_m: float,
                           mu_m3ps2: float = MU_M3PS2) -> tuple[float, float]:
    """Both burn arguments of latitude u = ω0 + f0 that turn ω to ``argp1_rad``, Lee eqs. 30-31 (rad,
    in [0, 2π)). Eq. 30's bracket cos ω1 (e_x0 tan ω1 - e_y0) is written e_x0 sin ω1 - e_y0 cos ω1
    (the same quantity without the tan singularity at ω1 = 90°). Raises ValueError beyond eq. 32."""
    x = 0.5 * math.sqrt(mu_m3ps2 / sma_m) / dv_t_mps * (ex0 * math.sin(argp1_rad) - ey0 * math.cos(argp1_rad))
    if abs(x) > 1.0 + 1e-12:
        raise ValueError("eq. 30: the wanted argument of perigee is beyond the eq. 32 limit for this burn")
    alpha = math.asin(max(-1.0, min(1.0, x)))
    return ((argp1_rad + alpha) % (2 * math.pi), (argp1_rad + math.pi - alpha) % (2 * math.pi))


def fuel_kg(dv_mps, mass_before_kg, isp_s: float):
    """Propellant of one burn, Δm = m_pre (1 - exp(-|ΔV| / (g0 Isp))) (kg), Lee eq. 33, g0 = 9.80665."""
    return np.asarray(mass_before_kg, dtype=float) * (1.0 - np.exp(-np.abs(np.asarray(dv_mps, dtype=float)) / (G0_MPS2 * isp_s)))


def burn_duration_s(dv_mps, mass_mean_kg, thrust_n: float):
    """Burn duration Δt = m̄ |ΔV| / T (s) with the mean mass during the burn, Lee eq. 34."""
    return np.asarray(mass_mean_kg, dtype=float) * np.abs(np.asarray(dv_mps, dtype=float)) / thrust_n


def burn_duration_exact_s(fuel_kg_, isp_s: float, thrust_n: float):
    """Constant-thrust duration that burns Δm at mass flow T/(g0 Isp): Δm g0 Isp / T (s)."""
    return np.asarray(fuel_kg_, dtype=float) * G0_MPS2 * isp_s / thrust_n


@dataclass
class Burn:
    """One planned impulsive burn and its sizing. Times are seconds from the plan start; ΔV in RTN."""
    index: int
    t_offset_s: float
    arg_lat_deg: float
    dv_r_mps: float
    dv_t_mps: float
    dv_n_mps: float
    delta_sma_m: float
    sma_before_m: float
    sma_after_m: float
    mass_before_kg: float
    fuel_kg: float
    mass_after_kg: float
    burn_s: float                 # eq. 34 (mean mass)
    burn_exact_s: float           # constant thrust, Δm g0 Isp / T
    burn_arc_deg: float           # argument of latitude swept during the burn (finite-burn extent)
    ex_after: float = float("nan")
    ey_after: float = float("nan")
    offset_after_m: float = float("nan")
    arg_lat_alt_deg: float = float("nan")   # the other solution of eq. 31 (acquisition)
    note: str = ""

    @property
    def dv_mps(self) -> float:
        return math.sqrt(self.dv_r_mps ** 2 + self.dv_t_mps ** 2 + self.dv_n_mps ** 2)

    def as_dict(self) -> dict:
        d = asdict(self)
        d["dv_mps"] = self.dv_mps
        return d


def size_burns(delta_sma_m, sma0_m: float, mass0_kg: float, thrust_n: float, isp_s: float,
               sma_change_between_m=None, mu_m3ps2: float = MU_M3PS2,
               inc_rad: float = math.radians(98.0)) -> list[Burn]:
    """Size a sequence of transverse burns of given Δa (m): eq. 25 at the SMA before each burn (the SMA
    raised burn by burn, plus ``sma_change_between_m[k]`` before burn k, e.g. decay), eq. 33 fuel with
    the mass carried from burn to burn, eq. 34 duration with the mean mass."""
    das = [float(x) for x in np.atleast_1d(delta_sma_m)]
    between = [0.0] * len(das) if sma_change_between_m is None else [float(x) for x in sma_change_between_m]
    a, m = float(sma0_m), float(mass0_kg)
    out = []
    for k, da in enumerate(das):
        a += between[k]
        dv = float(dv_transverse_mps(da, a, mu_m3ps2))
        dm = float(fuel_kg(dv, m, isp_s))
        dur = float(burn_duration_s(dv, m - 0.5 * dm, thrust_n))
        arc = 360.0 * dur / float(nodal_period_s(a, inc_rad))
        out.append(Burn(k + 1, 0.0, float("nan"), 0.0, dv, 0.0, da, a, a + da, m, dm, m - dm, dur,
                        float(burn_duration_exact_s(dm, isp_s, thrust_n)), arc))
        a += da
        m -= dm
    return out


# ------------------------------------------------------------------------------------------------
# Maintenance, section 4.2
@dataclass
class MaintenancePlan:
    """One maintenance cycle (SI; offsets east positive at the equator)."""
    ideal_sma_m: float
    decay_mps: float
    east_edge_m: float             # restart point (where the burn happens)
    west_turn_m: float             # predicted western extreme of the parabola
    band_m: float                  # band half-width
    initial_drift_m_per_rev: float  # east positive (negative: drifting west after the burn)
    drift_accel_m_per_rev2: float   # eastward acceleration from decay
    bias_m: float                  # initial SMA - ideal SMA (eq. 13)
    initial_sma_m: float
    final_sma_m: float             # SMA when the cycle ends (before the restart burn)
    cycle_revs: float
    cycle_s: float
    delta_sma_m: float
    dv_mps: float
    burn_mode: str
    burns: list[Burn] = field(default_factory=list)

    @property
    def decay_m_per_day(self) -> float:
        return self.decay_mps * 86400.0

    @property
    def cycle_days(self) -> float:
        return self.cycle_s / 86400.0

    @property
    def initial_drift_km_per_rev(self) -> float:
        return self.initial_drift_m_per_rev / 1000.0

    def offset_m(self, t_s):
        """The section 4.2 parabola d(N) = d_e + v N + κ N²/2 at times t (s after the restart burn)."""
        n = np.asarray(t_s, dtype=float) / (self.cycle_s / self.cycle_revs)
        return self.east_edge_m + self.initial_drift_m_per_rev * n + 0.5 * self.drift_accel_m_per_rev2 * n ** 2


def maintenance_burns(delta_sma_m: float, sma_before_m: float, mass_kg: float, thrust_n: float, isp_s: float,
                      ecc: float, argp_rad: float, inc_rad: float, mode: str = "hohmann_pair",
                      frozen_ecc: float | None = None, t_offset_s: float = 0.0) -> list[Burn]:
    """The burn(s) that raise the SMA by ``delta_sma_m`` without moving a frozen eccentricity vector.

    ``mode="apsis"``: one transverse burn at perigee (u = ω) or apogee (u = ω + 180°), Lee section 4.2
    with eqs. 26-28 (ω unchanged, e raised at perigee, lowered at apogee); the apsis whose post-burn e
    is nearer ``frozen_ecc`` is chosen (perigee on a tie). ``mode="hohmann_pair"``: the TMLA pair (seed
    000): half the Δa at the ascending node (u = 0), half at u = 180° half a nodal period later; the two
    Δe of eqs. 26-27 cancel."""
    ex0, ey0 = ecc * math.cos(argp_rad), ecc * math.sin(argp_rad)
    if mode == "apsis":
        fe = ecc if frozen_ecc is None else frozen_ecc
        best = None
        for u in (argp_rad, argp_rad + math.pi):
            dv = float(dv_transverse_mps(delta_sma_m, sma_before_m))
            dex, dey = delta_ecc_vector(dv, u, sma_before_m)
            e1 = math.hypot(ex0 + dex, ey0 + dey)
            score = abs(e1 - fe)
            if best is None or score < best[0] - 1e-15:
                best = (score, u, ex0 + dex, ey0 + dey)
        _, u, ex1, ey1 = best
        b = size_burns([delta_sma_m], sma_before_m, mass_kg, thrust_n, isp_s, inc_rad=inc_rad)[0]
        b.arg_lat_deg = math.degrees(u) % 360.0
        b.t_offset_s = t_offset_s
        b.ex_after, b.ey_after = ex1, ey1
        b.note = "perigee" if abs(u - argp_rad) < 1e-12 else "apogee"
        return [b]
    if mode != "hohmann_pair":
        raise ValueError(f"maintenance burn mode {mode!r}: expected apsis or hohmann_pair")
    half = 0.5 * delta_sma_m
    bs = size_burns([half, half], sma_before_m, mass_kg, thrust_n, isp_s, inc_rad=inc_rad)
    ex, ey = ex0, ey0
    p = float(nodal_period_s(sma_before_m, inc_rad))
    for k, (b, u) in enumerate(zip(bs, (0.0, math.pi))):
        dex, dey = delta_ecc_vector(b.dv_t_mps, u, b.sma_before_m)
        ex, ey = ex + dex, ey + dey
        b.arg_lat_deg = math.degrees(u)
        b.t_offset_s = t_offset_s + 0.5 * p * k
        b.ex_after, b.ey_after = ex, ey
        b.note = "ascending node" if k == 0 else "descending node"
    return bs


def plan_maintenance(ideal_sma_m: float, ecc: float, inc_rad: float, argp_rad: float, decay_mps: float,
                     band_m: float, east_edge_m: float, mass_kg: float, thrust_n: float, isp_s: float,
                     west_turn_m: float | None = None, mode: str = "hohmann_pair",
                     earth: EarthModel = EARTH) -> MaintenancePlan:
    """Steady-state maintenance cycle in a band (Lee section 4.2, Table 4).

    Start at ``east_edge_m`` (the restart point, e.g. 4.8 km inside a ±5 km band) drifting west with
    v = sqrt(2 κ W), W = east_edge - west_turn (default west_turn = -east_edge), κ = -R_e (dδS/da) ȧ P_n
    the eastward drift acceleration per rev² from the decay ȧ (eq. 14 or fitted). The cycle lasts
    2v/κ revolutions; the bias above the ideal SMA that gives drift v is eq. 13 with ΔδS = v/R_e; the
    restart Δa is the SMA lost in a cycle, ΔV by eq. 25 at the end-of-cycle SMA."""
    if decay_mps >= 0:
        raise ValueError("plan_maintenance: the decay rate must be negative (drag lowers the orbit)")
    if not 0 < east_edge_m <= band_m:
        raise ValueError("plan_maintenance: the restart point must be east of the ideal track and inside the band")
    w_turn = -east_edge_m if west_turn_m is None else float(west_turn_m)
    if not -band_m <= w_turn < east_edge_m:
        raise ValueError("plan_maintenance: the west turn point must be inside the band, west of the restart point")
    lin = linearize_drift(ideal_sma_m, ecc, inc_rad, earth)
    p = float(nodal_period_s(ideal_sma_m, inc_rad, earth))
    kappa = -earth.re_m * lin.dS_da_rad_per_rev_per_m * decay_mps * p      # m/rev², > 0 (eastward)
    width = east_edge_m - w_turn
    v = math.sqrt(2.0 * kappa * width)                                    # m/rev (westward)
    bias = float(lin.delta_sma_m(v / earth.re_m))
    cycle_revs = 2.0 * v / kappa
    cycle_s = cycle_revs * p
    delta_sma = -decay_mps * cycle_s
    a_final = ideal_sma_m + bias - delta_sma
    burns = maintenance_burns(delta_sma, a_final, mass_kg, thrust_n, isp_s, ecc, argp_rad, inc_rad, mode,
                              frozen_ecc=ecc, t_offset_s=cycle_s)
    dv = sum(b.dv_t_mps for b in burns)
    return MaintenancePlan(ideal_sma_m, decay_mps, east_edge_m, w_turn, band_m, -v, kappa, bias,
                           ideal_sma_m + bias, a_final, cycle_revs, cycle_s, delta_sma, dv, mode, burns)


@dataclass
class NextMaintenance:
    """When the band edge is reached from the current state, and the burn that restarts the cycle."""
    t_edge_s: float | None         # seconds from now when the offset reaches the restart point (None: not in horizon)
    edge: str                      # "east" (restart), "west" (bias too large), or "none"
    offset_now_m: float
    drift_now_m_per_rev: float
    drift_at_edge_m_per_rev: float
    delta_sma_m: float
    dv_mps: float
    burns: list[Burn]


def next_maintenance(offset0_m: float, sma0_m: float, decay_mps: float, ecc: float, inc_rad: float,
                     argp_rad: float, ideal_sma_m: float, plan: MaintenancePlan, horizon_s: float,
                     mass_kg: float, thrust_n: float, isp_s: float, earth: EarthModel = EARTH) -> NextMaintenance:
    """From the current offset (m, east positive) and mean SMA, the epoch at which the offset returns to
    the restart point (eqs. 1-4 and 15 integrated by :func:`predict_offset_m`), and the Δa (eq. 13)
    that sets the drift there to the cycle's initial drift, with its burns."""
    t = np.linspace(0.0, horizon_s, max(3, int(horizon_s / 600.0) + 1))
    d = predict_offset_m(t, offset0_m, sma0_m, decay_mps, ecc, inc_rad, ideal_sma_m, ecc, inc_rad, earth)
    rate0 = float(offset_rate_m_per_rev(sma0_m, ecc, inc_rad, ideal_sma_m, ecc, inc_rad, earth))
    t_edge, edge = None, "none"
    hit_e = np.nonzero((d[1:] >= plan.east_edge_m) & (d[:-1] < plan.east_edge_m))[0]
    hit_w = np.nonzero(d <= -plan.band_m)[0]
    if offset0_m >= plan.east_edge_m and rate0 >= 0:
        t_edge, edge = 0.0, "east"
    elif hit_e.size and (not hit_w.size or hit_e[0] < hit_w[0]):
        j = hit_e[0]
        t_edge = float(t[j] + (plan.east_edge_m - d[j]) / (d[j + 1] - d[j]) * (t[j + 1] - t[j]))
        edge = "east"
    elif hit_w.size:
        t_edge, edge = float(t[hit_w[0]]), "west"
    if edge != "east":
        return NextMaintenance(t_edge, edge, offset0_m, rate0, float("nan"), 0.0, 0.0, [])
    a_edge = sma0_m + decay_mps * t_edge
    rate_e = float(offset_rate_m_per_rev(a_edge, ecc, inc_rad, ideal_sma_m, ecc, inc_rad, earth))
    lin = linearize_drift(a_edge, ecc, inc_rad, earth)
    # wanted east-positive rate: plan.initial_drift (negative); δS is westward: ΔδS = -(want - now)/Re
    da = float(lin.delta_sma_m(-(plan.initial_drift_m_per_rev - rate_e) / earth.re_m))
    burns = maintenance_burns(da, a_edge, mass_kg, thrust_n, isp_s, ecc, argp_rad, inc_rad, plan.burn_mode,
                              frozen_ecc=ecc, t_offset_s=t_edge)
    return NextMaintenance(t_edge, edge, offset0_m, rate0, rate_e, da, sum(b.dv_t_mps for b in burns), burns)


# ------------------------------------------------------------------------------------------------
# Acquisition, section 4.1
@dataclass
class AcquisitionPlan:
    burns: list[Burn]
    spacing_revs: int
    interval_s: float
    final_sma_m: float
    final_ecc: float
    final_argp_deg: float
    final_offset_m: float
    target_offset_m: float
    wraps: int                     # number of track spacings added to the target offset
    feasible: bool                 # all Δa ≥ 0 and both constraints met
    total_dv_mps: float
    total_fuel_kg: float
    final_mass_kg: float


def apsidal_rate_radps(sma_m: float, ecc: float, inc_rad: float, earth: EarthModel = EARTH) -> float:
    """Secular J2 rate of the argument of perigee, (3/4) n J2 (Re/p)² (5 cos² i - 1) (rad/s): the rate at
    which the deviation of the mean eccentricity vector from the frozen point turns (frozen-orbit
    theory, the variation Lee et al. cite from Lee & Lee 1997)."""
    n = math.sqrt(earth.mu_m3ps2 / sma_m ** 3)
    p = sma_m * (1 - ecc ** 2)
    return 0.75 * n * earth.j2 * (earth.re_m / p) ** 2 * (5 * math.cos(inc_rad) ** 2 - 1)


def _acq_offsets(x, sma0, offset0, decay, e, inc, a_id, T, n_burns):
    """Non-linear offset (eqs. 1-4, 15 integrated) at the end of the acquisition for Δa list x."""
    d, a = offset0, sma0
    for k in range(n_burns):
        a += x[k]
        d = float(predict_offset_m(np.array([T]), d, a, decay, e, inc, a_id, e, inc)[0])
        a += decay * T
    return d, a


def plan_acquisition(sma0_m: float, ecc0: float, argp0_rad: float, inc_rad: float, offset0_m: float,
                     target_sma_m: float, target_ecc: float, target_argp_rad: float, target_offset_m: float,
                     n_burns: int, spacing_revs: int, decay_mps: float, mass0_kg: float, thrust_n: float,
                     isp_s: float, track_spacing_m: float = 0.0, ideal_sma_m: float | None = None,
                     max_wraps: int = 20, earth: EarthModel = EARTH) -> AcquisitionPlan:
    """Acquisition burn sequence (Lee section 4.1). Burn k (k = 0..N-1) at revolution k·spacing; the
    acquisition ends ``spacing`` revolutions after the last burn. The Δa_k ≥ 0 minimize Σ Δa_k² subject
    to: final SMA = target (with the decay, eq. 15) and final offset = target + m·track_spacing
    (linear drift model, eq. 12 slope; m chosen for the smallest Δa set when a track spacing is given),
    then corrected twice on the non-linear eqs. 1-4. Each burn's argument of latitude: eq. 30 for the
    wanted ω1 = target ω, or ω0 ± Δω_max (eq. 32) when out of reach; of the two eq. 31 solutions the
    one whose post-burn eccentricity vector is nearer the frozen (target) vector is chosen, the other
    reported. Between burns the deviation of the eccentricity vector from the frozen point turns at the
    J2 apsidal rate (:func:`apsidal_rate_radps`). Fuel, mass and durations by eqs. 33-34."""
    from scipy.optimize import nnls

    a_id = target_sma_m if ideal_sma_m is None else ideal_sma_m
    N = int(n_burns)
    T = spacing_revs * float(nodal_period_s(target_sma_m, inc_rad, earth))
    lin = linearize_drift(a_id, ecc0, inc_rad, earth)
    p = float(nodal_period_s(a_id, inc_rad, earth))
    g = -earth.re_m * lin.dS_da_rad_per_rev_per_m / p        # east offset rate per metre of SMA excess (1/s)
    # offset: d0 + g Σ_j ∫ (a_j(t) - a_id) dt; x_k contributes g T (N - k)
    row_d = np.array([g * T * (N - k) for k in range(N)])
    base_d = offset0_m + g * sum(T * (sma0_m + decay_mps * (j * T + 0.5 * T) - a_id) for j in range(N))
    row_a = np.ones(N)
    need_a = target_sma_m - sma0_m - decay_mps * N * T
    W = 1e3
    wraps = [0] if track_spacing_m <= 0 else range(-max_wraps, max_wraps + 1)
    best = None
    for m in wraps:
        tgt = target_offset_m + m * track_spacing_m
        corr = 0.0
        for _ in range(3):
            A = np.vstack([W * row_d / (abs(g) * T), W * row_a, np.eye(N)])
            b = np.concatenate([[W * (tgt - corr - base_d) / (abs(g) * T), W * need_a], np.zeros(N)])
            x, _ = nnls(A, b)
            d_nl, _a = _acq_offsets(x, sma0_m, offset0_m, decay_mps, ecc0, inc_rad, a_id, T, N)
            d_lin = base_d + row_d @ x
            corr = d_nl - d_lin
        resid = abs(d_nl - tgt) + abs(_a - target_sma_m) * abs(g) * T
        ok = resid < 1.0   # within 1 m of both targets (SMA error expressed as offset per interval)
        key = (not ok, float(x @ x))
        if best is None or key < best[0]:
            best = (key, m, x, d_nl, ok)
    _, m_best, x, d_fin, feasible = best
    if not feasible:
        # allow lowering burns: unconstrained minimum-norm solution of the two linear constraints
        tgt = target_offset_m + m_best * track_spacing_m
        A = np.vstack([row_d, row_a])
        x = np.linalg.lstsq(A, np.array([tgt - base_d, need_a]), rcond=None)[0]
        d_fin, _ = _acq_offsets(x, sma0_m, offset0_m, decay_mps, ecc0, inc_rad, a_id, T, N)
    # size the burns and place them (eqs. 25, 30-33, 34)
    wdot = apsidal_rate_radps(a_id, target_ecc, inc_rad, earth)
    efx, efy = target_ecc * math.cos(target_argp_rad), target_ecc * math.sin(target_argp_rad)
    ex, ey = ecc0 * math.cos(argp0_rad), ecc0 * math.sin(argp0_rad)
    a, mass, d = sma0_m, mass0_kg, offset0_m
    burns = []
    for k in range(N):
        da = float(x[k])
        b = size_burns([da], a, mass, thrust_n, isp_s, inc_rad=inc_rad)[0]
        b.index, b.t_offset_s = k + 1, k * T
        e0 = math.hypot(ex, ey)
        w0 = math.atan2(ey, ex)
        if abs(b.dv_t_mps) > 0:
            dmax = max_argp_change_rad(b.dv_t_mps, e0, a)
            dw = (target_argp_rad - w0 + math.pi) % (2 * math.pi) - math.pi
            w1 = w0 + max(-dmax, min(dmax, dw))
            sols = burn_arg_lat_solutions(b.dv_t_mps, ex, ey, w1, a)
            cand = []
            for u in sols:
                dex, dey = delta_ecc_vector(b.dv_t_mps, u, a)
                cand.append((math.hypot(ex + dex - efx, ey + dey - efy), u, ex + dex, ey + dey))
            cand.sort()
            _, u, ex, ey = cand[0]
            b.arg_lat_deg = math.degrees(u) % 360.0
            b.arg_lat_alt_deg = math.degrees(cand[1][1]) % 360.0
            b.note = (f"eq. 30: omega {math.degrees(w0):.3f} -> {math.degrees(w1):.3f} deg "
                      f"(eq. 32 limit {math.degrees(dmax):.3f}); chosen solution of eq. 31 leaves e nearer frozen")
        else:
            b.note = "no burn needed (the drift and SMA targets are met without it)"
        b.ex_after, b.ey_after = ex, ey
        a += da
        d = float(predict_offset_m(np.array([T]), d, a, decay_mps, ecc0, inc_rad, a_id, ecc0, inc_rad)[0])
        b.offset_after_m = d
        # free motion of the eccentricity vector about the frozen point over the interval
        ang = wdot * T
        dx, dy = ex - efx, ey - efy
        ex = efx + dx * math.cos(ang) - dy * math.sin(ang)
        ey = efy + dx * math.sin(ang) + dy * math.cos(ang)
        a += decay_mps * T
        mass = b.mass_after_kg
        burns.append(b)
    return AcquisitionPlan(burns, int(spacing_revs), T, a, math.hypot(ex, ey), math.degrees(math.atan2(ey, ex)),
                           d, target_offset_m + m_best * track_spacing_m, int(m_best), bool(feasible),
                           float(sum(abs(b.dv_t_mps) for b in burns)), float(sum(b.fuel_kg for b in burns)), mass)
