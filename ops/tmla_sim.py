"""Closed-loop simulation of the TMLA ground-track controller (TMLA 1992, sections 4 and 5).

Fidelity ``pc`` — the PC-simulation model of TMLA section 4, orbit to orbit from ascending node to
ascending node:
- circular orbit, J2 only: the node steps west by DL(a) = (ωₑ − Ω̇)·P_nodal (TMLA eq. 2 with the J2
  nodal period, ``ops.repeat``), the descending node half a nodal period later at λ + 180° − DL/2;
- drag: Δa per orbit = −2π·ρ·(C_d·A/m)·a² (TMLA eq. 11, from the energy balance eqs. 8-10), the
  density the exponential fit of TMLA eqs. 12-13 (F10.7 = 80 and 240; ln ρ interpolated linearly in
  F10.7 between the two fits and extrapolated outside — the paper says only "modeled empirically as a
  function of solar flux"), flux = the true daily value of the day;
- the controller (``ops.control.TmlaController``) sees the node longitude with Gaussian noise of σ
  metres at the equator (TMLA section 3: 30 m) and the flux ``flux_delay_days`` old (DAILY1: one day);
- raises are instantaneous at the ascending node (TMLA section 4 assumption 3); ΔV is that of the
  two-burn Hohmann transfer a → a + Δa (half at the ascending node, half at the descending node), fuel
  from the rocket equation with g₀ = 9.80665 m/s² (TMLA Table 6), the mass carried from burn to burn.

The run starts from the osculating SMA at the ascending node (TMLA Table 5 "Elements") converted to the
mean SMA with the first-order J2 short-period term at argument of latitude 0 for a near-circular orbit,
a_osc − ā = 3·J2·R²/(2ā)·sin²i (Kozai 1959; Brouwer 1959 with e → 0).

Fidelity ``numerical`` (:func:`simulate_numerical`) integrates the full force model with
``ops.propagator`` orbit to orbit, the burns as impulses (Δv/2 tangential at each node). Two things
differ from the PC model and each, alone, made the eq. 14 computed gains lose the track (run 8: 69-76 %
coverage, westward excursions of 10-40 km) while the constant gain 0.025 held it:

1. the raise is a Hohmann pair, 1/4 of it reaches the node step one orbit late: the controller applies
   eq. 5 at the raise's effective epoch (``lag_compensation``, ``HOHMANN_LAG_FRACTION``; the loop
   analysis is in ``ops.control``). J2-only, no noise, computed gains: error −1593..437 m growing
   → −101..136 m (PC model −90..171 m).
2. the 8×8 field puts a longitude-periodic signature on the ascending-node crossings (m = 1: ≈ 160 m,
   m = 3: ≈ 70 m; ±150 m node-step jitter) which the node sequence samples as a one-day (15.6-orbit)
   oscillation — near the loop's own period 2π/√k_d ≈ 18 orbits with k_d ≈ 0.12 (≈ 40 orbits with
   0.025). Chased as a drift, it drives raises of 300-500 m within a few orbits; the orbit then sits
   high and, the law being one-sided (only raises), drag alone brings it back kilometres west. The
   controller subtracts the signature (:class:`NodeSignature`, fitted on ``signature_days`` of
   uncontrolled nodes before the run — a ground-computed table in operations) and holds the mean track;
   adjacent tracks share the signature, so the coverage is not hurt by it. It is *not* the SMA
   osculating/mean conversion: the law uses ā only in dλ/da and the eq. 14 altitude, where its
   ±100 m tesseral scatter is negligible (1e-5 relative, 0.1 km).

With both, run 8 (8×8, NRLMSISE-00, Sun/Moon, computed gains, 30 m noise) ends the cycle at 98.9-99.1 %
over noise seeds (paper 99.051 %), error range ≈ 0.9 km (paper "about 0.8 km"); with no noise 99.11 %.
The remaining difference from the PC model (99.6 %) is the non-frozen orbit: as its eccentricity vector
circulates (≈ 95 days) the descending crossings move ±1.9 km against the ascending ones, which the
ascending-node controller cannot hold (every gap is between an ascending and a descending crossing: the
ascending grid is 11.2 km). The frozen orbit of run 9 (e = 0.001398, ω = 90°): ±0.7 km, 99.54 %
(paper 99.610 %).

Every run is a pure function of (params, flux arrays, seed): Monte Carlo members are independent.
Units: SI; longitudes deg; flux sfu; times: ``t_s`` seconds since the start epoch, ``mjd_utc`` days.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, asdict

import numpy as np

from ops import repeat as rp
from ops.control import TmlaController, wrap_deg
from ops.coverage import equator_coverage, CoverageReport

G0_MPS2 = 9.80665


def tmla_density_kgpm3(h_km: float, f107_sfu: float) -> float:
    """TMLA eqs. 12-13, exponential fits to Harris-Priester (300-400 km, 0600 node Sun-synchronous):
    ρ₈₀ = 5.761091·exp(−0.0216952·H), ρ₂₄₀ = 4.142531·exp(−0.01566959·H) kg/km³, H in km; ln ρ
    interpolated linearly in F10.7. Returned in kg/m³."""
    l80 = math.log(5.761091) - 0.0216952 * h_km
    l240 = math.log(4.142531) - 0.01566959 * h_km
    w = (f107_sfu - 80.0) / 160.0
    return math.exp(l80 + w * (l240 - l80)) * 1e-9


def decay_per_orbit_m(a_m: float, rho_kgpm3: float, cd: float, area_m2: float, mass_kg: float) -> float:
    """TMLA eq. 11: |Δa| per orbit = 2π·ρ·(C_d·A/m)·a², m."""
    return 2.0 * math.pi * rho_kgpm3 * cd * area_m2 / mass_kg * a_m * a_m


def hohmann_dv_mps(a1_m: float, a2_m: float) -> tuple[float, float]:
    """The two burns of a Hohmann transfer between circular orbits a1 → a2 (m/s each)."""
    mu = rp.MU_M3PS2
    at = 0.5 * (a1_m + a2_m)
    v1 = math.sqrt(mu / a1_m)
    v2 = math.sqrt(mu / a2_m)
    dv1 = v1 * (math.sqrt(a2_m / at) - 1.0)
    dv2 = v2 * (1.0 - math.sqrt(a1_m / at))
    return dv1, dv2


def osculating_to_mean_sma_at_node_m(a_osc_m: float, i_rad: float) -> float:
    """ā from the osculating SMA at the ascending node of a near-circular orbit: a_osc = ā + 3J2R²/(2ā)·sin²i."""
    a = a_osc_m
    for _ in range(3):
        a = a_osc_m - 1.5 * rp.J2 * rp.RE_GRAV_M ** 2 / a * math.sin(i_rad) ** 2
    return a


@dataclass
class SimParams:
    dlong_deg: float = 23.0775680
    gain: float = 0.025
    rate_gain: float = 0.001
    computed_gains: bool = True
    start_mode: int = 1
    mode1_gain: float = 1.5
    noise_sigma_m: float = 30.0
    flux_delay_days: int = 1
    flux_scale: float = 1.0
    sma_m: float = 6769340.0
    sma_is_osculating: bool = True
    eccentricity: float = 0.00001
    inclination_deg: float = 97.0116
    lon0_deg: float = 0.0
    mass_kg: float = 230.0
    area_m2: float = 1.0
    cd: float = 2.2
    isp_s: float = 250.0
    epoch_mjd_utc: float = 51330.0      # 1999-06-01
    n_orbits: int = 3579
    n_crossings: int = 7157
    swath_m: float = 6000.0
    max_delta_a_m: float = 1000.0
    rate_time_unit_s: float = 86400.0
    lag_compensation: bool = True
    signature_days: float = 3.0     # numerical fidelity: uncontrolled arc for the node signature (0 = off)
    signature_degree: int = 8       # harmonics in node longitude of the signature (ops.tmla_sim.NodeSignature)


# Fraction of a Hohmann raise (first half at the ascending node, second half at the next descending node)
# that the node step of the same orbit does not see: the half-orbit transfer flies at a + Δa/2, the second
# half-orbit at a + Δa, so the step sees 3/4 of Δa and the following step the last 1/4 (ops.control).
HOHMANN_LAG_FRACTION = 0.25


@dataclass
class SimResult:
    fidelity: str
    params: dict
    node_t_s: np.ndarray            # ascending nodes, s since epoch
    node_lon_deg: np.ndarray        # true ascending-node longitudes
    node_error_m: np.ndarray        # true ground-track error vs the fixed grid (east +), nan before it exists
    node_mode: np.ndarray
    node_sma_m: np.ndarray          # mean SMA at each node before the raise
    crossing_lon_deg: np.ndarray    # asc, desc interleaved
    crossing_t_s: np.ndarray
    crossing_ascending: np.ndarray  # bool
    maneuvers: list = field(default_factory=list)
    coverage: CoverageReport | None = None
    dv_total_mps: float = 0.0
    fuel_kg: float = 0.0

    def summary(self) -> dict:
        e = self.node_error_m[np.isfinite(self.node_error_m)]
        n_orb = int(self.node_lon_deg.size)
        cov = self.coverage.summary(with_histogram=False) if self.coverage else {}
        cov_fields = {k: cov[k] for k in ("n_crossings", "coverage_percent", "uncovered_km", "n_gaps",
                                          "gap_mean_km", "gap_max_km", "overlap_mean_km", "spacing_mean_km",
                                          "spacing_std_km")} if cov else {}
        return {
            "fidelity": self.fidelity,
            **cov_fields,
            "dv_total_mps": self.dv_total_mps,
            "fuel_kg": self.fuel_kg,
            "n_maneuvers": len(self.maneuvers),
            "n_orbits": n_orb,
            "maneuver_orbit_fraction": len(self.maneuvers) / n_orb if n_orb else 0.0,
            "max_abs_error_m": float(np.max(np.abs(e))) if e.size else None,
            "error_min_m": float(e.min()) if e.size else None,
            "error_max_m": float(e.max()) if e.size else None,
            "error_std_m": float(e.std()) if e.size else None,
            "mean_delta_a_m": float(np.mean([m["delta_a_m"] for m in self.maneuvers])) if self.maneuvers else 0.0,
            "duration_days": float(self.crossing_t_s[-1] / 86400.0) if self.crossing_t_s.size else 0.0,
        }


class FluxHistory:
    """Daily F10.7 (sfu) by UTC day: ``mjd_day[i]`` (integer MJD of 0h UTC) → ``f107_sfu[i]``."""

    def __init__(self, mjd_day, f107_sfu):
        d = np.asarray(mjd_day, dtype=float)
        f = np.asarray(f107_sfu, dtype=float)
        if d.size == 0 or d.size != f.size:
            raise ValueError("flux history needs matching, non-empty day and value arrays")
        o = np.argsort(d)
        self.day = np.floor(d[o]).astype(np.int64)
        self.f = f[o]
        self._first = int(self.day[0])
        self._dense = None
        if np.all(np.diff(self.day) == 1):
            self._dense = self.f

    def at(self, mjd: float) -> float:
        d = int(math.floor(mjd))
        if self._dense is not None:
            k = d - self._first
            if 0 <= k < self._dense.size and math.isfinite(self._dense[k]):
                return float(self._dense[k])
        else:
            k = int(np.searchsorted(self.day, d))
            if k < self.day.size and self.day[k] == d and math.isfinite(self.f[k]):
                return float(self.f[k])
        raise ValueError(f"no F10.7 value for MJD {d} in the flux history "
                         f"(MJD {self.day[0]} to {self.day[-1]})")

    @staticmethod
    def constant(f107_sfu: float, mjd0: float, days: int) -> "FluxHistory":
        d = np.arange(int(math.floor(mjd0)) - 10, int(math.floor(mjd0)) + days + 10)
        return FluxHistory(d, np.full(d.size, float(f107_sfu)))


def simulate_pc(p: SimParams, flux: FluxHistory, seed: int = 0) -> SimResult:
    """TMLA section 4 PC-simulation model, closed loop with the on-board law (module docstring)."""
    rng = np.random.default_rng(seed)
    inc = math.radians(p.inclination_deg)
    a = osculating_to_mean_sma_at_node_m(p.sma_m, inc) if p.sma_is_osculating else p.sma_m
    mass = p.mass_kg
    ctrl = TmlaController(p.dlong_deg, p.gain, p.rate_gain, p.computed_gains, p.start_mode,
                          p.mode1_gain, p.max_delta_a_m, p.rate_time_unit_s)
    noise_deg = math.degrees(p.noise_sigma_m / rp.RE_TMLA_M)
    n = int(p.n_orbits)
    noises = rng.standard_normal(n) * noise_deg
    # DL and P as functions of a at the run's inclination: tabulate once, interpolate (smooth, 1e-12 rel.)
    a_grid = np.linspace(a - 300e3, a + 300e3, 6001)
    dl_grid = rp.dlong_deg(a_grid, 0.0, inc)
    pn_grid = rp.nodal_period_s(a_grid, 0.0, inc)
    lam = p.lon0_deg
    t = 0.0
    node_t = np.empty(n); node_lon = np.empty(n); node_err = np.full(n, np.nan)
    node_mode = np.empty(n, dtype=np.int8); node_a = np.empty(n)
    cr_lon = np.empty(2 * n); cr_t = np.empty(2 * n)
    maneuvers = []
    dv_total = 0.0
    ve = p.isp_s * G0_MPS2
    cd_a = p.cd * p.area_m2
    for j in range(n):
        mjd = p.epoch_mjd_utc + t / 86400.0
        f_true = flux.at(mjd) * p.flux_scale
        f_ctrl = flux.at(mjd - p.flux_delay_days) * p.flux_scale
        node_t[j] = t; node_lon[j] = lam; node_a[j] = a
        alt_km = (a - rp.RE_TMLA_M) / 1e3
        dec = ctrl.step(wrap_deg(lam + noises[j]), a, inc, f_ctrl, alt_km)
        node_mode[j] = dec.mode
        if math.isfinite(dec.grid_lon_deg):
            node_err[j] = math.radians(wrap_deg(lam - dec.grid_lon_deg)) * rp.RE_TMLA_M
        if dec.delta_a_m > 0.0:
            dv1, dv2 = hohmann_dv_mps(a, a + dec.delta_a_m)
            dv = dv1 + dv2
            m_after = mass * math.exp(-dv / ve)
            maneuvers.append({"orbit": j, "t_s": t, "mjd_utc": mjd, "mode": dec.mode,
                              "error_m": math.radians(dec.error_deg) * rp.RE_TMLA_M,
                              "gain": dec.gain, "delta_a_m": dec.delta_a_m, "dv1_mps": dv1, "dv2_mps": dv2,
                              "dv_mps": dv, "fuel_kg": mass - m_after, "mass_after_kg": m_after})
            mass = m_after
            dv_total += dv
            a += dec.delta_a_m
        rho = tmla_density_kgpm3((a - rp.RE_TMLA_M) / 1e3, f_true)
        da = decay_per_orbit_m(a, rho, p.cd, p.area_m2, mass) if cd_a > 0 else 0.0
        a_mid = a - 0.5 * da
        dl = float(np.interp(a_mid, a_grid, dl_grid))
        pn = float(np.interp(a_mid, a_grid, pn_grid))
        cr_lon[2 * j] = lam; cr_t[2 * j] = t
        cr_lon[2 * j + 1] = wrap_deg(lam + 180.0 - 0.5 * dl); cr_t[2 * j + 1] = t + 0.5 * pn
        lam = wrap_deg(lam - dl)
        a -= da
        t += pn
    asc = np.zeros(2 * n, dtype=bool); asc[0::2] = True
    ncov = min(int(p.n_crossings), 2 * n)
    cov = equator_coverage(cr_lon, p.swath_m, ncov, radius_m=rp.RE_TMLA_M)
    return SimResult("pc", asdict(p), node_t, node_lon, node_err, node_mode, node_a, cr_lon, cr_t, asc,
                     maneuvers, cov, dv_total, p.mass_kg - mass)


@dataclass
class NodeSignature:
    """Longitude-periodic part of the ascending-node longitude, δλ(λ) = Σₘ Aₘ cos mλ + Bₘ sin mλ (deg),
    m = 1..M: the m-daily tesseral signature of the geopotential on the node crossings. On a
    Sun-synchronous orbit every ascending node is at the same local time, so the short- and m-daily
    tesseral perturbations of the crossing are a function of the node's geographic longitude (and of the
    slowly varying a, e, i): adjacent tracks 5.6 km apart share it, so it does not open gaps — but the
    node sequence steps 23° a revolution and samples it as a ±0.3 km, ~15.6-orbit (one day) oscillation,
    close to the closed loop's own period with the eq. 14 gains (2π/√k_d ≈ 18 orbits at k_d ≈ 0.12). The
    controller subtracts it and controls the mean track (``simulate_numerical``)."""
    cos_deg: np.ndarray
    sin_deg: np.ndarray

    def correction_deg(self, lon_deg: float) -> float:
        m = np.arange(1, self.cos_deg.size + 1) * math.radians(lon_deg)
        return float(self.cos_deg @ np.cos(m) + self.sin_deg @ np.sin(m))


def fit_node_signature(node_lon_deg, dlong_deg: float, degree: int = 8) -> NodeSignature:
    """Least-squares fit of consecutive uncontrolled ascending-node longitudes (deg, ITRF):
    λⱼ = λ₀ − j·DLONG + c₁·j + c₂·j² (secular step error and drag) + Σₘ₌₁..M (Aₘ cos mλⱼ + Bₘ sin mλⱼ).
    Needs several days of nodes so the harmonics (λⱼ steps 23° per node) separate from the polynomial."""
    lon = np.asarray(node_lon_deg, float)
    j = np.arange(lon.size, dtype=float)
    resid = np.degrees(np.unwrap(np.radians(lon))) + j * dlong_deg          # ~ λ₀ + drift
    resid = resid - resid[0]
    ang = np.radians(lon)[:, None] * np.arange(1, degree + 1)[None, :]
    x = np.column_stack([np.ones_like(j), j, j * j, np.cos(ang), np.sin(ang)])
    if lon.size < x.shape[1] + 10:
        raise ValueError(f"node signature: {lon.size} nodes for {x.shape[1]} coefficients")
    coef, *_ = np.linalg.lstsq(x, resid, rcond=None)
    return NodeSignature(coef[3:3 + degree].copy(), coef[3 + degree:].copy())


class ItrfLongitude:
    """GCRF → ITRF longitude at many epochs from an hourly Earth-orientation grid (``ops.frames``):
    Q (rc2i) and W (polar motion) interpolated linearly element by element, the unwrapped Earth rotation
    angle linearly (it is linear in UT1; UT1−UTC varies by < 1 ms/day); M = W·R3(ERA)·Q as in
    ``EarthOrientation.gcrf_to_itrf`` (DEVELOPING.md: "Q and W vary slowly, ERA is linear in UT1").
    Agreement with ``ops.frames.transform_state``: printed by tests/test_tmla_sim.py (< 1 cm)."""

    def __init__(self, t0_tt_s: float, t1_tt_s: float, step_s: float = 3600.0):
        from ops import frames
        n = int(math.ceil((t1_tt_s - t0_tt_s) / step_s)) + 3
        self.t0 = t0_tt_s - step_s
        self.step = step_s
        grid = self.t0 + np.arange(n) * step_s
        eo = frames.earth_orientation(grid)
        self.q = eo.rc2i.reshape(n, 9)
        self.w = eo.rpom.reshape(n, 9)
        self.era = np.unwrap(eo.era_rad)
        self.n = n

    def matrix(self, t_tt_s: float) -> np.ndarray:
        x = (t_tt_s - self.t0) / self.step
        k = min(max(int(x), 0), self.n - 2)
        f = x - k
        q = (self.q[k] * (1 - f) + self.q[k + 1] * f).reshape(3, 3)
        w = (self.w[k] * (1 - f) + self.w[k + 1] * f).reshape(3, 3)
        era = self.era[k] * (1 - f) + self.era[k + 1] * f
        c, s_ = math.cos(era), math.sin(era)
        r3 = np.array([[c, s_, 0.0], [-s_, c, 0.0], [0.0, 0.0, 1.0]])
        return w @ r3 @ q

    def lon_deg(self, t_tt_s: float, r_gcrf_m) -> float:
        x, y, _ = self.matrix(t_tt_s) @ np.asarray(r_gcrf_m, float)
        return math.degrees(math.atan2(y, x))


def simulate_numerical(p: SimParams, flux: FluxHistory, seed: int = 0, force_model: dict | None = None,
                       space_weather=None, ltan_h: float = 6.0, argp_deg: float = 90.0,
                       max_step_s: float = 120.0, rtol: float = 1e-10, calibrate_orbits: int = 0) -> SimResult:
    """Closed loop with the numerical propagator (``ops.propagator``: N×N gravity, drag, Sun/Moon as
    ``force_model`` says, MODEL.json shape), TMLA section 5 (GMAS) procedure: stop at every ascending
    node of the Earth-fixed equator, measure the node longitude (ITRF) with noise, run the on-board law,
    and fly a raise as two tangential impulses — Δv₁ at this ascending node, Δv₂ at the next descending
    node (Hohmann a → a + Δa on the osculating-to-mean SMA at the node). The initial state: osculating
    SMA/e/i of ``p`` at the ascending node (argument of latitude 0, perigee ``argp_deg``), node at local
    time ``ltan_h`` (TMLA: 6 a.m.) from the geometric Sun in GCRF. The flux history feeds the
    controller's gains (delayed) and, for ``nrlmsise00`` drag, ``space_weather`` (an
    ``ops.spaceweather.SpaceWeatherSeries``; required then).

    ``p.lag_compensation`` / ``p.signature_days`` switch the two corrections of the module docstring
    (both on by default; off reproduces the uncorrected law).

    ``calibrate_orbits`` > 0: first adjust the initial SMA so that the uncontrolled node step over that
    many orbits equals DLONG (the GMAS procedure, needed when starting in mode 2). Burns change the mass
    (rocket equation, ``p.isp_s``)."""
    from ops import propagator as prop, sun, timescales
    from ops.elements import keplerian_to_cartesian

    rng = np.random.default_rng(seed)
    fm = prop.ForceModel.from_dict(force_model or {"gravity": {"model": "field", "degree": 8, "order": 8},
                                                   "drag": {"model": "harris_priester", "hp_n": 6},
                                                   "third_body": ["sun", "moon"]})
    lab = np.datetime64("1858-11-17", "ns") + np.timedelta64(int(round(p.epoch_mjd_utc * 86400e9)), "ns")
    t0 = float(timescales.utc_to_tt_s(np.array([lab]))[0])
    s = sun.sun_position_gcrf(np.array([t0]))[0]
    raan = math.atan2(s[1], s[0]) + math.radians(15.0 * (ltan_h - 12.0))
    inc = math.radians(p.inclination_deg)
    r0, v0 = keplerian_to_cartesian(p.sma_m, p.eccentricity, inc, raan, math.radians(argp_deg),
                                    -math.radians(argp_deg))
    r0 = np.asarray(r0, float).reshape(3); v0 = np.asarray(v0, float).reshape(3)
    sc = prop.Spacecraft(p.mass_kg, p.area_m2, p.cd, isp_s=p.isp_s)
    ctrl = TmlaController(p.dlong_deg, p.gain, p.rate_gain, p.computed_gains, p.start_mode,
                          p.mode1_gain, p.max_delta_a_m, p.rate_time_unit_s,
                          HOHMANN_LAG_FRACTION if p.lag_compensation else 0.0)
    noise_deg = math.degrees(p.noise_sigma_m / rp.RE_TMLA_M)
    n = int(p.n_orbits)
    noises = rng.standard_normal(n) * noise_deg
    p_guess = float(rp.nodal_period_s(p.sma_m, 0.0, inc))
    kw = dict(events=("ascending_node", "descending_node"), space_weather=space_weather,
              max_step_s=max_step_s, rtol=rtol)

    def next_events(t, r, v, mass, burns):
        sc.mass_kg = mass
        tr = prop.propagate(t, r, v, [t + 1.15 * p_guess], fm, sc, burns=burns, **kw)
        ev = [e for e in tr.events if e.t_tt_s > t + 60.0]
        desc = next(e for e in ev if e.kind == "descending_node")
        asc = next(e for e in ev if e.kind == "ascending_node" and e.t_tt_s > desc.t_tt_s)
        m = tr.burns[-1].mass_after_kg if tr.burns else mass
        return desc, asc, m

    itrf = ItrfLongitude(t0, t0 + (n + 3 * (calibrate_orbits + 2) + 3) * 1.05 * p_guess
                          + max(p.signature_days, 0.0) * 86400.0)

    def lon_alt(t, r, v):
        return itrf.lon_deg(t, r), float(np.linalg.norm(r)) - rp.RE_TMLA_M

    def first_node(r0, v0):
        tr = prop.propagate(t0, r0, v0, [t0 + 1.2 * p_guess], fm, sc, **kw)
        return next(e for e in tr.events if e.kind == "ascending_node")

    # GMAS procedure (TMLA section 5): "iterate on the initial osculating semimajor axis until the
    # longitude separation matches DLONG" — mean node step over ``calibrate_orbits`` uncontrolled
    # orbits, SMA corrected by (step − DLONG)/(dλ/da), three iterations (done when calibrate_orbits > 0)
    a0 = p.sma_m
    sens = float(rp.dlong_sensitivity_deg_per_m(a0, 0.0, inc))
    for _ in range(3 if calibrate_orbits > 0 else 0):
        r0, v0 = keplerian_to_cartesian(a0, p.eccentricity, inc, raan, math.radians(argp_deg), -math.radians(argp_deg))
        r0 = np.asarray(r0, float).reshape(3); v0 = np.asarray(v0, float).reshape(3)
        ev0 = first_node(r0, v0)
        tr = prop.propagate(ev0.t_tt_s, ev0.r_m, ev0.v_mps, [ev0.t_tt_s + (calibrate_orbits + 0.3) * p_guess],
                            fm, sc, **kw)
        nodes = [ev0] + [e for e in tr.events if e.kind == "ascending_node" and e.t_tt_s > ev0.t_tt_s + 60.0]
        lons = np.array([lon_alt(e.t_tt_s, e.r_m, e.v_mps)[0] for e in nodes])
        step = float(np.mean(-np.diff(np.unwrap(np.radians(lons))))) * 180.0 / math.pi
        a0 -= (step - p.dlong_deg) / sens
    r0, v0 = keplerian_to_cartesian(a0, p.eccentricity, inc, raan, math.radians(argp_deg), -math.radians(argp_deg))
    r0 = np.asarray(r0, float).reshape(3); v0 = np.asarray(v0, float).reshape(3)
    first = first_node(r0, v0)
    t, r, v, mass = first.t_tt_s, first.r_m, first.v_mps, p.mass_kg
    sig = None
    if p.signature_days > 0 and p.signature_degree > 0:
        tr = prop.propagate(t, r, v, [t + p.signature_days * 86400.0 + 0.3 * p_guess], fm, sc, **kw)
        ev = [first] + [e for e in tr.events if e.kind == "ascending_node" and e.t_tt_s > t + 60.0]
        sig = fit_node_signature(np.array([lon_alt(e.t_tt_s, e.r_m, e.v_mps)[0] for e in ev]),
                                 p.dlong_deg, p.signature_degree)
    node_t = np.empty(n); node_lon = np.empty(n); node_err = np.full(n, np.nan)
    node_mode = np.empty(n, dtype=np.int8); node_a = np.empty(n)
    cr_lon = np.empty(2 * n); cr_t = np.empty(2 * n)
    maneuvers = []
    dv_total = 0.0
    t_start = t
    for j in range(n):
        lam, _ = lon_alt(t, r, v)
        a_osc = 1.0 / (2.0 / np.linalg.norm(r) - float(v @ v) / rp.MU_M3PS2)
        a = osculating_to_mean_sma_at_node_m(a_osc, inc)
        mjd = p.epoch_mjd_utc + (t - t0) / 86400.0
        f_ctrl = flux.at(mjd - p.flux_delay_days) * p.flux_scale
        node_t[j] = t - t_start; node_lon[j] = lam; node_a[j] = a
        lam_meas = wrap_deg(lam + noises[j])
        if sig is not None:         # the controller sees the node longitude without its tesseral signature
            lam_meas = wrap_deg(lam_meas - sig.correction_deg(lam_meas))
        dec = ctrl.step(lam_meas, a, inc, f_ctrl, (a - rp.RE_TMLA_M) / 1e3)
        node_mode[j] = dec.mode
        if math.isfinite(dec.grid_lon_deg):
            node_err[j] = math.radians(wrap_deg(lam - dec.grid_lon_deg)) * rp.RE_TMLA_M
        burns = []
        if dec.delta_a_m > 0.0:
            dv1, dv2 = hohmann_dv_mps(a, a + dec.delta_a_m)
            burns = [prop.ImpulsiveBurn(t, (0.0, dv1, 0.0)),
                     prop.ImpulsiveBurn.at_event("descending_node", 1, (0.0, dv2, 0.0))]
        m_before = mass
        desc, asc, mass = next_events(t, r, v, mass, burns)
        if burns:
            dv = dv1 + dv2
            dv_total += dv
            maneuvers.append({"orbit": j, "t_s": t - t_start, "mjd_utc": mjd, "mode": dec.mode,
                              "error_m": math.radians(dec.error_deg) * rp.RE_TMLA_M, "gain": dec.gain,
                              "delta_a_m": dec.delta_a_m, "dv1_mps": dv1, "dv2_mps": dv2, "dv_mps": dv,
                              "fuel_kg": m_before - mass, "mass_after_kg": mass})
        cr_lon[2 * j] = lam; cr_t[2 * j] = t - t_start
        cr_lon[2 * j + 1] = lon_alt(desc.t_tt_s, desc.r_m, desc.v_mps)[0]; cr_t[2 * j + 1] = desc.t_tt_s - t_start
        t, r, v = asc.t_tt_s, asc.r_m, asc.v_mps
    asc_mask = np.zeros(2 * n, dtype=bool); asc_mask[0::2] = True
    ncov = min(int(p.n_crossings), 2 * n)
    cov = equator_coverage(cr_lon, p.swath_m, ncov, radius_m=rp.RE_TMLA_M)
    return SimResult("numerical", asdict(p), node_t, node_lon, node_err, node_mode, node_a, cr_lon, cr_t,
                     asc_mask, maneuvers, cov, dv_total, p.mass_kg - mass)
