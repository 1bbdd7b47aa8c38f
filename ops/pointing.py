"""Quaternion algebra and the pointing frames shared by ops.attitude and ops.targets (GLAS memo, seed 002).

Moved out of :mod:`ops.attitude` so that attitude (which applies targets of opportunity) and targets
(which need the orbit frame and the quaternion algebra) both build on this module instead of importing
each other; ``ops.attitude`` re-exports every name, so ``attitude.quat_from_dcm`` etc. still work.

Conventions (DESIGN.md "Quaternions", "Orbit frame for pointing"; the full statement is in the
:mod:`ops.attitude` docstring): scalar last ``(q_x, q_y, q_z, q_w)``, ``q_B_A`` in the Shuster/CCSDS sense
(``v_B = M(q_B_A) · v_A``), Shuster's product ``q_C_A = q_C_B ⊗ q_B_A`` (Shuster 1993 eq. 173),
``q_w ≥ 0``. Orbit frame: ``Z_o`` = WGS84 geodetic nadir, ``X_o = V_h/|V_h|``, ``Y_o = Z_o × X_o``
(GCRF components). Body frame ``q_B_O = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(β)``, boresight body +Z.
Angles in radians, epochs TT s since J2000.0, positions m and velocities m/s in GCRF.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ops import frames as _frames
from ops import geodesy as _geo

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


def lagrange_quaternions(t_rec_s, q_rec, t_s, degree: int) -> np.ndarray:
    """(M,4) unit quaternions at ``t_s`` (s, the records' time axis) by component-wise Lagrange
    interpolation of degree ``min(degree, N - 1)`` over the nearest records (centred stencil, signs
    aligned with the stencil's first record), normalised: CCSDS AEM ``INTERPOLATION_METHOD = LAGRANGE``
    (products.ccsds.aem). Degree 1 is linear between neighbours. The stencil is chosen here, the sums
    run compiled one query at a time (:func:`_lagrange_quat_kernel`); the same arithmetic vectorised
    in numpy is the reference in tests/test_aem.py."""
    t_rec = np.ascontiguousarray(t_rec_s, dtype=float)
    q_rec = np.ascontiguousarray(q_rec, dtype=float)
    t = np.ascontiguousarray(t_s, dtype=float)
    n = t_rec.size
    if n == 1:
        return np.repeat(q_rec[:1], t.size, axis=0)
    m = int(min(max(int(degree), 1), n - 1)) + 1
    if m == 2:
        start = np.clip(np.searchsorted(t_rec, t, side="right") - 1, 0, n - 2)
    else:
        start = np.clip(np.searchsorted(t_rec, t) - m // 2, 0, n - m)
    out = np.empty((t.size, 4))
    _lagrange_quat_kernel(t_rec, q_rec, t, np.ascontiguousarray(start, dtype=np.int64), m, out)
    return out


@njit(cache=True)
def _lagrange_quat_kernel(t_rec, q_rec, t, start, m, out):
    """Lagrange weights w_j = Π_{i≠j} (t − x_i)/(x_j − x_i) over the m records from ``start[k]``, a
    record's sign flipped where its dot product with the stencil's first record is negative, the
    weighted sum normalised into ``out[k]``."""
    for k in range(t.size):
        s0 = start[k]
        tk = t[k]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        for j in range(m):
            xj = t_rec[s0 + j]
            w = 1.0
            for i in range(m):
                if i != j:
                    xi = t_rec[s0 + i]
                    w *= (tk - xi) / (xj - xi)
            dot = (q_rec[s0 + j, 0] * q_rec[s0, 0] + q_rec[s0 + j, 1] * q_rec[s0, 1]
                   + q_rec[s0 + j, 2] * q_rec[s0, 2] + q_rec[s0 + j, 3] * q_rec[s0, 3])
            if dot < 0.0:
                w = -w
            a0 += w * q_rec[s0 + j, 0]
            a1 += w * q_rec[s0 + j, 1]
            a2 += w * q_rec[s0 + j, 2]
            a3 += w * q_rec[s0 + j, 3]
        nrm = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3)
        out[k, 0] = a0 / nrm
        out[k, 1] = a1 / nrm
        out[k, 2] = a2 / nrm
        out[k, 3] = a3 / nrm


# ----------------------------------------------------------------------------------------- frames
def gcrf_to_itrf_matrices(t_tt_s) -> np.ndarray:
    """(N,3,3) ``M_ITRF_GCRF`` (``r_ITRF = M @ r_GCRF``), IAU 2006/2000A with IERS EOP (ops.frames).

    For many epochs the slowly varying parts (Q = ``rc2i`` and W = ``rpom``) are evaluated exactly on
    a 60 s grid and interpolated linearly, and the Earth rotation angle linearly in time between the
    grid points (it is linear in UT1, up to the sub-daily tidal UT1 terms). Against the exact matrices
    of every epoch over a day at 1 s: 1.4e-5 arcsec about the pole, 8e-9 about the other axes
    (tests/test_frames_orekit.py::test_day_of_matrices_on_the_grid_equals_the_exact_ones) — the exact
    path's own jitter: it takes the UT1 epoch from the MJD in float days (0.6 µs resolution); with a
    two-part epoch the two agree to 2.5e-7 arcsec (measured, not adopted: 0.5 mm at the orbit)."""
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
