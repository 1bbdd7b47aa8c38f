"""Attitude: the pointing orbit frame, quaternions, yaw regimes and command quaternions (GLAS memo, seed 002).

Quaternion convention (DESIGN.md "Quaternions"): scalar last ``(q_x, q_y, q_z, q_w)``; ``q_B_A`` is the
attitude of frame B relative to frame A in the Shuster/CCSDS sense:
``scipy.spatial.transform.Rotation.from_quat(q_B_A)`` carries A's axes onto B's, coordinates transform as
``v_B = M(q_B_A) · v_A`` with ``M(q) = Rotation.from_quat(q).as_matrix().T`` (the rows of M are B's axes
written in A). Shuster's product ``a ⊗ b`` (Shuster 1993, "A survey of attitude representations",
eq. 173) is Hamilton's product in the reverse order, so ``M(q_C_A) = M(q_C_B) · M(q_B_A)`` and
``q_C_A = q_C_B ⊗ q_B_A``. Quaternions are returned with ``q_w ≥ 0``.

Orbit frame (memo "Pointing at Targets of Opportunity", step 1; DESIGN.md "Orbit frame for pointing"):
local geodetic vertical / local geodetic horizontal. ``Z_o = n`` the WGS84 geodetic nadir (minus the
ellipsoid normal at the satellite's geodetic latitude/longitude, which is the normal through the
sub-satellite point), ``X_o = V_h/|V_h|`` with ``V_h = V − (V·n) n`` and V the GCRF velocity,
``Y_o = Z_o × X_o``. ``M(q_O_GCRF)`` has rows ``X_o, Y_o, Z_o`` (GCRF components).

Body frame (memo step 4; DESIGN.md): the orbit frame rotated by the roll β about ``X_o``, then (target
mode only) by the pitch θ about the new Y axis, then by the yaw ψ of the β′ regime about the boresight
(body +Z): ``q_B_O = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(β)`` with ``q_x(β) = (sin(β/2), 0, 0, cos(β/2))`` etc. The
boresight in the orbit frame is then ``(sin θ, −sin β cos θ, cos β cos θ)``: a positive β tilts it to
``−Y_o`` (memo step 6 sign rule). For ψ = ∓90° this equals the memo's ``q_y(±β) ⊗ q_z(∓90°)`` exactly
(proven in tests/test_attitude_conventions.py).

Command quaternion (memo step 5): ``q_B_GCRF = q_B_O ⊗ q_O_GCRF``.

Yaw regimes (memo step 4, read with DESIGN.md's sign of β′; threshold T = [attitude]
yaw_beta_threshold_deg, default 32°):

=============  ==================  =======
regime         β′ interval         yaw ψ
=============  ==================  =======
``neg_high``   β′ ≤ −T             +90°
``neg_low``    −T < β′ < 0         180°
``pos_low``    0 ≤ β′ < T          0°
``pos_high``   β′ ≥ T              −90°
=============  ==================  =======

(β′ = 0 exactly, unassigned by the memo, is put in ``pos_low``.) The timeline rule is in
:func:`yaw_regime_timeline`. Angles in radians unless a name says ``_deg``; epochs TT s since J2000.0.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ops import frames as _frames
from ops import geodesy as _geo

REGIMES = ("neg_high", "neg_low", "pos_low", "pos_high")
REGIME_YAW_DEG = {"neg_high": 90.0, "neg_low": 180.0, "pos_low": 0.0, "pos_high": -90.0}
_YAW_BY_CODE = np.array([REGIME_YAW_DEG[r] for r in REGIMES])
_EOP_GRID_S = 60.0
_EOP_DIRECT_MAX = 200


# ----------------------------------------------------------------------------------------- quaternions
def quat_normalize(q) -> np.ndarray:
    """Unit quaternion(s) (…,4), scalar last, with q_w ≥ 0 (the same attitude)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., 3:4] < 0.0, -q, q)


def dcm_from_quat(q) -> np.ndarray:
    """``M(q_B_A)`` (…,3,3) with ``v_B = M · v_A`` from scalar-last quaternions (…,4).

    Shuster 1993 eq. 163: ``M = (q4² − |q|²) I + 2 q qᵀ − 2 q4 [q×]`` (the transpose of scipy's
    ``Rotation.from_quat(q).as_matrix()``)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = w * w + x * x - y * y - z * z
    m[..., 0, 1] = 2 * (x * y + w * z)
    m[..., 0, 2] = 2 * (x * z - w * y)
    m[..., 1, 0] = 2 * (x * y - w * z)
    m[..., 1, 1] = w * w - x * x + y * y - z * z
    m[..., 1, 2] = 2 * (y * z + w * x)
    m[..., 2, 0] = 2 * (x * z + w * y)
    m[..., 2, 1] = 2 * (y * z - w * x)
    m[..., 2, 2] = w * w - x * x - y * y + z * z
    return m


def quat_from_dcm(m) -> np.ndarray:
    """``q_B_A`` (…,4), scalar last, q_w ≥ 0, from ``M_B_A`` (…,3,3) (``v_B = M · v_A``).

    Shepperd's method (Shuster 1993 §6; Markley & Crassidis 2014 eq. 2.135): the largest of
    q_w², q_x², q_y², q_z² is formed from the trace, the others from off-diagonal sums."""
    m = np.asarray(m, dtype=float)
    shape = m.shape[:-2]
    m = m.reshape(-1, 3, 3)
    tr = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    d = np.stack([m[:, 0, 0], m[:, 1, 1], m[:, 2, 2], tr], axis=1)
    k = np.argmax(d, axis=1)
    q = np.empty((m.shape[0], 4))
    # M = R^T: off-diagonal differences carry the opposite sign of the rotation-matrix formulas.
    a = m[:, 1, 2] - m[:, 2, 1]  # 4 w x
    b = m[:, 2, 0] - m[:, 0, 2]  # 4 w y
    c = m[:, 0, 1] - m[:, 1, 0]  # 4 w z
    sxy = m[:, 0, 1] + m[:, 1, 0]  # 4 x y
    sxz = m[:, 0, 2] + m[:, 2, 0]  # 4 x z
    syz = m[:, 1, 2] + m[:, 2, 1]  # 4 y z
    for i in range(4):
        sel = k == i
        if not np.any(sel):
            continue
        if i == 3:
            s = 2.0 * np.sqrt(1.0 + tr[sel])  # 4 w
            q[sel] = np.stack([a[sel] / s, b[sel] / s, c[sel] / s, 0.25 * s], axis=1)
        elif i == 0:
            s = 2.0 * np.sqrt(1.0 + 2 * m[sel, 0, 0] - tr[sel])  # 4 x
            q[sel] = np.stack([0.25 * s, sxy[sel] / s, sxz[sel] / s, a[sel] / s], axis=1)
        elif i == 1:
            s = 2.0 * np.sqrt(1.0 + 2 * m[sel, 1, 1] - tr[sel])  # 4 y
            q[sel] = np.stack([sxy[sel] / s, 0.25 * s, syz[sel] / s, b[sel] / s], axis=1)
        else:
            s = 2.0 * np.sqrt(1.0 + 2 * m[sel, 2, 2] - tr[sel])  # 4 z
            q[sel] = np.stack([sxz[sel] / s, syz[sel] / s, 0.25 * s, c[sel] / s], axis=1)
    return quat_normalize(q).reshape(shape + (4,))


def quat_multiply_shuster(a, b) -> np.ndarray:
    """Shuster's product ``a ⊗ b`` (scalar last), so that ``M(a ⊗ b) = M(a) · M(b)``.

    Shuster 1993 eq. 173: ``a ⊗ b = (a4 b + b4 a − a × b, a4 b4 − a·b)`` = Hamilton ``b · a``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    av, aw = a[..., :3], a[..., 3:4]
    bv, bw = b[..., :3], b[..., 3:4]
    vec = aw * bv + bw * av - np.cross(av, bv)
    sc = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    return np.concatenate([vec, sc], axis=-1)


def quat_conjugate(q) -> np.ndarray:
    """The inverse attitude: ``q_A_B`` from ``q_B_A``."""
    q = np.array(q, dtype=float)
    q[..., :3] *= -1.0
    return q


def quat_angle_rad(a, b) -> np.ndarray:
    """Rotation angle (rad, [0, π]) between two attitudes: ``2 atan2(|vec(d)|, |d_w|)`` with
    ``d = a ⊗ b⁻¹`` (well conditioned at small angles, unlike ``acos(a·b)``)."""
    d = quat_multiply_shuster(np.asarray(a, float), quat_conjugate(b))
    return 2.0 * np.arctan2(np.linalg.norm(d[..., :3], axis=-1), np.abs(d[..., 3]))


def quat_axis(axis: int, angle_rad) -> np.ndarray:
    """Elementary attitude quaternion (N,4): frame rotated by ``angle`` about its own axis 0/1/2."""
    ang = np.atleast_1d(np.asarray(angle_rad, dtype=float))
    q = np.zeros(ang.shape + (4,))
    q[..., axis] = np.sin(0.5 * ang)
    q[..., 3] = np.cos(0.5 * ang)
    return q


def quat_slerp(a, b, f) -> np.ndarray:
    """Spherical interpolation between attitudes ``a`` (f=0) and ``b`` (f=1) along the short arc."""
    a = np.atleast_2d(np.asarray(a, float))
    b = np.atleast_2d(np.asarray(b, float)).copy()
    f = np.atleast_1d(np.asarray(f, float))[:, None]
    dot = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(dot < 0, -b, b)
    dot = np.abs(dot)
    omega = np.arccos(np.clip(dot, -1.0, 1.0))
    so = np.sin(omega)
    small = so < 1e-12
    wa = np.where(small, 1.0 - f, np.sin((1.0 - f) * omega) / np.where(small, 1.0, so))
    wb = np.where(small, f, np.sin(f * omega) / np.where(small, 1.0, so))
    return quat_normalize(wa * a + wb * b)


# ----------------------------------------------------------------------------------------- frames
def gcrf_to_itrf_matrices(t_tt_s) -> np.ndarray:
    """(N,3,3) ``M_ITRF_GCRF`` (``r_ITRF = M @ r_GCRF``), IAU 2006/2000A with IERS EOP (ops.frames).

    For many epochs the slowly varying parts (Q = ``rc2i`` and W = ``rpom``) are evaluated exactly on
    a 60 s grid and interpolated linearly, and the Earth rotation angle linearly in time between the
    grid points (it is linear in UT1); the error is below 1e-7 arcsec (Q and W move < 1e-4 arcsec
    per minute, their curvature over 60 s is ~1e-10 of that)."""
    t = np.atleast_1d(np.asarray(t_tt_s, dtype=float))
    if t.size <= _EOP_DIRECT_MAX:
        return _frames.gcrf_to_itrf_matrix(t)
    t0 = np.floor(t.min() / _EOP_GRID_S) * _EOP_GRID_S
    t1 = np.ceil(t.max() / _EOP_GRID_S) * _EOP_GRID_S
    grid = np.arange(t0, t1 + 0.5 * _EOP_GRID_S, _EOP_GRID_S)
    if grid.size < 2:
        grid = np.array([t0, t0 + _EOP_GRID_S])
    eo = _frames.earth_orientation(grid)
    k = np.clip(((t - grid[0]) // _EOP_GRID_S).astype(np.int64), 0, grid.size - 2)
    f = ((t - grid[k]) / _EOP_GRID_S)[:, None, None]
    q = eo.rc2i[k] * (1.0 - f) + eo.rc2i[k + 1] * f
    w = eo.rpom[k] * (1.0 - f) + eo.rpom[k + 1] * f
    era = np.unwrap(eo.era_rad)
    e = era[k] + (era[k + 1] - era[k]) * f[:, 0, 0]
    r3 = np.zeros((t.size, 3, 3))
    c, s = np.cos(e), np.sin(e)
    r3[:, 0, 0] = c
    r3[:, 0, 1] = s
    r3[:, 1, 0] = -s
    r3[:, 1, 1] = c
    r3[:, 2, 2] = 1.0
    return w @ r3 @ q


def geodetic_nadir_gcrf(t_tt_s, r_gcrf_m, gcrf_to_itrf: np.ndarray | None = None) -> np.ndarray:
    """Unit geodetic nadir n (N,3) in GCRF: minus the WGS84 ellipsoid normal at the satellite's
    geodetic latitude and longitude (the normal through the sub-satellite point)."""
    r = np.atleast_2d(np.asarray(r_gcrf_m, dtype=float))
    g = gcrf_to_itrf_matrices(t_tt_s) if gcrf_to_itrf is None else gcrf_to_itrf
    r_itrf = np.einsum("nij,nj->ni", g, r)
    lat, lon, _h = _geo.ecef_to_geodetic(r_itrf)
    n_itrf = -_geo.geodetic_normal(lat, lon)
    return np.einsum("nji,nj->ni", g, n_itrf)


def orbit_frame_dcm(t_tt_s, r_gcrf_m, v_gcrf_mps, gcrf_to_itrf: np.ndarray | None = None) -> np.ndarray:
    """``M_O_GCRF`` (N,3,3): rows ``X_o = V_h/|V_h|``, ``Y_o = Z_o × X_o``, ``Z_o = n`` (geodetic nadir).

    V is the GCRF velocity (m/s), ``V_h = V − (V·n) n`` (memo step 1; DESIGN.md)."""
    v = np.atleast_2d(np.asarray(v_gcrf_mps, dtype=float))
    n = geodetic_nadir_gcrf(t_tt_s, r_gcrf_m, gcrf_to_itrf)
    vh = v - np.einsum("ij,ij->i", v, n)[:, None] * n
    x = vh / np.linalg.norm(vh, axis=1, keepdims=True)
    y = np.cross(n, x)
    return np.stack([x, y, n], axis=1)


def quat_orbit_from_gcrf(t_tt_s, r_gcrf_m, v_gcrf_mps, gcrf_to_itrf: np.ndarray | None = None) -> np.ndarray:
    """``q_O_GCRF`` (N,4), scalar last (memo step 2)."""
    return quat_from_dcm(orbit_frame_dcm(t_tt_s, r_gcrf_m, v_gcrf_mps, gcrf_to_itrf))


def quat_body_from_orbit(roll_rad, yaw_rad, pitch_rad=0.0) -> np.ndarray:
    """``q_B_O = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(β)`` (N,4): roll β about X_o, pitch θ, yaw ψ about the boresight.

    Memo step 4 (the four yaw cases are ψ = 180°, 0°, −90°, +90°); DESIGN.md body-frame definition."""
    roll = np.atleast_1d(np.asarray(roll_rad, dtype=float))
    yaw = np.broadcast_to(np.asarray(yaw_rad, dtype=float), roll.shape)
    pitch = np.broadcast_to(np.asarray(pitch_rad, dtype=float), roll.shape)
    q = quat_multiply_shuster(quat_axis(1, pitch), quat_axis(0, roll))
    return quat_multiply_shuster(quat_axis(2, yaw), q)


def command_quaternions(t_tt_s, r_gcrf_m, v_gcrf_mps, roll_rad, yaw_rad, pitch_rad=0.0,
                        gcrf_to_itrf: np.ndarray | None = None) -> np.ndarray:
    """Command quaternion ``q_B_GCRF = q_B_O ⊗ q_O_GCRF`` (N,4), scalar last, q_w ≥ 0 (memo step 5)."""
    q_o = quat_orbit_from_gcrf(t_tt_s, r_gcrf_m, v_gcrf_mps, gcrf_to_itrf)
    q_b = quat_body_from_orbit(roll_rad, yaw_rad, pitch_rad)
    return quat_normalize(quat_multiply_shuster(q_b, q_o))


def boresight_gcrf(q_body_gcrf, boresight_body=(0.0, 0.0, 1.0)) -> np.ndarray:
    """The body boresight unit vector in GCRF: ``M(q_B_GCRF)ᵀ · b_body`` (N,3)."""
    b = np.asarray(boresight_body, dtype=float)
    b = b / np.linalg.norm(b)
    return np.einsum("nji,j->ni", dcm_from_quat(q_body_gcrf), b)


# ----------------------------------------------------------------------------------------- yaw regimes
def regime_codes_raw(beta_prime_deg, threshold_deg: float) -> np.ndarray:
    """Index into :data:`REGIMES` of the memo's case for each β′ (no hysteresis)."""
    b = np.asarray(beta_prime_deg, dtype=float)
    return np.where(b <= -threshold_deg, 0, np.where(b < 0.0, 1, np.where(b < threshold_deg, 2, 3)))


def _regime_bounds(code: int, threshold_deg: float) -> tuple[float, float]:
    return ((-np.inf, -threshold_deg), (-threshold_deg, 0.0), (0.0, threshold_deg),
            (threshold_deg, np.inf))[code]


@dataclass
class RegimeTimeline:
    """Yaw regime per sample and the switch epochs.

    ``codes`` (N,) index into :data:`REGIMES`; ``switches`` a list of dicts
    ``{"epoch_tt_s", "index", "from", "to", "beta_prime_deg"}``; ``last_switch_tt_s`` the latest switch
    (or the one given as history), for the next day's run."""

    codes: np.ndarray
    switches: list = field(default_factory=list)
    last_switch_tt_s: float = -np.inf

    @property
    def names(self) -> np.ndarray:
        return np.asarray(REGIMES, dtype=object)[self.codes]

    @property
    def yaw_deg(self) -> np.ndarray:
        return _YAW_BY_CODE[self.codes]


def yaw_regime_timeline(t_tt_s, beta_prime_deg, threshold_deg: float = 32.0, hysteresis_deg: float = 0.5,
                        min_dwell_s: float = 86400.0, initial_regime: str | None = None,
                        last_switch_tt_s: float | None = None) -> RegimeTimeline:
    """The yaw regime timeline over increasing epochs ``t_tt_s`` with hysteresis and a minimum dwell.

    Rule (exactly): the regime starts as ``initial_regime`` (the previous day's last regime) or, when
    none is given, the memo's case of the first β′. The current regime R covers the β′ interval
    [lo, hi] of the table in the module doc. At a sample, the spacecraft switches to the memo's case of
    that sample's β′ if and only if (1) β′ is outside R's interval by more than ``hysteresis_deg``
    (β′ > hi + h or β′ < lo − h), and (2) at least ``min_dwell_s`` has passed since the last switch
    (``last_switch_tt_s``; unknown history counts as long ago). A switch not allowed by (2) is
    deferred to the first sample where both hold. Hence no regime lasts less than ``min_dwell_s``,
    and β′ within ``hysteresis_deg`` of a boundary never causes a flip."""
    t = np.asarray(t_tt_s, dtype=float)
    b = np.asarray(beta_prime_deg, dtype=float)
    if t.size == 0:
        return RegimeTimeline(np.zeros(0, dtype=np.int64), [], -np.inf if last_switch_tt_s is None
                              else float(last_switch_tt_s))
    if initial_regime is None:
        code = int(regime_codes_raw(b[:1], threshold_deg)[0])
    else:
        if initial_regime not in REGIMES:
            raise ValueError(f"unknown yaw regime {initial_regime!r}; valid: {', '.join(REGIMES)}")
        code = REGIMES.index(initial_regime)
    t_last = -np.inf if last_switch_tt_s is None else float(last_switch_tt_s)
    codes = np.empty(t.size, dtype=np.int64)
    switches = []
    i0 = 0
    while i0 < t.size:
        lo, hi = _regime_bounds(code, threshold_deg)
        seg_b, seg_t = b[i0:], t[i0:]
        cand = ((seg_b > hi + hysteresis_deg) | (seg_b < lo - hysteresis_deg)) & (seg_t >= t_last + min_dwell_s)
        if not np.any(cand):
            codes[i0:] = code
            break
        j = i0 + int(np.argmax(cand))
        codes[i0:j] = code
        new = int(regime_codes_raw(b[j:j + 1], threshold_deg)[0])
        switches.append({"epoch_tt_s": float(t[j]), "index": j, "from": REGIMES[code], "to": REGIMES[new],
                         "beta_prime_deg": float(b[j])})
        code, t_last, i0 = new, float(t[j]), j
    return RegimeTimeline(codes, switches, t_last)


def wrap_deg(a) -> np.ndarray:
    """Angle to (−180, 180] degrees."""
    a = np.asarray(a, dtype=float)
    return 180.0 - (180.0 - a) % 360.0


def yaw_profile_deg(t_tt_s, timeline: RegimeTimeline, max_rate_degps: float | None,
                    initial_yaw_deg: float | None = None, initial_yaw_tt_s: float | None = None) -> np.ndarray:
    """Commanded yaw ψ (deg, (−180, 180]) at each epoch: the regime yaw, reached after each switch by
    a constant-rate slew about the boresight at ``max_rate_degps`` ([attitude] max_slew_rate_degps)
    along the shorter way (+180° for a half turn). ``None`` or 0 = instantaneous. A yaw about the
    boresight does not move the laser spot, so pointing holds through the slew. ``initial_yaw_deg``
    (the previous day's last yaw, reached at ``initial_yaw_tt_s``) continues a slew the previous day
    did not finish."""
    t = np.asarray(t_tt_s, dtype=float)
    yaw = timeline.yaw_deg.astype(float).copy()
    switches = list(timeline.switches)
    if (initial_yaw_deg is not None and yaw.size and abs(float(wrap_deg(yaw[0] - initial_yaw_deg))) > 1e-12
            and not (switches and switches[0]["index"] == 0)):
        # the previous day ended inside a yaw slew: continue it from the yaw it had reached
        switches.insert(0, {"index": 0, "to": REGIMES[int(timeline.codes[0])],
                            "t_ref": t[0] if initial_yaw_tt_s is None else float(initial_yaw_tt_s)})
    if not max_rate_degps or not switches:
        return wrap_deg(yaw)
    current = yaw[0] if initial_yaw_deg is None else float(initial_yaw_deg)
    bounds = [s["index"] for s in switches] + [t.size]
    for s, end in zip(switches, bounds[1:]):
        j = s["index"]
        if j > 0:
            current = yaw[j - 1]
        target = REGIME_YAW_DEG[s["to"]]
        delta = float(wrap_deg(target - current))
        dt = t[j:end] - s.get("t_ref", t[j])
        step = np.minimum(max_rate_degps * dt, abs(delta))
        yaw[j:end] = current + np.sign(delta) * step
    return wrap_deg(yaw)


# ----------------------------------------------------------------------------------------- the day's table
@dataclass
class AttitudeTable:
    """Everything the ``attitude_quaternions`` table holds, as arrays over N epochs."""

    t_tt_s: np.ndarray
    q: np.ndarray                 # (N,4) q_B_GCRF, scalar last
    roll_rad: np.ndarray
    pitch_rad: np.ndarray
    yaw_deg: np.ndarray
    beta_prime_deg: np.ndarray
    regime: np.ndarray            # object array of REGIMES names
    mode: np.ndarray              # nominal | target | slew | no_roll
    target_name: np.ndarray       # object array, None outside target rows
    timeline: RegimeTimeline
    passes: list


def compute_attitude(t_tt_s, r_gcrf_m, v_gcrf_mps, roll_rad, *, threshold_deg: float = 32.0,
                     hysteresis_deg: float = 0.5, min_dwell_s: float = 86400.0,
                     max_slew_rate_degps: float = 0.5, initial_regime: str | None = None,
                     last_switch_tt_s: float | None = None, targets=None, roll_limit_deg: float = 5.0,
                     track_s: float = 20.0, max_track_rate_degps: float = 1.0,
                     initial_yaw_deg: float | None = None, initial_yaw_tt_s: float | None = None) -> AttitudeTable:
    """Command quaternions over a grid (memo steps 1-5): β′ (ops.sun), the yaw regime timeline with
    hysteresis/dwell and rate-limited yaw slews, nominal roll (NaN roll = ``no_roll`` rows at roll 0),
    then targets of opportunity (ops.targets) overriding their pointing windows."""
    from ops import sun as _sun
    from ops import targets as _targets

    t = np.asarray(t_tt_s, dtype=float)
    r = np.asarray(r_gcrf_m, dtype=float)
    v = np.asarray(v_gcrf_mps, dtype=float)
    roll = np.asarray(roll_rad, dtype=float).copy()
    mode = np.where(np.isfinite(roll), "nominal", "no_roll").astype(object)
    roll[~np.isfinite(roll)] = 0.0
    beta = np.rad2deg(_sun.beta_prime_rad(t, r, v))
    tl = yaw_regime_timeline(t, beta, threshold_deg, hysteresis_deg, min_dwell_s, initial_regime,
                             last_switch_tt_s)
    if initial_yaw_deg is None and initial_regime:
        initial_yaw_deg = REGIME_YAW_DEG[initial_regime]
    yaw = yaw_profile_deg(t, tl, max_slew_rate_degps, initial_yaw_deg, initial_yaw_tt_s)
    gm = gcrf_to_itrf_matrices(t)
    yaw_rad = np.deg2rad(yaw)
    q = command_quaternions(t, r, v, roll, yaw_rad, 0.0, gm)
    pitch = np.zeros(t.size)
    names = np.full(t.size, None, dtype=object)
    passes = []
    if targets:
        plan = _targets.plan_targets(t, r, v, q, yaw_rad, list(targets), roll_limit_deg=roll_limit_deg,
                                     track_s=track_s, max_slew_rate_degps=max_slew_rate_degps,
                                     max_track_rate_degps=max_track_rate_degps, gcrf_to_itrf=gm)
        passes = plan.passes
        if plan.index.size:
            q[plan.index] = plan.q
            roll[plan.index] = plan.roll_rad
            pitch[plan.index] = plan.pitch_rad
            mode[plan.index] = plan.mode
            names[plan.index] = plan.name
    return AttitudeTable(t, q, roll, pitch, yaw, beta, tl.names, mode, names, tl, passes)
