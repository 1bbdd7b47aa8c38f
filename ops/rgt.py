"""Reference ground track (RGT) set of an exact-repeat orbit: design, sampling, and the cycle mapping.

A repeat mission (ICESat-2: 1387 revolutions in 91 nodal days) has ONE reference: the ground track of
a reference orbit that closes on itself in the Earth-fixed frame after N revolutions. It is cut into
RGTs 1..N, each from one ascending node to the next, time-tagged over one cycle; every later cycle
re-uses the set with its time tags shifted by whole cycles (``t + k·T``). The same set is what the laser
points at (roll) and what the orbit is maintained to (the ascending-node longitudes are the control
grid, TMLA control mode 2).

Design (:func:`solve_reference_orbit`): the initial state sits on the ITRF equator at RGT 1's node
longitude λ₁ and epoch t₁: ``r = ρ (cos λ₁, sin λ₁, 0)`` with the ITRF velocity ``(v_E, v_N, v_U)``.
The unknowns ``(ρ, v_E, v_N, v_U)`` are solved by Gauss-Newton on the closure at the Poincaré section
of the ascending node: the ITRF state at the N-th ascending node after t₁ minus the initial state
(5 non-zero equations, velocity weighted by ``VELOCITY_WEIGHT_S`` so that 1 mm/s counts as 1 m); the
cycle is the time of that crossing, T = t_N − t₁. The section, not a fixed epoch: at a fixed t₁ + T
the along-track drift (26 km per mm/s of v_N after ICESat-2's 91 days) and its curvature swamp every
Jacobian column, and the earlier fixed-epoch solver (T an unknown) stalled at 7.7 m / 7.9 mm/s; on the
section ICESat-2 closes to 1 mm in 6 iterations from the mean-element guess. The node longitude is held on the anchor and the
mean inclination on the design's: through one node the repeat orbits form a one-parameter family
(their inclination), along which the closure does not change, so one more equation picks the member. Each Jacobian by forward
differences of full propagations with the mission's gravity field without drag or third bodies, on the
ideal Earth (uniform rotation about a fixed pole: the dynamics that repeat in the Earth-fixed frame;
precession-nutation and the Sun and Moon do not repeat over a cycle and leave a floor of metres —
measured in the README). The first guess is the mean repeat orbit (TMLA eqs. 1-2 / Lee eq. 1: DLONG =
360°·D/N, J2 nodal period, frozen e and ω), converted to osculating with the J2 short-period terms;
the frozen e and ω are then those the closure itself requires (the fixed point of the long-period
e-vector motion). The system is one equation over-determined (the Jacobi integral holds in the
rotating frame); the closure reached is reported, never assumed, and :func:`closure_of` re-measures
it the other way (one propagation to the fixed epoch t₁ + T).

Units: SI, TT seconds since J2000.0, GCRF/ITRF metres and m/s; longitudes degrees east in [-180, 180).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ops import elements, geodesy, meanmodel

UNIFORM_OMEGA_RADPS = 7.292115146706979e-5   # Earth Rotation Angle rate (IERS 2010 eq. 5.15), rad/s
VELOCITY_WEIGHT_S = 1000.0       # closure weight of the velocity: 1 mm/s ↔ 1 m
FD_POS_M = 1.0                   # forward-difference steps of the Jacobian
FD_VEL_MPS = 1.0e-3


@dataclass
class ReferenceOrbit:
    """The exact-repeat reference orbit: the state on RGT 1's ascending node (ITRF and GCRF), the cycle
    length, and the closure reached (ITRF state after one cycle minus the initial state)."""

    t1_tt_s: float
    lon1_deg: float
    node_radius_m: float
    v_enu_mps: np.ndarray            # (3,) ITRF velocity east/north/up at the node
    cycle_s: float                   # T: N revolutions, D nodal days
    revs: int
    days: int
    closure_pos_m: float = np.nan    # |Δr_ITRF| after one cycle
    closure_vel_mps: float = np.nan  # |Δv_ITRF| after one cycle
    iterations: int = 0
    history: list = field(default_factory=list)

    @property
    def r_itrf_m(self) -> np.ndarray:
        lam = np.radians(self.lon1_deg)
        return self.node_radius_m * np.array([np.cos(lam), np.sin(lam), 0.0])

    @property
    def v_itrf_mps(self) -> np.ndarray:
        return _enu_basis(self.lon1_deg) @ self.v_enu_mps

    def state_inertial(self) -> tuple[np.ndarray, np.ndarray]:
        """The node state in the design's ideal inertial frame (:func:`fixed_to_inertial`)."""
        r, v = fixed_to_inertial(self.t1_tt_s, self.r_itrf_m[None], self.v_itrf_mps[None])
        return r[0], v[0]


def _rot(t_tt_s) -> np.ndarray:
    """(N,3,3) Earth-fixed ← ideal-inertial rotation R3(ω·t) of the design's ideal Earth."""
    th = UNIFORM_OMEGA_RADPS * np.atleast_1d(np.asarray(t_tt_s, float))
    c, s = np.cos(th), np.sin(th)
    m = np.zeros((th.size, 3, 3))
    m[:, 0, 0], m[:, 0, 1], m[:, 1, 0], m[:, 1, 1], m[:, 2, 2] = c, s, -s, c, 1.0
    return m


def fixed_to_inertial(t_tt_s, r_m, v_mps=None):
    """Ideal Earth-fixed (≡ ITRF coordinates) → the design's ideal inertial frame (uniform rotation
    ω = ``UNIFORM_OMEGA_RADPS`` about the fixed pole): r_I = Rᵀ r_F, v_I = Rᵀ (v_F + ω × r_F)."""
    m = _rot(t_tt_s)
    r = np.atleast_2d(r_m)
    ri = np.einsum("nji,nj->ni", m, r)
    if v_mps is None:
        return ri
    w = np.array([0.0, 0.0, UNIFORM_OMEGA_RADPS])
    vi = np.einsum("nji,nj->ni", m, np.atleast_2d(v_mps) + np.cross(w, r))
    return ri, vi


def inertial_to_fixed(t_tt_s, r_m, v_mps=None):
    """Inverse of :func:`fixed_to_inertial`."""
    m = _rot(t_tt_s)
    rf = np.einsum("nij,nj->ni", m, np.atleast_2d(r_m))
    if v_mps is None:
        return rf
    w = np.array([0.0, 0.0, UNIFORM_OMEGA_RADPS])
    vf = np.einsum("nij,nj->ni", m, np.atleast_2d(v_mps)) - np.cross(w, rf)
    return rf, vf


def _enu_basis(lon_deg: float) -> np.ndarray:
    """Columns: east, north, up unit vectors (ITRF) at a point of the equator at ``lon_deg``."""
    lam = np.radians(lon_deg)
    e = np.array([-np.sin(lam), np.cos(lam), 0.0])
    n = np.array([0.0, 0.0, 1.0])
    u = np.array([np.cos(lam), np.sin(lam), 0.0])
    return np.stack([e, n, u], axis=1)


def mean_repeat_guess(t1_tt_s: float, lon1_deg: float, revs: int, days: int, inclination_deg: float,
                      eccentricity: float, argp_deg: float) -> ReferenceOrbit:
    """First guess: the mean repeat orbit (DLONG = 360°·days/revs, ``ops.meanmodel.sma_for_dlong_m``,
    J2 secular rates) on its ascending node (u = 0) at t₁, made osculating with the J2 short-period
    terms (``ops.elements.mean_to_osculating``), the node put on λ₁ and the cycle T = revs·P_nodal."""
    i = np.radians(inclination_deg)
    w = np.radians(argp_deg)
    dl = 360.0 * days / revs
    a = meanmodel.sma_for_dlong_m(dl, i, eccentricity)
    # RAAN such that the node's Earth-fixed longitude is λ₁: rotate a trial node (RAAN 0) by the offset
    mean = elements.Nonsingular(a_m=a, ex=eccentricity * np.cos(w), ey=eccentricity * np.sin(w), i_rad=i,
                                raan_rad=0.0, u_rad=0.0)
    r, v = (np.asarray(x, float).reshape(3) for x in elements.mean_to_osculating(mean))
    ri, vi = inertial_to_fixed(t1_tt_s, r[None], v[None])
    lon0 = np.degrees(np.arctan2(ri[0, 1], ri[0, 0]))
    mean = elements.Nonsingular(a_m=a, ex=mean.ex, ey=mean.ey, i_rad=i,
                                raan_rad=np.radians(lon1_deg - lon0), u_rad=0.0)
    r, v = (np.asarray(x, float).reshape(3) for x in elements.mean_to_osculating(mean))
    ri, vi = inertial_to_fixed(t1_tt_s, r[None], v[None])
    enu = _enu_basis(lon1_deg).T @ vi[0]
    od, wd, md = elements.j2_secular_rates(a, eccentricity, i)
    period = 2.0 * np.pi / (md + wd)
    return ReferenceOrbit(float(t1_tt_s), float(lon1_deg), float(np.linalg.norm(ri[0])), enu,
                          float(revs * period), int(revs), int(days))


def _cartesian_closure(orbit: ReferenceOrbit, x: np.ndarray, propagate_fn) -> np.ndarray:
    """Closure residuals (6,) of the state x = (ρ, v_E, v_N, v_U, T) — node radius, ITRF node velocity,
    cycle — at the fixed epoch t₁ + T: ITRF position (m) and velocity (× ``VELOCITY_WEIGHT_S``) minus
    the initial ones. ``propagate_fn(t0, r0, v0, t_out) -> (r, v)`` in the ideal inertial frame."""
    r0, v0, rg, vg = _node_states(orbit, x)
    t1 = orbit.t1_tt_s
    r1, v1 = propagate_fn(t1, rg, vg, np.array([t1 + x[4]]))
    ri, vi = inertial_to_fixed(np.array([t1 + x[4]]), r1, v1)
    return np.concatenate([ri[0] - r0, (vi[0] - v0) * VELOCITY_WEIGHT_S])


def _node_state(lon_deg: float, x) -> tuple[np.ndarray, np.ndarray]:
    """ITRF position and velocity on the equator at ``lon_deg`` from x = (ρ, v_E, v_N, v_U, ...)."""
    lam = np.radians(lon_deg)
    return (float(x[0]) * np.array([np.cos(lam), np.sin(lam), 0.0]),
            _enu_basis(lon_deg) @ np.asarray(x[1:4], float))


def _node_states(orbit: ReferenceOrbit, x):
    """(r0, v0) ITRF and (rg, vg) ideal-inertial node state of x = (ρ, v_E, v_N, v_U, ...) at t₁."""
    r0, v0 = _node_state(orbit.lon1_deg, x)
    rg, vg = fixed_to_inertial(orbit.t1_tt_s, r0[None], v0[None])
    return r0, v0, rg[0], vg[0]


def _section_closure(orbit: ReferenceOrbit, x: np.ndarray, node_fn) -> tuple[np.ndarray, float]:
    """Residuals (6,) at the N-th ascending node (the Poincaré section z_ITRF = 0, ascending) of the node
    state x = (ρ, v_E, v_N, v_U): ITRF position (m; z is 0 there to the event root) and velocity (×
    ``VELOCITY_WEIGHT_S``) minus the initial ones, and the cycle T = t_N − t₁ that the crossing gives.
    ``node_fn(t0, r0, v0, t_near) -> (t, r, v)``: the inertial state at the ascending node nearest
    ``t_near`` (the design's ideal inertial frame)."""
    r0, v0, rg, vg = _node_states(orbit, x)
    t1 = orbit.t1_tt_s
    t_n, r1, v1 = node_fn(t1, rg, vg, t1 + orbit.cycle_s)
    ri, vi = inertial_to_fixed(np.array([t_n]), np.asarray(r1)[None], np.asarray(v1)[None])
    return np.concatenate([ri[0] - r0, (vi[0] - v0) * VELOCITY_WEIGHT_S]), float(t_n - t1)


def _mean_inclination_rad(orbit: ReferenceOrbit, x) -> float:
    """J2 first-order mean inclination (``ops.elements.osculating_to_mean``) of the node state x."""
    _, _, rg, vg = _node_states(orbit, x)
    return float(np.asarray(elements.osculating_to_mean(rg[None], vg[None]).i_rad).reshape(-1)[0])


def solve_reference_orbit(guess: ReferenceOrbit, node_fn, *, max_iterations: int = 8,
                          tol_pos_m: float = 0.01, tol_vel_mps: float = 1e-5, inclination_rad: float | None = None,
                          progress=None) -> ReferenceOrbit:
    """Gauss-Newton on the section closure (module docstring) from ``guess``, the node longitude held
    on the anchor: unknowns (ρ, v_E, v_N, v_U); residuals the five non-zero components of
    :func:`_section_closure` (metres, and mm/s counted as metres) and the mean inclination's offset
    from ``inclination_rad`` (default: the guess's) times ρ. That last row picks one member of the
    family of repeat orbits through the node: along the family the closure does not change (the
    smallest singular value of the closure rows alone is 9e-8 of the largest, the inclination
    direction). The Jacobian by forward differences (``FD_POS_M``, ``FD_VEL_MPS``), each step the
    least-squares solution, halved while it does not lower the residual. Stops when the closure is below
    ``tol_pos_m`` and ``tol_vel_mps`` or no longer improves. Returns the solved orbit with the closure
    reached and T from the crossing (never raises on a poor closure: the caller reports and judges it)."""
    say = progress or (lambda msg: None)
    x = np.array([guess.node_radius_m, *guess.v_enu_mps], float)
    steps = np.array([FD_POS_M, FD_VEL_MPS, FD_VEL_MPS, FD_VEL_MPS])
    scale = np.array([1.0, VELOCITY_WEIGHT_S, VELOCITY_WEIGHT_S, VELOCITY_WEIGHT_S])
    rows = [0, 1, 3, 4, 5]                       # z at the crossing is 0 by construction
    orbit = ReferenceOrbit(guess.t1_tt_s, guess.lon1_deg, x[0], x[1:4].copy(), guess.cycle_s, guess.revs, guess.days)
    i_target = _mean_inclination_rad(orbit, x) if inclination_rad is None else float(inclination_rad)

    def residuals(xx):
        res, T = _section_closure(orbit, xx, node_fn)
        return res, T, np.append(res[rows], xx[0] * (_mean_inclination_rad(orbit, xx) - i_target))

    res, T, f = residuals(x)
    orbit.cycle_s = T
    history = []
    it = 0
    for it in range(max_iterations + 1):
        dpos = float(np.linalg.norm(res[:3]))
        dvel = float(np.linalg.norm(res[3:]) / VELOCITY_WEIGHT_S)
        history.append((dpos, dvel))
        say(f"rgt design: iteration {it}: closure {dpos:.4g} m, {dvel * 1e3:.4g} mm/s at the "
            f"{guess.revs}th node, mean inclination {np.degrees(_mean_inclination_rad(orbit, x)):.6f}°, "
            f"T = {T:.6f} s; state {x.tolist()!r}")
        if (dpos < tol_pos_m and dvel < tol_vel_mps) or it == max_iterations:
            break
        J = np.zeros((f.size, 4))
        for k in range(4):
            xk = x.copy()
            xk[k] += steps[k]
            J[:, k] = (residuals(xk)[2] - f) / steps[k]
        dz = -np.linalg.lstsq(J / scale, f, rcond=None)[0]
        for _ in range(6):
            xn = x + dz / scale
            rn, tn, fn = residuals(xn)
            if float(fn @ fn) < float(f @ f):
                break
            dz = 0.5 * dz
        else:
            break                                  # no step lowers the residual: the least-squares floor
        x, res, T, f = xn, rn, tn, fn
        orbit.cycle_s = T
    return ReferenceOrbit(guess.t1_tt_s, guess.lon1_deg, float(x[0]), x[1:4].copy(), float(T), guess.revs,
                          guess.days, float(np.linalg.norm(res[:3])),
                          float(np.linalg.norm(res[3:]) / VELOCITY_WEIGHT_S), it, history)


def closure_of(orbit: ReferenceOrbit, propagate_fn) -> tuple[float, float]:
    """(|Δr| m, |Δv| m/s) of the ITRF state at the fixed epoch t₁ + T against the initial state: one
    propagation, no event and no solver in the loop (the solver works on the node section)."""
    x = np.array([orbit.node_radius_m, *orbit.v_enu_mps, orbit.cycle_s], float)
    res = _cartesian_closure(orbit, x, propagate_fn)
    return float(np.linalg.norm(res[:3])), float(np.linalg.norm(res[3:]) / VELOCITY_WEIGHT_S)


@dataclass
class RGTSet:
    """Sampled reference ground tracks of one cycle (cycle-1 epochs of the design): per sample the
    track number (1..N), TT epoch, ITRF position, geodetic lat/lon (deg) and height (m, 0 on the
    ellipsoid); per track the ascending-node epoch and longitude (the control grid)."""

    track: np.ndarray
    t_tt_s: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    node_t_tt_s: np.ndarray          # (N,) ascending node of RGT k (k = 1..N) in cycle 1
    node_lon_deg: np.ndarray         # (N,)
    cycle_s: float


TRACKS_MARGIN_REV = 0.1     # 565 s for ICESat-2; the design's steps are at most 300 s (pipeline.rgt)


def sample_rgt_set(orbit: ReferenceOrbit, trajectory_fn, step_s: float, tracks: int | None = None) -> RGTSet:
    """Sample the reference orbit over one cycle (or its first ``tracks`` RGTs) every ``step_s`` and cut
    it at its ascending nodes.

    ``trajectory_fn(t0, r0, v0, t_out) -> (r_gcrf, v_gcrf, node_t_tt_s)``: the propagation with the
    ascending-node events. Each RGT starts with its node (an exact vertex at the node epoch) and holds
    the samples up to the next node; the sub-satellite points are geodetic on WGS84 (height 0).

    With ``tracks`` the propagation ends ``TRACKS_MARGIN_REV`` past the last track's end: more than one
    integration step (the last step is cut to the end time), so every point of those tracks comes from
    the same steps as in the whole cycle's sampling and is the same to the bit."""
    r0, v0 = orbit.state_inertial()
    t1, T = orbit.t1_tt_s, orbit.cycle_s
    span = T if tracks is None else min(T, (tracks + TRACKS_MARGIN_REV) * T / orbit.revs)
    grid = t1 + np.arange(0.0, span, step_s)
    r, v, tn = trajectory_fn(t1, r0, v0, grid)
    tn = np.asarray(tn, float)
    tn = tn[(tn > t1 + 1.0) & (tn < t1 + span - 1.0)]
    node_t = np.concatenate([[t1], tn])
    if tracks is None and node_t.size != orbit.revs:
        raise ValueError(f"the reference orbit has {node_t.size} ascending nodes in one cycle, expected {orbit.revs}")
    rn, vn, _ = trajectory_fn(t1, r0, v0, node_t)
    t_all = np.concatenate([grid, node_t[1:]])
    r_all = np.concatenate([r, rn[1:]])
    o = np.argsort(t_all, kind="stable")
    t_all, r_all = t_all[o], r_all[o]
    keep = np.concatenate([[True], np.diff(t_all) > 1e-3])
    t_all, r_all = t_all[keep], r_all[keep]
    ri = inertial_to_fixed(t_all, r_all)
    lat, lon, _ = geodesy.ecef_to_geodetic(ri)
    lon_deg = (np.degrees(lon) + 180.0) % 360.0 - 180.0
    track = np.searchsorted(node_t, t_all + 1e-6, side="right")          # 1..N
    rni = inertial_to_fixed(node_t, np.concatenate([[r0], rn[1:]]))
    node_lon = (np.degrees(np.arctan2(rni[:, 1], rni[:, 0])) + 180.0) % 360.0 - 180.0
    return RGTSet(track.astype(np.int64), t_all, np.degrees(lat), lon_deg, node_t, node_lon, float(T))


@dataclass
class ReferenceGrid:
    """The control grid of an RGT set (TMLA control mode 2 on the RGTs' own ascending nodes; DESIGN.md
    "one reference"): for the tracks present, their node epochs (TT s, all of one cycle ``cycle``) and
    ITRF node longitudes, the number of RGTs N and the cycle length T.

    A node at epoch t belongs to the present RGT whose node epoch, shifted by whole cycles, is nearest
    (within half a nodal period, else no reference: rev −1). Its global revolution number is
    ``(c − 1)·N + (track − 1)`` with c the mission cycle of that node — consecutive revolutions have
    consecutive numbers across cycle boundaries."""

    track_id: np.ndarray             # (M,) RGT numbers present, 1..N
    node_t_tt_s: np.ndarray          # (M,) their ascending-node epochs in cycle ``cycle``
    node_lon_deg: np.ndarray         # (M,) ITRF longitudes of those nodes
    revs: int                        # N
    cycle_s: float                   # T
    cycle: int = 1                   # mission cycle of the stored epochs

    def __post_init__(self):
        o = np.argsort(self.track_id)
        self.track_id = np.asarray(self.track_id, np.int64)[o]
        self.node_t_tt_s = np.asarray(self.node_t_tt_s, float)[o]
        self.node_lon_deg = np.asarray(self.node_lon_deg, float)[o]

    @property
    def nodal_period_s(self) -> float:
        return self.cycle_s / self.revs

    @property
    def dlong_deg(self) -> float:
        """Mean westward node step 360°·(nodal days)/N of an exact repeat, from T and the sidereal
        geometry: DLONG = 360° − (longitude advance per rev) — estimated from the present nodes when
        two consecutive RGTs are present, else from the cycle (360·D/N with D = round(T·ω/2π))."""
        if self.track_id.size > 1:
            k = np.flatnonzero(np.diff(self.track_id) == 1)
            if k.size:
                d = (self.node_lon_deg[k] - self.node_lon_deg[k + 1]) % 360.0
                return float(np.mean(d))
        days = round(self.cycle_s * UNIFORM_OMEGA_RADPS / (2 * np.pi) * (1 - 1.0 / 366.0))
        return 360.0 * days / self.revs

    def locate(self, t_tt_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rev, track_id, node_epoch_tt_s) of the RGT node nearest each epoch (rev −1, track 0, NaN
        where no present RGT node lies within half a nodal period)."""
        t = np.atleast_1d(np.asarray(t_tt_s, float))
        T = self.cycle_s
        d = t[:, None] - self.node_t_tt_s[None, :]
        d = d - np.round(d / T) * T                       # signed distance to the nearest cycle copy
        j = np.argmin(np.abs(d), axis=1)
        dj = d[np.arange(t.size), j]
        ok = np.abs(dj) < 0.5 * self.nodal_period_s
        node_t = t - dj
        k = np.round((node_t - self.node_t_tt_s[j]) / T).astype(np.int64)
        cyc = self.cycle + k
        tr = self.track_id[j]
        rev = (cyc - 1) * self.revs + (tr - 1)
        return (np.where(ok, rev, -1).astype(np.int64), np.where(ok, tr, 0).astype(np.int64),
                np.where(ok, node_t, np.nan))

    def rev_of(self, t_tt_s) -> np.ndarray:
        return self.locate(t_tt_s)[0]

    def lon_of_rev(self, rev) -> np.ndarray:
        """Reference node longitude (deg) of global revolution(s) ``rev`` (NaN where its RGT is absent)."""
        rev = np.atleast_1d(np.asarray(rev, np.int64))
        tr = rev % self.revs + 1
        pos = np.searchsorted(self.track_id, tr)
        pos = np.clip(pos, 0, self.track_id.size - 1)
        hit = self.track_id[pos] == tr
        return np.where(hit, self.node_lon_deg[pos], np.nan)
