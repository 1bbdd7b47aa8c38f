"""Numerical orbit propagator: selectable force model, DOP853, dense output, events, impulsive burns.

Equations of motion in GCRF: r'' = a_grav + a_3body + a_drag + a_srp + a_tides, with

- gravity (``ops.gravity``): two-body, J2, or a spherical-harmonic field N×M evaluated in ITRF at
  r_ITRF = W · R3(ERA) · Q · r_GCRF (IERS 2010 ch. 5, ``ops.frames``); Q (GCRF→CIRS) is tabulated hourly
  and interpolated with 4-point Lagrange, W (polar motion) linearly, ERA (unwrapped) with 4-point
  Lagrange — ERA is linear in UT1 and the others vary slowly, so the interpolated matrix matches
  ``ops.frames`` to ~1e-12 rad (< 10 µm at orbit radius);
- Sun and Moon point masses (``ops.thirdbody``: ERFA epv00/moon98 on a 1800 s grid, 8-point Lagrange),
  indirect term included;
- drag (``ops.atmosphere``) with the co-rotating atmosphere, v_rel = v - ω⊕ × r, ω⊕ along the CIP.
- solar radiation pressure (``ops.srp``: cannonball, conical Earth shadow, C_R from ``Spacecraft.cr``)
  and solid Earth tides (``ops.tides``: IERS 2010 eq. 6.6 step 1, degree 2, Sun and Moon), optional;
- an empirical along-track acceleration, constant in magnitude along the GCRF velocity
  (``Spacecraft.along_accel_mps2``, estimated by the fit when asked: what the force model misses along
  the track — attitude-dependent radiation pressure on a box-wing spacecraft, albedo, thermal — as
  the constant along-track term of empirical-acceleration orbit determination; 0 = off). It is Orekit's
  ``ParametricAcceleration`` along the TNW frame's T axis with a degree-0 ``PolynomialAccelerationModel``.

Integrator: Dormand-Prince 8(5,3) (Hairer, Nørsett & Wanner, *Solving ODEs I*, sect. II.10; the
coefficients are scipy's ``dop853_coefficients``) compiled with numba (fast path), and scipy
``solve_ivp(method="DOP853", dense_output=True)`` as the plain reference path (``integrator="scipy"``).
The error norm uses a per-vector scale (rtol·|r| + atol for the three position components,
rtol·|v| + atol for velocity) so a crossing of z = 0 does not force tiny steps.

Dense output: DOP853's own 7th-order continuous extension (3 extra stages per step, Hairer's
``contd8``; the same polynomial as scipy's ``Dop853DenseOutput``) for position and velocity.

Events: sign changes of g at step nodes, then Illinois/secant root finding on the dense output to
|Δt| < 1e-7 s (the float64 resolution of t_tt_s in the 2020s). Built-in kinds: ``"ascending_node"``/``"descending_node"`` (z of the ITRF position by
default — the Earth-fixed equator ground tracks use; ``("ascending_node", "GCRF")`` for the GCRF
equator), ``"periapsis"``/``"apoapsis"`` (r·v = 0), ``("argument_of_latitude", deg)`` (osculating
u in GCRF), or a callable ``g(t_tt_s, r_m, v_mps) -> float`` (roots where g changes sign, either way).

Burns: impulsive Δv in RTN (R = r/|r|, N = r×v/|r×v|, T = N×R) at an epoch or at the n-th occurrence of
an event (counted from the start of the propagation, 1 = first); with ``Spacecraft.isp_s`` the mass
drops by the rocket equation m1 = m0 exp(-|Δv|/(Isp g0)).

NRLMSISE-00: pymsis cannot be called inside compiled code, so the numba path writes the density as
ρ(t, x) = q(t) · ρ_HP(x) — the Harris-Priester shape carries the fast spatial variation and
q = ρ_MSIS/ρ_HP is tabulated every 60 s along a first pass (itself run with q fixed at its initial
value), with one vectorized pymsis call, and interpolated by a cubic (Catmull-Rom, C1: ``_qval``) in the
second, final pass — a linear interpolant's slope jumps at every sample, and the 120 s step cap puts a
jump in the middle of every step, in phase: 6.6 m over 20 days against 0.07 m now. The
first pass only places the table's samples, so it runs at a loose tolerance (rtol ≥ 1e-9, steps up to
600 s: ``_MSIS_PASS1_RTOL``, ``_MSIS_PASS1_MAX_STEP_S``): on the demo's 20-day planning horizon that
moves the result by 0.003 mm after 1 day, 0.05 mm after 2 and 0.4 m after 20, 2-3 % of what one more
pass of the scheme itself would change (0.15 mm, 1.8 mm, 31 m) — tests/test_propagator_orekit.py. The
scipy path calls MSIS at every stage (exact); tests/test_propagator_orekit.py measures the difference
(0.002 % of the drag displacement over 3 h; 0.005 m of 685 m in a day at 590 km, F10.7 150, Ap 15).
MSIS geomagnetic mode: constant space weather (one daily Ap) runs the daily-Ap mode (switch 9 = 1, like
Orekit's NRLMSISE00), a series with 3-hour ap the 3-hour mode (switch 9 = −1) — :func:`_msis_daily_ap`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Sequence

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dc

from ops import atmosphere as atm
from ops import frames, gravity, srp, thirdbody, tides
from ops import timescales as ts

__all__ = ["ForceModel", "Spacecraft", "ImpulsiveBurn", "EventHit", "Trajectory", "propagate",
           "accelerations", "G0_MPS2"]

G0_MPS2 = 9.80665
_EO_STEP_S = 3600.0
_BG_STEP_S = 1800.0

# ----------------------------------------------------------------------------------------------
# Configuration objects
# ----------------------------------------------------------------------------------------------

_GRAVITY_KEYS = {"model", "file", "degree", "order", "j2", "re_m", "mu_m3ps2"}
_DRAG_KEYS = {"model", "hp_n", "f107_sfu", "density_kgpm3", "space_weather"}
_SW_KEYS = {"f107_sfu", "f107a_sfu", "ap"}
_TOP_KEYS = {"gravity", "drag", "third_body", "srp", "solid_tides"}
_SRP_KEYS = {"model"}
_TIDE_KEYS = {"model", "tide_system"}
SRP_MODELS = ("none", "cannonball")
TIDE_MODELS = ("none", "iers2010_step1")
GRAVITY_MODELS = ("two_body", "j2", "field")
DRAG_MODELS = ("none", "harris_priester", "tmla_exponential", "nrlmsise00", "constant")


def _check_keys(d: dict, allowed: set, where: str) -> None:
    if not isinstance(d, dict):
        raise ValueError(f"{where}: expected an object, got {type(d).__name__}")
    bad = sorted(set(d) - allowed)
    if bad:
        raise ValueError(f"unknown key {where + '.' if where else ''}{bad[0]} in the force model "
                         f"(valid: {', '.join(sorted(allowed))})")


@dataclass
class ForceModel:
    """Force model (MODEL.json of DESIGN.md). Defaults: EGM2008 20×20 field from the packaged
    ``EGM2008_20.gfc``, no drag, no third bodies; J2 model constants default to the gravity file's
    (EGM2008: μ = 3.986004415e14 m³/s², Re = 6378136.3 m, J2 = -√5·C̄20 = 1.0826261738522e-3)."""

    gravity_model: str = "field"
    gravity_file: str = gravity.DEFAULT_MODEL
    degree: int = 20
    order: int = 20
    j2: float | None = None
    re_m: float | None = None
    mu_m3ps2: float | None = None
    drag_model: str = "none"
    hp_n: float = 6.0
    f107_sfu: float = 150.0
    density_kgpm3: float = 1.0e-13
    space_weather: object = "warehouse"      # "warehouse" | {"f107_sfu", "f107a_sfu", "ap"}
    third_body: tuple = ()
    hp_height: str = "geodetic"              # not a MODEL.json key: "geocentric_ellipsoid" = Orekit's H-P height
    earth_rotation: str = "iers"             # not a MODEL.json key: "uniform" = the RGT design's ideal Earth (ops.rgt)
    srp_model: str = "none"                  # none | cannonball (ops.srp; C_R and area from Spacecraft)
    solid_tides: str = "none"                # none | iers2010_step1 (ops.tides, Sun and Moon)
    tide_system: str = "tide_free"           # of the gravity file: tide_free | zero_tide

    def __post_init__(self):
        if self.hp_height not in ("geodetic", "geocentric_ellipsoid"):
            raise ValueError("hp_height must be geodetic or geocentric_ellipsoid")
        if self.earth_rotation not in ("iers", "uniform"):
            raise ValueError("earth_rotation must be iers or uniform")
        if self.gravity_model not in GRAVITY_MODELS:
            raise ValueError(f"gravity.model {self.gravity_model!r}; valid: {', '.join(GRAVITY_MODELS)}")
        if self.drag_model not in DRAG_MODELS:
            raise ValueError(f"drag.model {self.drag_model!r}; valid: {', '.join(DRAG_MODELS)}")
        self.third_body = tuple(str(b).lower() for b in self.third_body)
        for b in self.third_body:
            if b not in ("sun", "moon"):
                raise ValueError(f"third_body {b!r}; valid: sun, moon")
        if self.drag_model == "tmla_exponential" and int(round(self.f107_sfu)) not in atm.TMLA_FITS:
            raise ValueError("drag.f107_sfu must be 80 or 240 for tmla_exponential (seed 000 eqs. 12-13)")
        if isinstance(self.space_weather, dict):
            _check_keys(self.space_weather, _SW_KEYS, "drag.space_weather")
        elif self.space_weather not in ("warehouse", "constants"):
            raise ValueError("drag.space_weather must be \"warehouse\" or {\"f107_sfu\", \"f107a_sfu\", \"ap\"}")
        if self.srp_model not in SRP_MODELS:
            raise ValueError(f"srp.model {self.srp_model!r}; valid: {', '.join(SRP_MODELS)}")
        if self.solid_tides not in TIDE_MODELS:
            raise ValueError(f"solid_tides.model {self.solid_tides!r}; valid: {', '.join(TIDE_MODELS)}")
        if self.tide_system not in tides.TIDE_SYSTEMS:
            raise ValueError(f"solid_tides.tide_system {self.tide_system!r}; valid: {', '.join(tides.TIDE_SYSTEMS)}")
        if self.degree < 0 or self.order < 0 or self.order > self.degree:
            raise ValueError(f"gravity degree/order {self.degree}x{self.order} invalid (need 0 <= order <= degree)")

    @classmethod
    def from_dict(cls, d: dict) -> "ForceModel":
        """From a MODEL.json object (DESIGN.md CLI contract); unknown keys raise ValueError naming them."""
        _check_keys(d, _TOP_KEYS, "")
        g = d.get("gravity", {}) or {}
        dr = d.get("drag", {}) or {}
        _check_keys(g, _GRAVITY_KEYS, "gravity")
        _check_keys(dr, _DRAG_KEYS, "drag")
        kw = {}
        if "model" in g:
            kw["gravity_model"] = g["model"]
        if "file" in g:
            kw["gravity_file"] = g["file"]
        for k in ("degree", "order"):
            if k in g:
                kw[k] = int(g[k])
        if "degree" in g and "order" not in g:
            kw["order"] = int(g["degree"])
        for k in ("j2", "re_m", "mu_m3ps2"):
            if k in g:
                kw[k] = float(g[k])
        if "model" in dr:
            kw["drag_model"] = dr["model"]
        for k in ("hp_n", "f107_sfu", "density_kgpm3"):
            if k in dr:
                kw[k] = float(dr[k])
        if "space_weather" in dr:
            kw["space_weather"] = dr["space_weather"]
        tb = d.get("third_body", [])
        if isinstance(tb, str):
            tb = [tb]
        kw["third_body"] = tuple(tb)
        sr = d.get("srp", {}) or {}
        ti = d.get("solid_tides", {}) or {}
        _check_keys(sr, _SRP_KEYS, "srp")
        _check_keys(ti, _TIDE_KEYS, "solid_tides")
        if "model" in sr:
            kw["srp_model"] = sr["model"]
        if "model" in ti:
            kw["solid_tides"] = ti["model"]
        if "tide_system" in ti:
            kw["tide_system"] = ti["tide_system"]
        return cls(**kw)

    @classmethod
    def from_mission(cls, cfg: dict) -> "ForceModel":
        """From the mission TOML ``[force_model]`` and ``[atmosphere]`` sections (pipeline.config)."""
        fm = cfg.get("force_model", {})
        at = cfg.get("atmosphere", {})
        sw = at.get("space_weather", "warehouse")
        if sw == "constants":
            sw = {"f107_sfu": at.get("f107_sfu", 150.0), "f107a_sfu": at.get("f107a_sfu", 150.0),
                  "ap": at.get("ap", 15.0)}
        return cls(gravity_model=fm.get("gravity_model", "field"),
                   gravity_file=fm.get("gravity_file", gravity.DEFAULT_MODEL),
                   degree=int(fm.get("degree", 20)), order=int(fm.get("order", fm.get("degree", 20))),
                   drag_model=fm.get("drag_model", "none"), hp_n=float(at.get("hp_n", 6.0)),
                   f107_sfu=float(at.get("f107_sfu", 150.0)),
                   density_kgpm3=float(at.get("density_kgpm3", 1e-13)), space_weather=sw,
                   third_body=tuple(fm.get("third_body", ())), srp_model=fm.get("srp", "none"),
                   solid_tides=fm.get("solid_tides", "none"), tide_system=fm.get("tide_system", "tide_free"))

    def to_dict(self) -> dict:
        g = {"model": self.gravity_model}
        if self.gravity_model == "field":
            g.update(file=self.gravity_file, degree=self.degree, order=self.order)
        for k in ("j2", "re_m", "mu_m3ps2"):
            if getattr(self, k) is not None:
                g[k] = getattr(self, k)
        dr = {"model": self.drag_model}
        if self.drag_model == "harris_priester":
            dr["hp_n"] = self.hp_n
        elif self.drag_model == "tmla_exponential":
            dr["f107_sfu"] = self.f107_sfu
        elif self.drag_model == "constant":
            dr["density_kgpm3"] = self.density_kgpm3
        elif self.drag_model == "nrlmsise00":
            dr["space_weather"] = self.space_weather
        out = {"gravity": g, "drag": dr, "third_body": list(self.third_body)}
        if self.srp_model != "none":
            out["srp"] = {"model": self.srp_model}
        if self.solid_tides != "none":
            out["solid_tides"] = {"model": self.solid_tides, "tide_system": self.tide_system}
        return out

    def field(self, epoch_tt_s: float | None = None) -> gravity.GravityField:
        """The gravity field used (file resolved as a path, then a packaged name; a name
        ``EGM2008_<N>.gfc`` not found resolves to the packaged EGM2008_20.gfc when degree ≤ 20 — its
        records are the same)."""
        name = self.gravity_file
        try:
            return gravity.load_gravity(name, self.degree, self.order, epoch_tt_s)
        except ValueError:
            if name.upper().startswith("EGM2008") and self.degree <= 20 and name != gravity.DEFAULT_MODEL:
                from pathlib import Path
                if not Path(name).exists():
                    return gravity.load_gravity(gravity.DEFAULT_MODEL, self.degree, self.order, epoch_tt_s)
            raise


@dataclass
class Spacecraft:
    """Mass [kg], drag reference area [m²], drag coefficient, drag scale factor (estimated by the fit),
    optional specific impulse [s] for burn mass bookkeeping, radiation-pressure coefficient C_R
    (estimated by the fit when the force model has SRP), SRP cross-section [m²] (None = area_m2) and
    the empirical along-track acceleration [m/s²] along the GCRF velocity (module docstring; 0 = off)."""

    mass_kg: float
    area_m2: float
    cd: float
    drag_scale: float = 1.0
    isp_s: float | None = None
    cr: float = 1.0
    srp_area_m2: float | None = None
    along_accel_mps2: float = 0.0

    def srp_k(self, mass_kg: float | None = None) -> float:
        """P☉·AU²·C_R·A/m [m³/s²] (ops.srp)."""
        a = self.area_m2 if self.srp_area_m2 is None else self.srp_area_m2
        return srp.srp_coefficient(self.cr, a, self.mass_kg if mass_kg is None else mass_kg)


@dataclass
class ImpulsiveBurn:
    """Impulsive Δv [m/s] in RTN at ``t_tt_s``, or at the ``n``-th occurrence of ``event`` (1 = first
    after the propagation start)."""

    t_tt_s: float | None
    dv_rtn_mps: tuple
    event: object = None
    n: int = 1

    @classmethod
    def at_event(cls, event, n: int = 1, dv_rtn_mps=(0.0, 0.0, 0.0)) -> "ImpulsiveBurn":
        if n < 1:
            raise ValueError("ImpulsiveBurn.at_event: n counts from 1")
        return cls(None, tuple(float(x) for x in dv_rtn_mps), event, int(n))


@dataclass
class EventHit:
    kind: str
    t_tt_s: float
    r_m: np.ndarray
    v_mps: np.ndarray


@dataclass
class BurnRecord:
    t_tt_s: float
    dv_rtn_mps: tuple
    dv_gcrf_mps: np.ndarray
    mass_before_kg: float
    mass_after_kg: float


@dataclass
class Trajectory:
    """Propagated states at the output epochs (GCRF, m, m/s, TT s), event hits, applied burns, and the
    dense output (``interpolate``) over the whole span."""

    t_tt_s: np.ndarray
    r_m: np.ndarray
    v_mps: np.ndarray
    events: list = field(default_factory=list)
    burns: list = field(default_factory=list)
    mass_kg: float = float("nan")
    n_steps: int = 0
    segments: list = field(default_factory=list, repr=False)
    notes: list = field(default_factory=list)   # e.g. which space-weather rows (observed/predicted) were used

    def interpolate(self, t_tt_s) -> tuple[np.ndarray, np.ndarray]:
        """Dense output at any epoch inside the propagated span: (N,3) r [m], v [m/s] GCRF."""
        t = np.atleast_1d(np.asarray(t_tt_s, dtype=float))
        r = np.empty((len(t), 3))
        v = np.empty((len(t), 3))
        for k, tk in enumerate(t):
            seg = _segment_for(self.segments, tk)
            r[k], v[k] = seg.state(tk)
        return r, v


# ----------------------------------------------------------------------------------------------
# Compiled force model
# ----------------------------------------------------------------------------------------------
# par:  0 mu, 1 re, 2 bc (Cd A/m * scale), 3 rho_const, 4 tmla_a, 5 tmla_b, 6 hp_n, 7 eo_t0, 8 eo_step,
#       9 bg_t0, 10 bg_step, 11 msis_scale, 12 gm_sun, 13 gm_moon, 14 msis_scale slope, 15 its t_ref,
#       16 SRP k = P☉ AU² C_R A/m (ops.srp), 17 permanent ΔC̄20 removed from the tides (ops.tides),
#       18 empirical along-track acceleration [m/s²] along the GCRF velocity (0 = off)
# ipar: 0 nmax, 1 mmax, 2 drag model, 3 sun, 4 moon, 5 n_eo, 6 n_bg, 7 two_body, 8 H-P height mode,
#       9 SRP on, 10 solid tides on

@njit(cache=True)
def _lag4(u, n):
    i0 = int(math.floor(u)) - 1
    if i0 < 0:
        i0 = 0
    if i0 > n - 4:
        i0 = n - 4
    x = u - i0
    w0 = -(x - 1.0) * (x - 2.0) * (x - 3.0) / 6.0
    w1 = x * (x - 2.0) * (x - 3.0) / 2.0
    w2 = -x * (x - 1.0) * (x - 3.0) / 2.0
    w3 = x * (x - 1.0) * (x - 2.0) / 6.0
    return i0, w0, w1, w2, w3


@njit(cache=True)
def _earth_matrix(t, par, ipar, eo_q, eo_w, eo_era, m, pole):
    """GCRF→ITRF matrix ``m`` (3,3) at TT t, and the CIP direction in GCRF ``pole`` (3,). Returns ω.
    ``m`` holds Q, then R3(era)·Q, then W·R3(era)·Q (no temporaries: this runs at every force call)."""
    n = ipar[5]
    u = (t - par[7]) / par[8]
    i0, w0, w1, w2, w3 = _lag4(u, n)
    for k in range(9):
        m[k // 3, k % 3] = w0 * eo_q[i0, k] + w1 * eo_q[i0 + 1, k] + w2 * eo_q[i0 + 2, k] + w3 * eo_q[i0 + 3, k]
    era = w0 * eo_era[i0] + w1 * eo_era[i0 + 1] + w2 * eo_era[i0 + 2] + w3 * eo_era[i0 + 3]
    om = w0 * eo_era[n + i0] + w1 * eo_era[n + i0 + 1] + w2 * eo_era[n + i0 + 2] + w3 * eo_era[n + i0 + 3]
    j = int(math.floor(u))
    if j < 0:
        j = 0
    if j > n - 2:
        j = n - 2
    f = u - j
    g = 1.0 - f
    wm0 = g * eo_w[j, 0] + f * eo_w[j + 1, 0]
    wm1 = g * eo_w[j, 1] + f * eo_w[j + 1, 1]
    wm2 = g * eo_w[j, 2] + f * eo_w[j + 1, 2]
    wm3 = g * eo_w[j, 3] + f * eo_w[j + 1, 3]
    wm4 = g * eo_w[j, 4] + f * eo_w[j + 1, 4]
    wm5 = g * eo_w[j, 5] + f * eo_w[j + 1, 5]
    wm6 = g * eo_w[j, 6] + f * eo_w[j + 1, 6]
    wm7 = g * eo_w[j, 7] + f * eo_w[j + 1, 7]
    wm8 = g * eo_w[j, 8] + f * eo_w[j + 1, 8]
    ce = math.cos(era)
    se = math.sin(era)
    pole[0] = m[2, 0]
    pole[1] = m[2, 1]
    pole[2] = m[2, 2]
    for c in range(3):
        q0 = m[0, c]
        q1 = m[1, c]
        r0 = ce * q0 + se * q1           # R3(era) @ Q, column c
        r1 = -se * q0 + ce * q1
        r2 = m[2, c]
        m[0, c] = wm0 * r0 + wm1 * r1 + wm2 * r2
        m[1, c] = wm3 * r0 + wm4 * r1 + wm5 * r2
        m[2, c] = wm6 * r0 + wm7 * r1 + wm8 * r2
    return om


_LAG8_INV_DEN = np.array([1.0 / np.prod([j - k for k in range(8) if k != j]) for j in range(8)])


@njit(cache=True)
def _bodies(t, par, ipar, bg, out):
    """Sun (out[0:3]) and Moon (out[3:6]) GCRF positions by 8-point Lagrange on the body grid."""
    n = ipar[6]
    u = (t - par[9]) / par[10]
    i0 = int(math.floor(u)) - 3
    if i0 < 0:
        i0 = 0
    if i0 > n - 8:
        i0 = n - 8
    x = u - i0
    for k in range(6):
        out[k] = 0.0
    # w_j = Π_{k≠j}(x-k) / Π_{k≠j}(j-k): prefix products p_j = Π_{k<j}, suffix s_j = Π_{k≥j} (from
    # k = 7 down), constant denominators; scalars, no temporaries (this runs at every force call)
    s8 = 1.0
    s7 = s8 * (x - 7.0)
    s6 = s7 * (x - 6.0)
    s5 = s6 * (x - 5.0)
    s4 = s5 * (x - 4.0)
    s3 = s4 * (x - 3.0)
    s2 = s3 * (x - 2.0)
    s1 = s2 * (x - 1.0)
    suf = (s1, s2, s3, s4, s5, s6, s7, s8)       # suf[j] = Π_{k>j}(x-k): a tuple, not an array
    p = 1.0
    for j in range(8):
        w = p * suf[j] * _LAG8_INV_DEN[j]
        for k in range(6):
            out[k] += w * bg[i0 + j, k]
        p = p * (x - j)


@njit(cache=True)
def _tb(rx, ry, rz, sx, sy, sz, gm, a):
    dx = sx - rx
    dy = sy - ry
    dz = sz - rz
    d2 = dx * dx + dy * dy + dz * dz
    s2 = sx * sx + sy * sy + sz * sz
    d3 = d2 * math.sqrt(d2)
    s3 = s2 * math.sqrt(s2)
    a[0] += gm * (dx / d3 - sx / s3)
    a[1] += gm * (dy / d3 - sy / s3)
    a[2] += gm * (dz / d3 - sz / s3)


@njit(cache=True)
def _qval(t, par, qtab):
    """ρ_MSIS/ρ_HP: the constant par[11], or the table qtab (t0 par[14], signed step par[15]) by the
    cubic Catmull-Rom interpolant (uniform grid; the tangent at a sample is the centred difference of its
    neighbours, and beyond either end of the table the samples continue linearly). It is C1 in t: the
    drag term carries no kinks in its slope at the samples. A linear interpolant's slope jumps at every
    sample, and with 120 s steps on the 60 s grid every step straddles one, in phase, all the way: 6.6 m
    over the demo's 20-day horizon, against 0.5 m on steps that do not fall in phase (module doc)."""
    n = len(qtab)
    if n < 2:
        return par[11]
    u = (t - par[14]) / par[15]
    i = int(math.floor(u))
    if i < 0:
        i = 0
    if i > n - 2:
        i = n - 2
    f = u - i
    p1 = qtab[i]
    p2 = qtab[i + 1]
    p0 = qtab[i - 1] if i > 0 else 2.0 * p1 - p2
    p3 = qtab[i + 2] if i + 2 < n else 2.0 * p2 - p1
    return p1 + 0.5 * f * ((p2 - p0) + f * ((2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3)
                                            + f * (3.0 * (p1 - p2) + p3 - p0)))


@njit(cache=True)
def _itrf_hp_many(tq, r, par, ipar, eo_q, eo_w, eo_era, bg, hp_tab, r_itrf, rho_hp):
    """Earth-fixed positions and Harris-Priester densities at many epochs (for the MSIS ratio table)."""
    m = np.empty((3, 3))
    pole = np.empty(3)
    sm = np.empty(6)
    for k in range(len(tq)):
        _earth_matrix(tq[k], par, ipar, eo_q, eo_w, eo_era, m, pole)
        _bodies(tq[k], par, ipar, bg, sm)
        for a in range(3):
            r_itrf[k, a] = m[a, 0] * r[k, 0] + m[a, 1] * r[k, 1] + m[a, 2] * r[k, 2]
        sx = m[0, 0] * sm[0] + m[0, 1] * sm[1] + m[0, 2] * sm[2]
        sy = m[1, 0] * sm[0] + m[1, 1] * sm[1] + m[1, 2] * sm[2]
        sz = m[2, 0] * sm[0] + m[2, 1] * sm[1] + m[2, 2] * sm[2]
        rho_hp[k] = atm.hp_density(r_itrf[k, 0], r_itrf[k, 1], r_itrf[k, 2], sx, sy, sz, par[6], hp_tab, ipar[8])


@njit(cache=True)
def _accel(t, y, out, m, wk, par, ipar, c, s, eo_q, eo_w, eo_era, bg, hp_tab, gtab, vw, qtab):
    """Total acceleration [m/s²] GCRF at TT t for state y (6,) [m, m/s]; writes out (3,). ``m`` (3,3)
    and ``wk`` (≥ 18,) are scratch (the Earth matrix; the CIP, ITRF acceleration, Sun/Moon and total
    acceleration), given by the caller so that a force call allocates nothing (:func:`_scratch`)."""
    rx, ry, rz = y[0], y[1], y[2]
    if (ipar[7] == 1 and ipar[2] == 0 and ipar[3] == 0 and ipar[4] == 0 and ipar[9] == 0 and ipar[10] == 0
            and par[18] == 0.0):
        r2 = rx * rx + ry * ry + rz * rz
        r3 = r2 * math.sqrt(r2)
        out[0] = -par[0] * rx / r3
        out[1] = -par[0] * ry / r3
        out[2] = -par[0] * rz / r3
        return
    pole = wk[0:3]
    om = _earth_matrix(t, par, ipar, eo_q, eo_w, eo_era, m, pole)
    xe = m[0, 0] * rx + m[0, 1] * ry + m[0, 2] * rz
    ye = m[1, 0] * rx + m[1, 1] * ry + m[1, 2] * rz
    ze = m[2, 0] * rx + m[2, 1] * ry + m[2, 2] * rz
    ae = wk[3:6]
    if ipar[7] == 1:
        r2 = xe * xe + ye * ye + ze * ze
        r3 = r2 * math.sqrt(r2)
        ae[0] = -par[0] * xe / r3
        ae[1] = -par[0] * ye / r3
        ae[2] = -par[0] * ze / r3
    else:
        gravity.accel_field_tab(xe, ye, ze, par[0], par[1], c, s, ipar[0], ipar[1], gtab, vw, ae)
    sm = wk[6:12]
    need_bodies = ipar[3] == 1 or ipar[4] == 1 or ipar[2] == atm.DRAG_HP or ipar[2] == atm.DRAG_MSIS
    if need_bodies or ipar[9] == 1 or ipar[10] == 1:
        _bodies(t, par, ipar, bg, sm)
    if ipar[10] == 1:
        _tides_itrf(xe, ye, ze, m, sm, par, ae)
    a = wk[12:15]
    for k in range(3):
        a[k] = m[0, k] * ae[0] + m[1, k] * ae[1] + m[2, k] * ae[2]
    if ipar[9] == 1:
        srp.srp_accel(rx, ry, rz, sm[0], sm[1], sm[2], par[16], a)
    if ipar[3] == 1:
        _tb(rx, ry, rz, sm[0], sm[1], sm[2], par[12], a)
    if ipar[4] == 1:
        _tb(rx, ry, rz, sm[3], sm[4], sm[5], par[13], a)
    dm = ipar[2]
    if dm != 0:
        rho = 0.0
        if dm == atm.DRAG_HP or dm == atm.DRAG_MSIS:
            sx = m[0, 0] * sm[0] + m[0, 1] * sm[1] + m[0, 2] * sm[2]
            sy = m[1, 0] * sm[0] + m[1, 1] * sm[1] + m[1, 2] * sm[2]
            sz = m[2, 0] * sm[0] + m[2, 1] * sm[1] + m[2, 2] * sm[2]
            rho = atm.hp_density(xe, ye, ze, sx, sy, sz, par[6], hp_tab, ipar[8])
            if dm == atm.DRAG_MSIS:
                rho *= _qval(t, par, qtab)
        elif dm == atm.DRAG_TMLA:
            rho = atm.tmla_density(xe, ye, ze, par[4], par[5])
        elif dm == atm.DRAG_CONST:
            rho = par[3]
        wx = om * pole[0]
        wy = om * pole[1]
        wz = om * pole[2]
        vx = y[3] - (wy * rz - wz * ry)
        vy = y[4] - (wz * rx - wx * rz)
        vz = y[5] - (wx * ry - wy * rx)
        atm.drag_accel(rho, vx, vy, vz, par[2], a)
    if par[18] != 0.0:
        vn = math.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
        a[0] += par[18] * y[3] / vn
        a[1] += par[18] * y[4] / vn
        a[2] += par[18] * y[5] / vn
    out[0] = a[0]
    out[1] = a[1]
    out[2] = a[2]


@njit(cache=True)
def _tides_itrf(xe, ye, ze, m, sm, par, ae):
    """Solid-tide acceleration (ops.tides) added to the ITRF acceleration ``ae``: Sun/Moon to ITRF."""
    s_e = np.empty(3)
    m_e = np.empty(3)
    for k in range(3):
        s_e[k] = m[k, 0] * sm[0] + m[k, 1] * sm[1] + m[k, 2] * sm[2]
        m_e[k] = m[k, 0] * sm[3] + m[k, 1] * sm[4] + m[k, 2] * sm[5]
    tides.tide_accel_itrf(xe, ye, ze, s_e, m_e, par[0], par[1], par[12], par[13], par[17], ae)


@njit(cache=True)
def _scratch():
    """The scratch arrays of :func:`_accel`: (m (3,3), wk (18,))."""
    return np.empty((3, 3)), np.empty(18)


@njit(cache=True)
def _deriv(t, y, f, m, wk, par, ipar, c, s, eo_q, eo_w, eo_era, bg, hp_tab, gtab, vw, qtab):
    a = wk[15:18]
    _accel(t, y, a, m, wk, par, ipar, c, s, eo_q, eo_w, eo_era, bg, hp_tab, gtab, vw, qtab)
    f[0] = y[3]
    f[1] = y[4]
    f[2] = y[5]
    f[3] = a[0]
    f[4] = a[1]
    f[5] = a[2]


_A = np.ascontiguousarray(_dc.A)          # (16,16): 12 stages + FSAL + 3 dense-output stages
_B = np.ascontiguousarray(_dc.B)
_C = np.ascontiguousarray(_dc.C)
_D = np.ascontiguousarray(_dc.D)          # (4,16) dense-output coefficients
_E3 = np.ascontiguousarray(_dc.E3)
_E5 = np.ascontiguousarray(_dc.E5)


@njit(cache=True)
def _dop853(t0, y0, t_end, h_init, rtol, atol, max_step, max_steps, A, B, C, E3, E5, D,
            par, ipar, c, s, eo_q, eo_w, eo_era, bg, hp_tab, gtab, vw, qtab):
    """DOP853 from t0 to t_end (either direction). Returns (ts, ys, fs, Fs, n, h_next, status):
    accepted nodes with state and derivative, the 7th-order dense-output polynomial of each step
    (Hairer's contd8, scipy's Dop853DenseOutput layout); status 0 reached t_end, 1 max_steps,
    2 step underflow."""
    ns = 12
    direction = 1.0 if t_end >= t0 else -1.0
    cap = 64
    ts_ = np.empty(cap)
    ys = np.empty((cap, 6))
    fs = np.empty((cap, 6))
    Fs = np.empty((cap, 7, 6))
    y = y0.copy()
    f = np.empty(6)
    m, wk = _scratch()                    # the force calls' scratch, once per integration
    _deriv(t0, y, f, m, wk, par, ipar, c, s, eo_q, eo_w, eo_era, bg, hp_tab, gtab, vw, qtab)
    ts_[0] = t0
    ys[0] = y
    fs[0] = f
    n = 1
    t = t0
    h = min(abs(h_init), max_step)
    K = np.empty((16, 6))
    ynew = np.empty(6)
    ytmp = np.empty(6)
    fnew = np.empty(6)
    status = 0
    steps = 0
    while direction * (t_end - t) > 1e-9:
        if steps >= max_steps:
            status = 1
            break
        if h > abs(t_end - t):
            h = abs(t_end - t)
        if h < 1e-6:
            status = 2
            break
        hs = h * direction
        for k in range(6):
            K[0, k] = f[k]
        for i in range(1, ns):
            for k in range(6):
                acc = 0.0
                for j in range(i):
                    acc += A[i, j] * K[j, k]
                ytmp[k] = y[k] + hs * acc
            _deriv(t + C[i] * hs, ytmp, K[i], m, wk, par, ipar, c, s, eo_q, eo_w, eo_era, bg, hp_tab, gtab, vw, qtab)
        for k in range(6):
            acc = 0.0
            for j in range(ns):
                acc += B[j] * K[j, k]
            ynew[k] = y[k] + hs * acc
        _deriv(t + hs, ynew, fnew, m, wk, par, ipar, c, s, eo_q, eo_w, eo_era, bg, hp_tab, gtab, vw, qtab)
        for k in range(6):
            K[ns, k] = fnew[k]
        rn = max(math.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2), math.sqrt(ynew[0] ** 2 + ynew[1] ** 2 + ynew[2] ** 2))
        vn = max(math.sqrt(y[3] ** 2 + y[4] ** 2 + y[5] ** 2), math.sqrt(ynew[3] ** 2 + ynew[4] ** 2 + ynew[5] ** 2))
        e5 = 0.0
        e3 = 0.0
        for k in range(6):
            sc = atol + rtol * (rn if k < 3 else vn)
            a5 = 0.0
            a3 = 0.0
            for j in range(ns + 1):
                a5 += E5[j] * K[j, k]
                a3 += E3[j] * K[j, k]
            e5 += (a5 / sc) ** 2
            e3 += (a3 / sc) ** 2
        if e5 == 0.0 and e3 == 0.0:
            err = 0.0
        else:
            err = h * e5 / math.sqrt((e5 + 0.01 * e3) * 6.0)
        if err < 1.0:
            if err == 0.0:
                fac = 10.0
            else:
                fac = min(10.0, 0.9 * err ** (-1.0 / 8.0))
            # dense output: three extra stages, then the 7 polynomial rows
            for i in range(ns + 1, 16):
                for k in range(6):
                    acc = 0.0
                    for j in range(i):
                        acc += A[i, j] * K[j, k]
                    ytmp[k] = y[k] + hs * acc
                _deriv(t + C[i] * hs, ytmp, K[i], m, wk, par, ipar, c, s, eo_q, eo_w, eo_era, bg, hp_tab, gtab, vw, qtab)
            if n >= cap:
                cap2 = cap * 2
                t2 = np.empty(cap2)
                y2 = np.empty((cap2, 6))
                f2 = np.empty((cap2, 6))
                F2 = np.empty((cap2, 7, 6))
                t2[:n] = ts_[:n]
                y2[:n] = ys[:n]
                f2[:n] = fs[:n]
                F2[:n] = Fs[:n]
                ts_, ys, fs, Fs, cap = t2, y2, f2, F2, cap2
            for k in range(6):
                dy = ynew[k] - y[k]
                Fs[n - 1, 0, k] = dy
                Fs[n - 1, 1, k] = hs * f[k] - dy
                Fs[n - 1, 2, k] = 2.0 * dy - hs * (fnew[k] + f[k])
                for r in range(4):
                    acc = 0.0
                    for j in range(16):
                        acc += D[r, j] * K[j, k]
                    Fs[n - 1, 3 + r, k] = hs * acc
            t = t + hs
            if direction * (t_end - t) < 1e-9:
                t = t_end
            for k in range(6):
                y[k] = ynew[k]
                f[k] = fnew[k]
            ts_[n] = t
            ys[n] = y
            fs[n] = f
            n += 1
            steps += 1
            h = min(h * fac, max_step)
        else:
            h = h * max(0.2, 0.9 * err ** (-1.0 / 8.0))
    return ts_[:n].copy(), ys[:n].copy(), fs[:n].copy(), Fs[:max(n - 1, 0)].copy(), n, h, status


@njit(cache=True)
def _dense7(t, t_old, t_new, y_old, F, out):
    """DOP853 continuous extension (order 7) on [t_old, t_new]: state (6,) at t into out."""
    h = t_new - t_old
    x = (t - t_old) / h
    for k in range(6):
        out[k] = 0.0
    for i in range(7):
        for k in range(6):
            out[k] += F[6 - i, k]
            if i % 2 == 0:
                out[k] *= x
            else:
                out[k] *= 1.0 - x
    for k in range(6):
        out[k] += y_old[k]


@njit(cache=True)
def _interp_many(tq, ts_, ys, Fs, out):
    """Dense output at sorted or unsorted query times inside [ts_[0], ts_[-1]] (either direction)."""
    n = len(ts_)
    asc = ts_[-1] >= ts_[0]
    tmp = np.empty(6)
    for q in range(len(tq)):
        t = tq[q]
        if asc:
            i = np.searchsorted(ts_, t) - 1
        else:
            i = n - 1 - np.searchsorted(ts_[::-1], t, side="left")
        if i < 0:
            i = 0
        if i > n - 2:
            i = n - 2
        if n == 1:
            for k in range(6):
                out[q, k] = ys[0, k]
            continue
        _dense7(t, ts_[i], ts_[i + 1], ys[i], Fs[i], tmp)
        for k in range(6):
            out[q, k] = tmp[k]


# event kinds for the compiled root finder
_EV_ZITRF, _EV_ZGCRF, _EV_RDOTV, _EV_ARGLAT = 0, 1, 2, 3


@njit(cache=True)
def _g_value(kind, t, st, arg, par, ipar, eo_q, eo_w, eo_era):
    if kind == _EV_ZITRF:
        m = np.empty((3, 3))
        pole = np.empty(3)
        _earth_matrix(t, par, ipar, eo_q, eo_w, eo_era, m, pole)
        return m[2, 0] * st[0] + m[2, 1] * st[1] + m[2, 2] * st[2]
    if kind == _EV_ZGCRF:
        return st[2]
    if kind == _EV_RDOTV:
        return st[0] * st[3] + st[1] * st[4] + st[2] * st[5]
    # argument of latitude: sin(u - u0) with u from the node vector n = z × h
    hx = st[1] * st[5] - st[2] * st[4]
    hy = st[2] * st[3] - st[0] * st[5]
    hz = st[0] * st[4] - st[1] * st[3]
    nx = -hy
    ny = hx
    nn = math.sqrt(nx * nx + ny * ny)
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    if nn == 0.0:
        return 0.0
    cu = (st[0] * nx + st[1] * ny) / nn
    mx = -hz * ny
    my = hz * nx
    mz = hx * ny - hy * nx
    su = (st[0] * mx + st[1] * my + st[2] * mz) / (hn * nn)
    u = math.atan2(su, cu)
    return math.sin(u - arg)


@njit(cache=True)
def _find_events(kind, arg, sense, ts_, ys, Fs, par, ipar, eo_q, eo_w, eo_era, tol_s):
    """Roots of g on the dense output: sign changes between step nodes with the wanted sense
    (+1 rising, -1 falling, 0 both), refined by the Illinois method to |Δt| < tol_s."""
    n = len(ts_)
    out = np.empty(max(n, 1))
    cnt = 0
    st = np.empty(6)
    g0 = _g_value(kind, ts_[0], ys[0], arg, par, ipar, eo_q, eo_w, eo_era)
    for i in range(n - 1):
        g1 = _g_value(kind, ts_[i + 1], ys[i + 1], arg, par, ipar, eo_q, eo_w, eo_era)
        rising = g0 < 0.0 and g1 >= 0.0
        falling = g0 > 0.0 and g1 <= 0.0
        ok = (sense >= 0 and rising) or (sense <= 0 and falling)
        if kind == _EV_ARGLAT and ok:
            # reject the sin(u-u0) sign change at u = u0 + 180°
            _dense7(0.5 * (ts_[i] + ts_[i + 1]), ts_[i], ts_[i + 1], ys[i], Fs[i], st)
            gm = _g_value(kind, 0.5 * (ts_[i] + ts_[i + 1]), st, arg + 0.5 * math.pi, par, ipar, eo_q, eo_w, eo_era)
            if gm > 0.0:  # sin(u - u0 - 90°) > 0 → u - u0 near 180°
                ok = False
        if ok:
            a, b = ts_[i], ts_[i + 1]
            ga, gb = g0, g1
            side = 0
            tr = b
            for _it in range(100):
                tr = (a * gb - b * ga) / (gb - ga)
                _dense7(tr, ts_[i], ts_[i + 1], ys[i], Fs[i], st)
                gr = _g_value(kind, tr, st, arg, par, ipar, eo_q, eo_w, eo_era)
                if gr * gb > 0.0:
                    b, gb = tr, gr
                    if side == -1:
                        ga *= 0.5
                    side = -1
                elif gr * ga > 0.0:
                    a, ga = tr, gr
                    if side == 1:
                        gb *= 0.5
                    side = 1
                else:
                    break
                if abs(b - a) < tol_s:
                    break
            out[cnt] = tr
            cnt += 1
        g0 = g1
    return out[:cnt].copy()


# ----------------------------------------------------------------------------------------------
# Context: everything the compiled code needs for one propagation
# ----------------------------------------------------------------------------------------------

@dataclass
class _Context:
    par: np.ndarray
    ipar: np.ndarray
    c: np.ndarray
    s: np.ndarray
    eo_q: np.ndarray
    eo_w: np.ndarray
    eo_era: np.ndarray
    bg: np.ndarray
    force: ForceModel
    gtab: np.ndarray = None
    vw: np.ndarray = None
    qtab: np.ndarray = field(default_factory=lambda: np.ones(1))
    sw: object = None
    srp_split: bool = True        # split arcs at the shadow-boundary kinks (_integrate_srp)

    def args(self):
        return (self.par, self.ipar, self.c, self.s, self.eo_q, self.eo_w, self.eo_era, self.bg,
                atm.HP_TAB, self.gtab, self.vw, self.qtab)

    def earth_matrix(self, t):
        m = np.empty((3, 3))
        pole = np.empty(3)
        om = _earth_matrix(float(t), self.par, self.ipar, self.eo_q, self.eo_w, self.eo_era, m, pole)
        return m, pole, om


_EO_CACHE: dict = {}
_EO_CACHE_MAX = 16


def _eo_tables(t0: float, ne: int, rotation: str):
    """The hourly Earth-orientation tables from TT ``t0`` (``ne`` nodes): GCRF→CIRS Q and polar motion W
    (rows of 9) and the unwrapped ERA with ω (``_earth_matrix``'s layout). The nodes are multiples of the
    hour, so propagations over the same span (an orbit fit's iterations and partials) share one table:
    cached, keyed by the grid and the EOP table in use (a different table is a different key)."""
    from ops import eop as _eop

    table = _eop.load_eop() if rotation != "uniform" else None
    key = (float(t0), int(ne), rotation, id(table))
    hit = _EO_CACHE.get(key)
    if hit is not None and hit[0] is table:
        return hit[1]
    tg = t0 + _EO_STEP_S * np.arange(ne)
    if rotation == "uniform":
        # the RGT design's ideal Earth (ops.rgt.UNIFORM_OMEGA_RADPS): rotation about a fixed pole at a
        # constant rate, no precession-nutation or polar motion; "GCRF" is then that ideal inertial frame
        from ops.rgt import UNIFORM_OMEGA_RADPS
        eye = np.broadcast_to(np.eye(3), (ne, 3, 3)).copy()
        eo = SimpleNamespace(rc2i=eye, rpom=eye.copy())
        eo_era = np.concatenate([UNIFORM_OMEGA_RADPS * tg, np.full(ne, UNIFORM_OMEGA_RADPS)])
    else:
        eo = frames.earth_orientation(tg, table)
        era = np.unwrap(eo.era_rad)
        eo_era = np.concatenate([era, eo.omega_rad_s])
    out = (np.ascontiguousarray(eo.rc2i.reshape(ne, 9)), np.ascontiguousarray(eo.rpom.reshape(ne, 9)),
           np.ascontiguousarray(eo_era))
    if len(_EO_CACHE) >= _EO_CACHE_MAX:
        _EO_CACHE.pop(next(iter(_EO_CACHE)))
    _EO_CACHE[key] = (table, out)       # the table is held, so its id cannot be reused while cached
    return out


def _build_context(force: ForceModel, sc: Spacecraft, t_lo: float, t_hi: float, space_weather=None) -> _Context:
    par = np.zeros(19)
    ipar = np.zeros(11, dtype=np.int64)
    if force.gravity_model == "field":
        fld = force.field(0.5 * (t_lo + t_hi))
        c, s = np.ascontiguousarray(fld.c), np.ascontiguousarray(fld.s)
        mu = force.mu_m3ps2 or fld.mu_m3ps2
        re = force.re_m or fld.re_m
        ipar[0], ipar[1] = fld.degree, fld.order
    else:
        dflt = gravity.load_gravity(gravity.DEFAULT_MODEL, 2, 0)
        mu = force.mu_m3ps2 or dflt.mu_m3ps2
        re = force.re_m or dflt.re_m
        j2 = dflt.j2 if force.j2 is None else force.j2
        c = np.zeros((3, 3))
        s = np.zeros((3, 3))
        if force.gravity_model == "j2":
            c[2, 0] = -j2 / math.sqrt(5.0)
            ipar[0], ipar[1] = 2, 0
        else:
            ipar[7] = 1
    par[0], par[1] = mu, re
    par[2] = sc.cd * sc.area_m2 / sc.mass_kg * sc.drag_scale
    par[3] = force.density_kgpm3
    if force.drag_model == "tmla_exponential":
        par[4], par[5] = atm.TMLA_FITS[int(round(force.f107_sfu))]
    par[6] = force.hp_n
    par[11] = 1.0
    par[12], par[13] = thirdbody.GM_SUN_M3PS2, thirdbody.GM_MOON_M3PS2
    ipar[2] = {"none": 0, "harris_priester": atm.DRAG_HP, "tmla_exponential": atm.DRAG_TMLA,
               "constant": atm.DRAG_CONST, "nrlmsise00": atm.DRAG_MSIS}[force.drag_model]
    ipar[8] = 1 if force.hp_height == "geocentric_ellipsoid" else 0
    ipar[3] = 1 if "sun" in force.third_body else 0
    ipar[4] = 1 if "moon" in force.third_body else 0
    ipar[9] = 1 if force.srp_model == "cannonball" else 0
    par[16] = sc.srp_k() if ipar[9] else 0.0
    ipar[10] = 1 if force.solid_tides == "iers2010_step1" else 0
    par[17] = tides.permanent_dc20_norm() if force.tide_system == "zero_tide" else 0.0
    par[18] = float(sc.along_accel_mps2)
    # Earth orientation grid
    t0 = math.floor(t_lo / _EO_STEP_S) * _EO_STEP_S - 3 * _EO_STEP_S
    ne = int(math.ceil((t_hi - t0) / _EO_STEP_S)) + 4
    eo_q, eo_w, eo_era = _eo_tables(t0, ne, force.earth_rotation)
    par[7], par[8] = t0, _EO_STEP_S
    ipar[5] = ne
    # body grid
    bgr = thirdbody.BodyGrid.build(t_lo, t_hi, _BG_STEP_S)
    par[9], par[10] = bgr.t0_tt_s, bgr.step_s
    ipar[6] = len(bgr.sun_m)
    bg = np.ascontiguousarray(np.concatenate([bgr.sun_m, bgr.moon_m], axis=1))
    ctx = _Context(par, ipar, c, s, eo_q, eo_w, eo_era, bg, force)
    nmax = int(ipar[0])
    ctx.gtab = gravity.field_tables(nmax)
    ctx.vw = np.zeros((2, nmax + 2, nmax + 2))
    if force.drag_model == "nrlmsise00":
        ctx.sw = _resolve_space_weather(force, space_weather)
    return ctx


class _ConstSW:
    """Constant space weather from ``ForceModel.space_weather`` = {"f107_sfu", "f107a_sfu", "ap"}."""

    is_constant = True

    def __init__(self, f107, f107a, ap):
        self.v = (float(f107), float(f107a), float(ap))

    def at_mjd_utc(self, mjd):
        from types import SimpleNamespace
        f, fa, ap = self.v
        return SimpleNamespace(f107_prev_day_sfu=f, f107a_sfu=fa, ap_daily=ap, ap_3h=np.full(7, ap))


def _resolve_space_weather(force: ForceModel, space_weather):
    if space_weather is not None:
        return space_weather
    if isinstance(force.space_weather, dict):
        d = force.space_weather
        return _ConstSW(d.get("f107_sfu", 150.0), d.get("f107a_sfu", d.get("f107_sfu", 150.0)), d.get("ap", 15.0))
    raise ValueError("drag.model nrlmsise00 with space_weather \"warehouse\" needs a space-weather series "
                     "(pass space_weather=SpaceWeatherSeries, or give constants {\"f107_sfu\",\"f107a_sfu\",\"ap\"})")


def _msis_rho(ctx: _Context, t: float, r_gcrf: np.ndarray) -> tuple[float, float]:
    """(ρ_MSIS, ρ_HP) at one GCRF point; ρ_HP with the same Sun, for the in-step shape."""
    m, _pole, _om = ctx.earth_matrix(t)
    re_ = m @ r_gcrf
    sm = np.empty(6)
    _bodies(float(t), ctx.par, ctx.ipar, ctx.bg, sm)
    se = m @ sm[:3]
    rho_hp = atm.hp_density(re_[0], re_[1], re_[2], se[0], se[1], se[2], ctx.par[6], atm.HP_TAB, ctx.ipar[8])
    mjd = float(ts.mjd_from_labels(ts.tt_s_to_utc(np.array([t])))[0])
    v = ctx.sw.at_mjd_utc(mjd)
    ap = np.asarray(v.ap_3h, dtype=float)
    ap_in = np.array([ap[0]]) if _msis_daily_ap(ctx) else ap[None, :]
    rho = float(atm.nrlmsise00_density(np.array([t]), re_[None, :], v.f107_prev_day_sfu, v.f107a_sfu,
                                       ap_in)[0])
    return rho, rho_hp


def _msis_daily_ap(ctx: _Context) -> bool:
    """NRLMSISE-00 geomagnetic mode: constant space weather (one daily Ap, no 3-hour history) runs the
    daily-Ap mode (switch 9 = 1, as Orekit's NRLMSISE00 by default); a series with 3-hour ap runs the
    storm-time 3-hour ap mode (switch 9 = −1). With a steady Ap = 15 the 3-hour mode's density is ~4 %
    above the daily mode's at 600 km (the two modes are separate fits): 19 m of along-track in a day."""
    return bool(getattr(ctx.sw, "is_constant", False))


# ----------------------------------------------------------------------------------------------
# Segments and dense output
# ----------------------------------------------------------------------------------------------

@dataclass
class _Segment:
    """One continuous arc: step nodes (t, y, y'), the per-step dense polynomials ``Fs`` (numba path) or
    scipy's ``sol``; valid from ts[0] to ``t_stop`` (the last node unless cut at an event)."""

    ts: np.ndarray
    ys: np.ndarray
    fs: np.ndarray
    Fs: np.ndarray | None = None
    sol: object = None
    t_stop: float | None = None

    @property
    def t_start(self):
        return float(self.ts[0])

    @property
    def t_end(self):
        return float(self.ts[-1]) if self.t_stop is None else float(self.t_stop)

    def contains(self, t):
        lo, hi = min(self.t_start, self.t_end), max(self.t_start, self.t_end)
        return lo - 1e-9 <= t <= hi + 1e-9

    def states(self, tq) -> np.ndarray:
        tq = np.atleast_1d(np.asarray(tq, dtype=float))
        if self.sol is not None:
            return self.sol(tq).T
        out = np.empty((len(tq), 6))
        _interp_many(tq, self.ts, self.ys, self.Fs, out)
        return out

    def state(self, t):
        y = self.states([t])[0]
        return y[:3], y[3:]


def _segment_for(segments, t):
    for seg in reversed(segments):
        if seg.contains(t):
            return seg
    raise ValueError(f"epoch {t} TT s outside the propagated span")


# ----------------------------------------------------------------------------------------------
# Public API
# ----------------------------------------------------------------------------------------------

def _event_spec(ev):
    """(label, kind code or callable, arg, sense)."""
    frame = "ITRF"
    if isinstance(ev, tuple) and len(ev) == 2 and ev[0] in ("ascending_node", "descending_node"):
        ev, frame = ev[0], str(ev[1]).upper()
        if frame not in ("ITRF", "GCRF"):
            raise ValueError(f"node event frame {frame!r}: ITRF or GCRF")
    if callable(ev):
        return getattr(ev, "__name__", "custom"), ev, 0.0, 0
    if isinstance(ev, tuple) and len(ev) == 2 and ev[0] == "argument_of_latitude":
        return f"argument_of_latitude_{float(ev[1]):g}", _EV_ARGLAT, math.radians(float(ev[1])), 1
    code = _EV_ZITRF if frame == "ITRF" else _EV_ZGCRF
    table = {"ascending_node": (code, 1), "descending_node": (code, -1),
             "periapsis": (_EV_RDOTV, 1), "apoapsis": (_EV_RDOTV, -1)}
    if ev not in table:
        raise ValueError(f"unknown event {ev!r}; valid: ascending_node, descending_node, periapsis, apoapsis, "
                         "(\"argument_of_latitude\", deg), or a callable g(t_tt_s, r, v)")
    k, sense = table[ev]
    return ev, k, 0.0, sense


def _events_in(seg: _Segment, ctx: _Context, spec, tol_s=1e-7) -> np.ndarray:
    label, kind, arg, sense = spec
    if len(seg.ts) > 1 and seg.ts[-1] < seg.ts[0]:
        sense = -sense          # a backward arc meets a rising crossing as falling in node order
        spec = (label, kind, arg, sense)
    if seg.sol is not None or callable(kind):
        roots = _events_python(seg, ctx, spec, tol_s)
    else:
        roots = _find_events(kind, arg, sense, seg.ts, seg.ys, seg.Fs, ctx.par, ctx.ipar, ctx.eo_q, ctx.eo_w,
                             ctx.eo_era, tol_s)
    lo, hi = min(seg.t_start, seg.t_end), max(seg.t_start, seg.t_end)
    return roots[(roots >= lo - 1e-9) & (roots <= hi + 1e-9)] if len(roots) else roots


def _events_python(seg, ctx, spec, tol_s):
    from scipy.optimize import brentq

    label, kind, arg, sense = spec

    def g(t):
        y = seg.states([t])[0]
        if callable(kind):
            return float(kind(t, y[:3], y[3:]))
        return float(_g_value(kind, t, y, arg, ctx.par, ctx.ipar, ctx.eo_q, ctx.eo_w, ctx.eo_era))

    nodes = seg.ts
    gv = [g(t) for t in nodes]
    out = []
    for i in range(len(nodes) - 1):
        g0, g1 = gv[i], gv[i + 1]
        rising, falling = g0 < 0 <= g1, g0 > 0 >= g1
        if (sense >= 0 and rising) or (sense <= 0 and falling):
            if kind == _EV_ARGLAT:
                tm = 0.5 * (nodes[i] + nodes[i + 1])
                y = seg.states([tm])[0]
                if _g_value(kind, tm, y, arg + 0.5 * math.pi, ctx.par, ctx.ipar, ctx.eo_q, ctx.eo_w, ctx.eo_era) > 0:
                    continue
            a, b = sorted((nodes[i], nodes[i + 1]))
            out.append(brentq(g, a, b, xtol=tol_s, rtol=1e-15) if g0 != 0 else nodes[i])
    return np.array(out)


def _rtn_to_gcrf(r, v, dv_rtn):
    rh = r / np.linalg.norm(r)
    h = np.cross(r, v)
    nh = h / np.linalg.norm(h)
    th = np.cross(nh, rh)
    return dv_rtn[0] * rh + dv_rtn[1] * th + dv_rtn[2] * nh


_MSIS_GRID_S = 60.0
_MSIS_PASS1_RTOL = 1e-9          # the first MSIS pass only places the ratio table (module docstring)
_MSIS_PASS1_MAX_STEP_S = 600.0


def _msis_ratio_many(ctx: _Context, tq: np.ndarray, r_gcrf: np.ndarray) -> np.ndarray:
    """ρ_MSIS/ρ_HP at many GCRF points: one vectorized pymsis call, space weather per 3-hour interval."""
    n = len(tq)
    r_itrf = np.empty((n, 3))
    rho_hp = np.empty(n)
    _itrf_hp_many(tq, np.ascontiguousarray(r_gcrf), ctx.par, ctx.ipar, ctx.eo_q, ctx.eo_w, ctx.eo_era, ctx.bg,
                  atm.HP_TAB, r_itrf, rho_hp)
    mjd = ts.mjd_from_labels(ts.tt_s_to_utc(tq))
    key = np.floor(mjd * 8.0)
    f107 = np.empty(n)
    f107a = np.empty(n)
    ap = np.empty((n, 7))
    uk, first, inv = np.unique(key, return_index=True, return_inverse=True)
    for j, i0 in enumerate(first):
        v = ctx.sw.at_mjd_utc(float(mjd[i0]))
        sel = inv == j
        f107[sel], f107a[sel] = v.f107_prev_day_sfu, v.f107a_sfu
        ap[sel] = np.asarray(v.ap_3h, dtype=float)
    rho = atm.nrlmsise00_density(tq, r_itrf, f107, f107a, ap[:, 0] if _msis_daily_ap(ctx) else ap)
    return np.where(rho_hp > 0, rho / np.where(rho_hp > 0, rho_hp, 1.0), 0.0)


_SRP_CHUNK_S = 2700.0


def _shadow_kinks(ctx: _Context, seg: _Segment) -> np.ndarray:
    """Epochs in ``seg`` where the SRP shadow factor leaves 1 or reaches 0 (c = a + b or c = b − a,
    ops.srp): there the acceleration's time derivative jumps. g evaluated at the step nodes (vectorized),
    roots refined with Brent on the dense output to 1e-7 s."""
    from scipy.optimize import brentq

    sm = np.empty(6)

    def sun(t):
        _bodies(float(t), ctx.par, ctx.ipar, ctx.bg, sm)
        return sm[:3].copy()

    def g2(r, s_):
        d = s_ - r
        dn = np.linalg.norm(d, axis=-1)
        rn = np.linalg.norm(r, axis=-1)
        a = np.arcsin(srp.R_SUN_M / dn)
        b = np.arcsin(srp.R_EARTH_SHADOW_M / rn)
        c = np.arccos(np.clip(-np.sum(r * d, axis=-1) / (rn * dn), -1.0, 1.0))
        return np.stack([c - (a + b), c - (b - a)], axis=-1)

    ts_ = seg.ts
    S = np.array([sun(t) for t in ts_])
    G = g2(seg.ys[:, :3], S)
    out = []
    for j in range(2):
        sc = np.nonzero(np.sign(G[:-1, j]) != np.sign(G[1:, j]))[0]
        for i in sc:
            def g(t, j=j):
                return float(g2(seg.states([t])[0][:3], sun(t))[j])
            lo, hi = sorted((ts_[i], ts_[i + 1]))
            out.append(brentq(g, lo, hi, xtol=1e-7, rtol=1e-15))
    return np.array(out)


def _integrate_srp(ctx: _Context, t0, y0, t1, rtol, atol, max_step_s, integrator, h_init):
    """SRP on: integrate in chunks of ≤ 2700 s; where a chunk holds shadow-boundary kinks (found on its
    first integration), keep its steps up to the last node before the first kink and re-integrate from
    there with every kink as an arc end (the integrator lands exactly on it). A Runge-Kutta step across
    a kink would carry an error ~ Δ(da/dt)·h² into the velocity at every crossing — ~1 m of along-track
    error after a day at A/m = 0.01 m²/kg (tests/test_srp_tides_orekit.py)."""
    ctx.srp_split = False
    try:
        sgn = 1.0 if t1 >= t0 else -1.0
        segs = []
        t, y, h = float(t0), np.asarray(y0, float), h_init
        while (t1 - t) * sgn > 1e-9:
            stop = t + sgn * min(_SRP_CHUNK_S, abs(t1 - t))
            if abs(t1 - stop) < 60.0:
                stop = t1
            seg, h2 = _integrate(ctx, t, y, stop, rtol, atol, max_step_s, integrator, h)
            k = _shadow_kinks(ctx, seg)
            k = np.sort(k[((k - t) * sgn > 1e-3) & ((stop - k) * sgn > 1e-3)] * sgn) * sgn
            if k.size and seg.Fs is not None:
                j = int(np.sum((seg.ts - k[0]) * sgn < 0)) - 1          # last node before the first kink
                if j >= 1:
                    segs.append(_Segment(seg.ts[: j + 1], seg.ys[: j + 1], seg.fs[: j + 1], seg.Fs[:j]))
                    t, y = float(seg.ts[j]), seg.ys[j].copy()
                for tk in list(k) + [stop]:
                    seg, h2 = _integrate(ctx, t, y, float(tk), rtol, atol, max_step_s, integrator, h)
                    segs.append(seg)
                    t, y = seg.t_end, seg.ys[-1].copy()
            else:
                segs.append(seg)
                t, y = seg.t_end, seg.ys[-1].copy()
            h = h2
        if len(segs) == 1:
            return segs[0], h
        return _Segment(np.concatenate([segs[0].ts] + [g.ts[1:] for g in segs[1:]]),
                        np.concatenate([segs[0].ys] + [g.ys[1:] for g in segs[1:]]),
                        np.concatenate([segs[0].fs] + [g.fs[1:] for g in segs[1:]]),
                        np.concatenate([g.Fs for g in segs])), h
    finally:
        ctx.srp_split = True


def _integrate(ctx: _Context, t0, y0, t1, rtol, atol, max_step_s, integrator, h_init):
    """One continuous arc t0 → t1. Returns a _Segment and the next step size."""
    if ctx.ipar[9] == 1 and ctx.srp_split and integrator != "scipy":
        return _integrate_srp(ctx, t0, y0, t1, rtol, atol, max_step_s, integrator, h_init)
    args = ctx.args()
    if integrator == "numba_hp":
        integrator = "numba"
    elif integrator == "numba" and ctx.ipar[2] == atm.DRAG_MSIS:
        integrator = "numba_msis"
    if integrator == "scipy":
        from scipy.integrate import solve_ivp

        f6 = np.empty(6)
        m3, wk = _scratch()
        msis = ctx.ipar[2] == atm.DRAG_MSIS

        def fun(t, y):
            if msis:
                rho, rho_hp = _msis_rho(ctx, t, y[:3])
                ctx.par[11] = rho / rho_hp if rho_hp > 0 else 0.0
            _deriv(t, y, f6, m3, wk, *args)
            return f6.copy()

        sol = solve_ivp(fun, (t0, t1), y0, method="DOP853", rtol=rtol, atol=atol, dense_output=True,
                        max_step=max_step_s)
        if not sol.success:
            raise RuntimeError(f"scipy DOP853 failed: {sol.message}")
        fs = np.array([fun(t, y) for t, y in zip(sol.t, sol.y.T)])
        return _Segment(sol.t, sol.y.T.copy(), fs, None, sol.sol), h_init
    if integrator == "numba_msis":
        # pass 1: H-P shape scaled by the MSIS ratio at the start; pass 2: the ratio tabulated every
        # 60 s along pass 1 (one vectorized pymsis call), cubic interpolation (module docstring)
        rho0, hp0 = _msis_rho(ctx, float(t0), np.asarray(y0, float)[:3])
        ctx.par[11] = rho0 / hp0 if hp0 > 0 else 0.0
        ctx.qtab = np.ones(1)
        pred, _h = _integrate(ctx, t0, y0, t1, max(rtol, _MSIS_PASS1_RTOL), atol,
                              max(max_step_s, _MSIS_PASS1_MAX_STEP_S), "numba_hp", h_init)
        step = _MSIS_GRID_S if t1 >= t0 else -_MSIS_GRID_S
        nq = int(math.floor(abs(t1 - t0) / _MSIS_GRID_S)) + 2
        tg = t0 + step * np.arange(nq)
        tg_in = np.clip(tg, min(t0, t1), max(t0, t1))
        q = _msis_ratio_many(ctx, tg, pred.states(tg_in)[:, :3])
        ctx.qtab = np.ascontiguousarray(q)
        ctx.par[14], ctx.par[15] = float(t0), float(step)
        seg, h = _integrate(ctx, t0, y0, t1, rtol, atol, max_step_s, "numba_hp", h_init)
        ctx.qtab = np.ones(1)
        return seg, h
    tt, yy, ff, FF, n, h, status = _dop853(float(t0), np.asarray(y0, float), float(t1), h_init, rtol, atol,
                                           max_step_s, 50_000_000, _A, _B, _C, _E3, _E5, _D, *args)
    if status != 0:
        raise RuntimeError(f"DOP853 stopped (status {status}) at t = {tt[-1]} TT s")
    return _Segment(tt, yy, ff, FF), h


def _truncate(seg: _Segment, t_cut: float) -> _Segment:
    """End a segment at t_cut (inside it): keep the steps up to the one containing t_cut, whose
    polynomial stays valid on its sub-interval."""
    if seg.sol is not None:
        keep = (seg.ts - t_cut) * np.sign(seg.ts[-1] - seg.ts[0]) < 0
        k = int(keep.sum())
        return _Segment(seg.ts[: k + 1], seg.ys[: k + 1], seg.fs[: k + 1], None, seg.sol, t_cut)
    asc = seg.ts[-1] >= seg.ts[0]
    k = int(np.searchsorted(seg.ts, t_cut, side="left")) if asc else \
        int(len(seg.ts) - np.searchsorted(seg.ts[::-1], t_cut, side="right"))
    k = max(1, min(k, len(seg.ts) - 1))
    return _Segment(seg.ts[: k + 1], seg.ys[: k + 1], seg.fs[: k + 1], seg.Fs[:k], None, t_cut)


def propagate(t0_tt_s: float, r0_gcrf_m, v0_gcrf_mps, t_out_tt_s, force: ForceModel | None = None,
              spacecraft: Spacecraft | None = None, burns: Sequence[ImpulsiveBurn] = (),
              events: Sequence = (), space_weather=None, rtol: float = 1e-11,
              max_step_s: float = 120.0, atol: float = 1e-9, integrator: str = "numba") -> Trajectory:
    """Propagate a GCRF state from ``t0_tt_s`` to every epoch of ``t_out_tt_s`` (TT s since J2000;
    all on one side of t0, or both sides without burns) and return a :class:`Trajectory`.

    ``integrator``: ``"numba"`` (compiled DOP853 + quintic Hermite, default) or ``"scipy"`` (solve_ivp
    DOP853 with its own dense output, reference). Events are searched over the whole span; burns are
    applied in time order (outputs at a burn epoch show the post-burn state)."""
    force = force or ForceModel()
    spacecraft = spacecraft or Spacecraft(1000.0, 1.0, 2.2)
    t_out = np.atleast_1d(np.asarray(t_out_tt_s, dtype=float))
    t0 = float(t0_tt_s)
    y0 = np.concatenate([np.asarray(r0_gcrf_m, float).reshape(3), np.asarray(v0_gcrf_mps, float).reshape(3)])
    if integrator not in ("numba", "scipy"):
        raise ValueError("integrator must be 'numba' or 'scipy'")
    t_end_f = max(t_out.max(initial=t0), t0)
    t_end_b = min(t_out.min(initial=t0), t0)
    for b in burns:
        if b.t_tt_s is not None:
            t_end_f = max(t_end_f, b.t_tt_s)
            t_end_b = min(t_end_b, b.t_tt_s)
    if burns and t_end_b < t0:
        raise ValueError("burns need all output epochs after t0 (forward propagation)")
    ctx = _build_context(force, spacecraft, t_end_b, t_end_f, space_weather)
    mass = float(spacecraft.mass_kg)
    segments: list[_Segment] = []
    burn_records: list[BurnRecord] = []
    h = 10.0
    # backward arc (no burns)
    if t_end_b < t0:
        seg, _ = _integrate(ctx, t0, y0, t_end_b, rtol, atol, max_step_s, integrator, h)
        segments.append(seg)
    pending_epoch = sorted([b for b in burns if b.t_tt_s is not None], key=lambda b: b.t_tt_s)
    pending_event = [b for b in burns if b.t_tt_s is None]
    event_counts: dict = {}
    t, y = t0, y0.copy()
    chunk_s = 3 * 3600.0
    while t_end_f - t > 1e-9 or (pending_epoch and abs(pending_epoch[0].t_tt_s - t) < 1e-9):
        stop = t_end_f
        if pending_epoch:
            stop = min(stop, pending_epoch[0].t_tt_s)
        if pending_event:
            stop = min(stop, t + chunk_s)
        if stop - t > 1e-9:
            seg, h = _integrate(ctx, t, y, stop, rtol, atol, max_step_s, integrator, h)
        else:
            seg = None
        burn_now = None
        if seg is not None and pending_event:
            roots_by_key = {}
            for b in pending_event:
                spec = _event_spec(b.event)
                if spec[0] not in roots_by_key:
                    r_ = _events_in(seg, ctx, spec)
                    roots_by_key[spec[0]] = r_[r_ > t + 1e-6]
            best = None
            for b in pending_event:
                key = _event_spec(b.event)[0]
                roots = roots_by_key[key]
                seen = event_counts.get(key, 0)
                if seen + len(roots) >= b.n:
                    tb = float(roots[b.n - seen - 1])
                    if best is None or tb < best[0]:
                        best = (tb, b)
            t_lim = np.inf
            if best is not None:
                tb, burn_now = best
                t_lim = tb
                seg = _truncate(seg, tb)
                pending_event.remove(burn_now)
            for key, roots in roots_by_key.items():
                event_counts[key] = event_counts.get(key, 0) + int(np.sum(roots <= t_lim + 1e-9))
        if seg is not None:
            segments.append(seg)
            t_seg_end = seg.t_end
            r1, v1 = seg.state(t_seg_end)
            t, y = t_seg_end, np.concatenate([r1, v1])
        if burn_now is None and pending_epoch and abs(pending_epoch[0].t_tt_s - t) < 1e-9:
            burn_now = pending_epoch.pop(0)
        if burn_now is not None:
            dv = _rtn_to_gcrf(y[:3], y[3:], np.asarray(burn_now.dv_rtn_mps, float))
            m1 = mass
            if spacecraft.isp_s:
                m1 = mass * math.exp(-np.linalg.norm(dv) / (spacecraft.isp_s * G0_MPS2))
                ctx.par[2] = spacecraft.cd * spacecraft.area_m2 / m1 * spacecraft.drag_scale
                if ctx.ipar[9]:
                    ctx.par[16] = spacecraft.srp_k(m1)
            burn_records.append(BurnRecord(t, tuple(burn_now.dv_rtn_mps), dv, mass, m1))
            mass = m1
            y = y.copy()
            y[3:] += dv
            h = 10.0
    if pending_event:
        raise ValueError(f"{len(pending_event)} event burn(s) not reached before the end of the propagation")
    # outputs
    r_out = np.empty((len(t_out), 3))
    v_out = np.empty((len(t_out), 3))
    order = np.argsort(t_out, kind="stable")
    if segments:
        for seg in segments:
            lo, hi = min(seg.t_start, seg.t_end), max(seg.t_start, seg.t_end)
            sel = order[(t_out[order] >= lo - 1e-9) & (t_out[order] <= hi + 1e-9)]
            if len(sel):
                st = seg.states(t_out[sel])
                r_out[sel], v_out[sel] = st[:, :3], st[:, 3:]
    at_t0 = np.abs(t_out - t0) < 1e-12
    if at_t0.any() and not any(b.t_tt_s is not None and abs(b.t_tt_s - t0) < 1e-9 for b in burns):
        r_out[at_t0], v_out[at_t0] = y0[:3], y0[3:]
    hits: list[EventHit] = []
    for ev in events:
        spec = _event_spec(ev)
        for seg in segments:
            for tr in _events_in(seg, ctx, spec):
                r, v = seg.state(float(tr))
                hits.append(EventHit(spec[0], float(tr), r, v))
    hits.sort(key=lambda e: e.t_tt_s)
    # drop duplicates at segment joins
    uniq: list[EventHit] = []
    for e in hits:
        if uniq and uniq[-1].kind == e.kind and abs(uniq[-1].t_tt_s - e.t_tt_s) < 1e-6:
            continue
        uniq.append(e)
    nsteps = int(sum(len(s.ts) - 1 for s in segments))
    notes = []
    if ctx.sw is not None and hasattr(ctx.sw, "status_note"):
        notes.append(ctx.sw.status_note())
    return Trajectory(t_out, r_out, v_out, uniq, burn_records, mass, nsteps, segments, notes)


def accelerations(t_tt_s, r_gcrf_m, v_gcrf_mps, force: ForceModel | None = None,
                  spacecraft: Spacecraft | None = None, space_weather=None) -> np.ndarray:
    """Total acceleration [m/s²] (N,3) GCRF at N states (the same compiled model the propagator
    integrates; NRLMSISE-00 evaluated exactly at each point)."""
    force = force or ForceModel()
    spacecraft = spacecraft or Spacecraft(1000.0, 1.0, 2.2)
    t = np.atleast_1d(np.asarray(t_tt_s, dtype=float))
    r = np.atleast_2d(np.asarray(r_gcrf_m, dtype=float))
    v = np.atleast_2d(np.asarray(v_gcrf_mps, dtype=float))
    t = np.broadcast_to(t, (len(r),))
    ctx = _build_context(force, spacecraft, float(t.min()), float(t.max()), space_weather)
    out = np.empty((len(r), 3))
    a = np.empty(3)
    m3, wk = _scratch()
    args = ctx.args()
    for k in range(len(r)):
        if ctx.ipar[2] == atm.DRAG_MSIS:
            rho, rho_hp = _msis_rho(ctx, t[k], r[k])
            ctx.par[11] = rho / rho_hp if rho_hp > 0 else 0.0
        _accel(float(t[k]), np.concatenate([r[k], v[k]]), a, m3, wk, *args)
        out[k] = a
    return out
