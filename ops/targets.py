"""Targets of opportunity: passes, closest approach, roll/pitch to put the laser on a target, slews.

Method: GLAS memo (seed 002) "Pointing at Targets of Opportunity": when "a simple roll about the local
geodetic horizontal direction vector may not be adequate", command quaternions are uploaded. With the
orbit frame and body frame of :mod:`ops.attitude` (their code in :mod:`ops.pointing`):

1. Target g (ITRF, from geodetic lat/lon/h, WGS84). Satellite ρ, velocity V (GCRF, in ITRF axes as in
   ops.roll) and the orbit frame at each epoch of the attitude grid.
2. Pass and time of closest approach (TCA): the memo's pointer ``p = (g − ρ) · X̂_o`` (eq. 2 and step 3:
   zero when the pointing vector is normal to V_h) goes from + to − as the satellite flies by; the TCA
   is its root (linear interpolation between the bracketing 1 s samples, then one secant refinement on
   an exactly evaluated state is unnecessary at 1 s: the pointer is linear to < 1 mm over 1 s). A pass
   counts when the satellite is above the target's horizon at TCA (elevation > 0).
3. At TCA the roll is ``β = atan2(−c·Y_o, c·n)`` (memo steps 5-7; c ⊥ X_o so no pitch). While tracking
   (``track_s`` centred on TCA) the pointing vector ``ĉ_O = M_O_GCRF ĉ`` needs roll and pitch:
   ``θ = asin(ĉ_x)``, ``β = atan2(−ĉ_y, ĉ_z)`` (boresight ``(sin θ, −sin β cos θ, cos β cos θ)`` in O),
   with the regime yaw ψ about the boresight: ``q_B_O = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(β)``.
4. Refusals, each with its reason: |β| over [pointing] roll_limit_deg anywhere in the tracking window;
   the inertial rate needed to track over [attitude] max_track_rate_degps; a window overlapping an
   earlier accepted target; the pass outside [earliest, latest]; the window (with slews) leaving the
   attitude grid.
5. Slews in and out, done in the orbit frame: the body attitude relative to the orbit frame moves from
   the nominal ``q_B_O(t)`` to the tracking attitude of the window's first epoch,
   ``q_B_O(t) = slerp(q_B_O_nominal(t), q_B_O_track(t_start), f)`` with f rising linearly over the slew
   time T (and the mirror image after the window), so the attitude departs from the nominal one at the
   constant rate Θ/T. T starts at Θ / [attitude] max_slew_rate_degps and grows (15 % steps) until, at
   every grid step, (a) the rate of change of the angle between the commanded and the nominal attitude
   is at most max_slew_rate_degps and (b) the inertial rate is at most max_track_rate_degps. The
   roll/pitch columns of slew rows are the window-edge angles times f (indicative; the quaternion is
   exact).

Units: SI, angles rad unless ``_deg``/``_arcsec``; epochs TT seconds since J2000.0.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ops import pointing as A
from ops import geodesy as G

ARCSEC_PER_RAD = 180.0 * 3600.0 / np.pi


@dataclass(frozen=True)
class Target:
    name: str
    lat_deg: float
    lon_deg: float
    h_m: float
    earliest_tt_s: float
    latest_tt_s: float

    @property
    def itrf_m(self) -> np.ndarray:
        return G.geodetic_to_ecef(np.deg2rad(self.lat_deg), np.deg2rad(self.lon_deg), self.h_m).reshape(3)


@dataclass
class TargetPass:
    """One pass of a target: accepted (``accepted``) or refused with ``reason``."""

    name: str
    tca_tt_s: float
    roll_at_tca_deg: float
    elevation_deg: float
    range_m: float
    accepted: bool
    reason: str = ""
    max_abs_roll_deg: float = float("nan")
    max_abs_pitch_deg: float = float("nan")
    max_track_rate_degps: float = float("nan")
    track_start_tt_s: float = float("nan")
    track_end_tt_s: float = float("nan")
    slew_in_s: float = float("nan")
    slew_out_s: float = float("nan")
    max_slew_rate_degps: float = float("nan")

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class TargetPlan:
    """Rows of the attitude grid overridden by target pointing: indices, quaternions, angles, modes."""

    passes: list = field(default_factory=list)
    index: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    roll_rad: np.ndarray = field(default_factory=lambda: np.zeros(0))
    pitch_rad: np.ndarray = field(default_factory=lambda: np.zeros(0))
    mode: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=object))
    name: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=object))


def _rates_degps(t, q) -> np.ndarray:
    if len(t) < 2:
        return np.zeros(0)
    return np.degrees(A.quat_angle_rad(q[1:], q[:-1]) / np.diff(t))


def tracking_angles(m_o_gcrf, rho_gcrf_m, target_gcrf_m) -> tuple[np.ndarray, np.ndarray]:
    """Roll β and pitch θ (rad) that put the +Z boresight on the target (step 3 of the module doc)."""
    c = target_gcrf_m - rho_gcrf_m
    c /= np.linalg.norm(c, axis=1, keepdims=True)
    c_o = np.einsum("nij,nj->ni", m_o_gcrf, c)
    pitch = np.arcsin(np.clip(c_o[:, 0], -1.0, 1.0))
    roll = np.arctan2(-c_o[:, 1], c_o[:, 2])
    return roll, pitch


def find_passes(t_tt_s, rho_itrf_m, x_o_itrf, target: Target) -> list[tuple[float, int]]:
    """(TCA, index of the sample before it) of each fly-by: the pointer (g − ρ)·X̂_o changes from + to −
    with the satellite above the target's horizon (memo step 3 pointer)."""
    g = target.itrf_m
    c = g[None, :] - rho_itrf_m
    p = np.einsum("ij,ij->i", c, x_o_itrf)
    k = np.flatnonzero((p[:-1] > 0) & (p[1:] <= 0))
    up = G.geodetic_normal(np.deg2rad(target.lat_deg), np.deg2rad(target.lon_deg))
    out = []
    for j in k:
        f = p[j] / (p[j] - p[j + 1])
        tca = t_tt_s[j] + f * (t_tt_s[j + 1] - t_tt_s[j])
        rho = rho_itrf_m[j] + f * (rho_itrf_m[j + 1] - rho_itrf_m[j])
        if np.dot(rho - g, up) > 0:
            out.append((float(tca), int(j)))
    return out


def plan_targets(t_tt_s, r_gcrf_m, v_gcrf_mps, q_nominal, yaw_rad, targets: list[Target], *,
                 roll_limit_deg: float, track_s: float, max_slew_rate_degps: float,
                 max_track_rate_degps: float, gcrf_to_itrf: np.ndarray | None = None) -> TargetPlan:
    """Target pointing over an attitude grid (module doc). ``q_nominal`` (N,4) the nominal q_B_GCRF,
    ``yaw_rad`` (N,) the regime yaw. Targets are taken in order of TCA; a later window that overlaps an
    accepted one is refused. Returns the overriding rows (sorted by index) and every pass."""
    t = np.asarray(t_tt_s, float)
    r = np.asarray(r_gcrf_m, float)
    v = np.asarray(v_gcrf_mps, float)
    gm = A.gcrf_to_itrf_matrices(t) if gcrf_to_itrf is None else gcrf_to_itrf
    m_o = A.orbit_frame_dcm(t, r, v, gm)
    q_o = A.quat_from_dcm(m_o)
    qbo_nom = A.quat_multiply_shuster(np.asarray(q_nominal, float), A.quat_conjugate(q_o))
    rho_itrf = np.einsum("nij,nj->ni", gm, r)
    x_itrf = np.einsum("nij,nj->ni", gm, m_o[:, 0])
    n_itrf = np.einsum("nij,nj->ni", gm, m_o[:, 2])
    y_itrf = np.einsum("nij,nj->ni", gm, m_o[:, 1])
    cands = []
    for tg in targets:
        for tca, j in find_passes(t, rho_itrf, x_itrf, tg):
            cands.append((tca, j, tg))
    cands.sort(key=lambda c: c[0])
    plan = TargetPlan()
    busy: list[tuple[int, int, str]] = []
    rows: dict[int, tuple] = {}
    step = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    for tca, j, tg in cands:
        g = tg.itrf_m
        c = g - rho_itrf[j]
        roll_tca = float(np.arctan2(-np.dot(c, y_itrf[j]), np.dot(c, n_itrf[j])))
        up = G.geodetic_normal(np.deg2rad(tg.lat_deg), np.deg2rad(tg.lon_deg))
        rng = float(np.linalg.norm(c))
        elev = float(np.degrees(np.arcsin(np.dot(-c, up) / rng)))
        ps = TargetPass(tg.name, tca, float(np.degrees(roll_tca)), elev, rng, False)
        plan.passes.append(ps)
        if not tg.earliest_tt_s <= tca <= tg.latest_tt_s:
            ps.reason = "closest approach outside the requested window"
            continue
        if abs(np.degrees(roll_tca)) > roll_limit_deg:
            ps.reason = f"needs {np.degrees(roll_tca):+.3f} deg of roll, over the roll limit {roll_limit_deg} deg"
            continue
        i0 = int(np.searchsorted(t, tca - 0.5 * track_s - 1e-9))
        i1 = int(np.searchsorted(t, tca + 0.5 * track_s + 1e-9, side="right")) - 1
        if i0 <= 0 or i1 >= t.size - 1 or i1 < i0:
            ps.reason = "tracking window leaves the attitude time span"
            continue
        g_gcrf_all = np.einsum("nji,j->ni", gm, g)  # the target in GCRF at each epoch

        def track_q(idx):
            roll, pitch = tracking_angles(m_o[idx], r[idx], g_gcrf_all[idx])
            qb = A.quat_body_from_orbit(roll, yaw_rad[idx], pitch)
            return A.quat_normalize(A.quat_multiply_shuster(qb, A.quat_from_dcm(m_o[idx]))), roll, pitch

        idx_tr = np.arange(i0, i1 + 1)
        q_tr, roll_tr, pitch_tr = track_q(idx_tr)
        ps.max_abs_roll_deg = float(np.degrees(np.abs(roll_tr).max()))
        ps.max_abs_pitch_deg = float(np.degrees(np.abs(pitch_tr).max()))
        ps.max_track_rate_degps = float(_rates_degps(t[idx_tr], q_tr).max(initial=0.0))
        ps.track_start_tt_s, ps.track_end_tt_s = float(t[i0]), float(t[i1])
        if ps.max_abs_roll_deg > roll_limit_deg:
            ps.reason = f"roll reaches {ps.max_abs_roll_deg:.3f} deg while tracking, over the roll limit {roll_limit_deg} deg"
            continue
        if ps.max_track_rate_degps > max_track_rate_degps:
            ps.reason = (f"tracking needs {ps.max_track_rate_degps:.3f} deg/s, over max_track_rate_degps "
                         f"{max_track_rate_degps}")
            continue

        def slew(edge, direction):
            """Slew rows before (direction −1) or after (+1) the tracking window (step 5)."""
            qbo_edge = A.quat_multiply_shuster(q_tr[0] if direction < 0 else q_tr[-1], A.quat_conjugate(q_o[edge]))
            ang0 = float(A.quat_angle_rad(qbo_nom[edge], qbo_edge))
            n_steps = max(1, int(np.ceil(np.degrees(ang0) / max_slew_rate_degps / step)))
            for _ in range(60):
                if direction < 0:
                    idx = np.arange(edge - n_steps, edge)
                    f = (idx - (edge - n_steps)) / n_steps
                else:
                    idx = np.arange(edge + 1, edge + n_steps + 1)
                    f = 1.0 - (idx - edge) / n_steps
                if idx[0] - 1 < 0 or idx[-1] + 1 > t.size - 1:
                    return None
                qbo = A.quat_slerp(qbo_nom[idx], np.repeat(qbo_edge[None, :], idx.size, 0), f)
                qs = A.quat_normalize(A.quat_multiply_shuster(qbo, q_o[idx]))
                a_rel = A.quat_angle_rad(q_nominal[idx], qs)
                a_edge = float(A.quat_angle_rad(q_nominal[edge], q_tr[0] if direction < 0 else q_tr[-1]))
                seq = np.r_[0.0, a_rel, a_edge] if direction < 0 else np.r_[a_edge, a_rel, 0.0]
                t_seq = (np.r_[t[idx[0] - 1], t[idx], t[edge]] if direction < 0
                         else np.r_[t[edge], t[idx], t[idx[-1] + 1]])
                rel = float(np.degrees(np.abs(np.diff(seq)) / np.diff(t_seq)).max())
                q_before = q_nominal[idx[0] - 1] if direction < 0 else q_tr[-1]
                q_after = q_tr[0] if direction < 0 else q_nominal[idx[-1] + 1]
                inertial = float(_rates_degps(t_seq, np.vstack([q_before, qs, q_after])).max())
                if rel <= max_slew_rate_degps and inertial <= max_track_rate_degps:
                    k_edge = 0 if direction < 0 else -1
                    return idx, qs, roll_tr[k_edge] * f, pitch_tr[k_edge] * f, rel
                n_steps = int(np.ceil(n_steps * 1.15)) + 1
            return None

        s_in = slew(i0, -1)
        s_out = slew(i1, +1)
        if s_in is None or s_out is None:
            ps.reason = "slew in or out does not fit in the attitude time span at the maximum slew rate"
            continue
        lo, hi = int(s_in[0][0]), int(s_out[0][-1])
        clash = [b for b in busy if not (hi < b[0] or lo > b[1])]
        if clash:
            ps.reason = f"pointing window overlaps the accepted pass of {clash[0][2]}"
            continue
        busy.append((lo, hi, tg.name))
        ps.accepted = True
        ps.slew_in_s = float(t[i0] - t[lo])
        ps.slew_out_s = float(t[hi] - t[i1])
        ps.max_slew_rate_degps = float(max(s_in[4], s_out[4]))
        for idx, qq, ro, pi, md in ((s_in[0], s_in[1], s_in[2], s_in[3], "slew"),
                                    (idx_tr, q_tr, roll_tr, pitch_tr, "target"),
                                    (s_out[0], s_out[1], s_out[2], s_out[3], "slew")):
            for k, i in enumerate(idx):
                rows[int(i)] = (qq[k], ro[k], pi[k], md, tg.name)
    if rows:
        keys = np.array(sorted(rows))
        plan.index = keys
        plan.q = np.array([rows[k][0] for k in keys])
        plan.roll_rad = np.array([rows[k][1] for k in keys])
        plan.pitch_rad = np.array([rows[k][2] for k in keys])
        plan.mode = np.array([rows[k][3] for k in keys], dtype=object)
        plan.name = np.array([rows[k][4] for k in keys], dtype=object)
    return plan
