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

from ops.pointing import (  # noqa: F401  (re-exported: the shared part, see ops/pointing.py)
    quat_normalize, dcm_from_quat, quat_from_dcm, quat_multiply_shuster, quat_conjugate, quat_angle_rad,
    quat_axis, quat_slerp, gcrf_to_itrf_matrices, geodetic_nadir_gcrf, orbit_frame_dcm,
    quat_orbit_from_gcrf, quat_body_from_orbit, command_quaternions, boresight_gcrf,
)

REGIMES = ("neg_high", "neg_low", "pos_low", "pos_high")
REGIME_YAW_DEG = {"neg_high": 90.0, "neg_low": 180.0, "pos_low": 0.0, "pos_high": -90.0}
_YAW_BY_CODE = np.array([REGIME_YAW_DEG[r] for r in REGIMES])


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
