"""The quaternion and frame conventions of DESIGN.md, proven against direction-cosine matrices.

Independent references: scipy's Rotation (a separate quaternion implementation), DCMs written out by
hand from the definition of a frame rotation (Shuster 1993 eq. 4: rows are the new axes), and the GLAS
memo's own yaw-case formulas (seed 002, "Pointing at Targets of Opportunity", step 4).
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ops import attitude as A

RNG = np.random.default_rng(20260912)
TIGHT = 1e-14  # double-precision round-off on unit-norm products of a few terms


def _random_q(n):
    return Rotation.random(n, random_state=7).as_quat()


def _frame_dcm_x(b):
    """Rows = axes of a frame rotated by b about its X axis, written in the old frame."""
    c, s = np.cos(b), np.sin(b)
    return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])


def _frame_dcm_y(b):
    c, s = np.cos(b), np.sin(b)
    return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])


def _frame_dcm_z(b):
    c, s = np.cos(b), np.sin(b)
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def test_dcm_from_quat_is_transpose_of_scipy_matrix():
    q = _random_q(200)
    m = A.dcm_from_quat(q)
    ref = Rotation.from_quat(q).as_matrix().transpose(0, 2, 1)
    assert np.abs(m - ref).max() < TIGHT * 10
    # rows of M are B's axes in A: the rotation carrying A's axes onto B's maps e_i to row i
    e = Rotation.from_quat(q).apply(np.eye(3)[0])
    assert np.abs(m[:, 0, :] - e).max() < TIGHT * 10


def test_quat_from_dcm_inverts_including_near_half_turns():
    q = _random_q(200)
    # add rotations by ~180 deg about each axis, where the trace branch of Shepperd's method fails
    extra = Rotation.from_rotvec(np.array([[np.pi - 1e-9, 0, 0], [0, np.pi, 0], [0, 0, np.pi],
                                           [1.0, 1.0, 1.0]]) * 1.0).as_quat()
    q = np.vstack([q, extra])
    back = A.quat_from_dcm(A.dcm_from_quat(q))
    assert np.all(back[:, 3] >= 0)
    dot = np.abs(np.sum(back * q, axis=1))
    assert np.abs(dot - 1).max() < 1e-14
    ref = Rotation.from_matrix(A.dcm_from_quat(q).transpose(0, 2, 1)).as_quat()
    assert np.abs(np.abs(np.sum(ref * back, axis=1)) - 1).max() < 1e-14


def test_shuster_product_composes_dcms_and_is_reverse_hamilton():
    a, b = _random_q(100), Rotation.random(100, random_state=11).as_quat()
    c = A.quat_multiply_shuster(a, b)
    # M(a ⊗ b) = M(a) · M(b)
    assert np.abs(A.dcm_from_quat(c) - A.dcm_from_quat(a) @ A.dcm_from_quat(b)).max() < 1e-14
    # Hamilton product in reverse order (scipy composition r1 * r2 is Hamilton q1 q2)
    ham = (Rotation.from_quat(b) * Rotation.from_quat(a)).as_quat()
    assert np.abs(np.abs(np.sum(ham * c, axis=1)) - 1).max() < 1e-14


@pytest.mark.parametrize("axis,dcm", [(0, _frame_dcm_x), (1, _frame_dcm_y), (2, _frame_dcm_z)])
def test_elementary_quaternions_match_frame_rotation_dcms(axis, dcm):
    for ang in (-2.5, -0.3, 0.0, 0.7, 3.0):
        m = A.dcm_from_quat(A.quat_axis(axis, ang))[0]
        assert np.abs(m - dcm(ang)).max() < TIGHT * 10


def test_body_from_orbit_boresight_and_memo_yaw_cases():
    """DESIGN.md: positive roll tilts the boresight to −Y_o; the memo's ±90° formulas give the same attitude."""
    beta = np.deg2rad(np.array([-4.0, -0.5, 0.0, 1.0, 4.9]))
    for yaw_deg in (0.0, 180.0, -90.0, 90.0):
        q = A.quat_body_from_orbit(beta, np.deg2rad(yaw_deg))
        m = A.dcm_from_quat(q)
        # hand-built DCM: yaw about the rolled Z after roll about X_o
        ref = np.stack([_frame_dcm_z(np.deg2rad(yaw_deg)) @ _frame_dcm_x(b) for b in beta])
        assert np.abs(m - ref).max() < 1e-15 * 10
        bore_o = m[:, 2, :]  # body +Z written in the orbit frame
        expect = np.stack([np.zeros_like(beta), -np.sin(beta), np.cos(beta)], axis=1)
        assert np.abs(bore_o - expect).max() < 1e-15 * 10
    # memo, yaw 0 case: q = (sin β/2, 0, 0, cos β/2)
    memo0 = np.stack([np.sin(beta / 2), 0 * beta, 0 * beta, np.cos(beta / 2)], axis=1)
    assert np.abs(A.quat_body_from_orbit(beta, 0.0) - memo0).max() < 1e-15
    # memo, β' >= 32: q = (0, sin β/2, 0, cos β/2) ⊗ (0, 0, −sin π/4, cos π/4), yaw −90
    qy = np.stack([0 * beta, np.sin(beta / 2), 0 * beta, np.cos(beta / 2)], axis=1)
    memo_m90 = A.quat_multiply_shuster(qy, np.array([0, 0, -np.sin(np.pi / 4), np.cos(np.pi / 4)]))
    ours = A.quat_body_from_orbit(beta, np.deg2rad(-90.0))
    assert np.abs(np.abs(np.sum(memo_m90 * ours, axis=1)) - 1).max() < 1e-15 * 10
    # memo, β' <= −32: q = (0, −sin β/2, 0, cos β/2) ⊗ (0, 0, sin π/4, cos π/4), yaw +90
    qy = np.stack([0 * beta, -np.sin(beta / 2), 0 * beta, np.cos(beta / 2)], axis=1)
    memo_p90 = A.quat_multiply_shuster(qy, np.array([0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)]))
    ours = A.quat_body_from_orbit(beta, np.deg2rad(90.0))
    assert np.abs(np.abs(np.sum(memo_p90 * ours, axis=1)) - 1).max() < 1e-15 * 10


def test_roll_pitch_boresight_direction():
    beta, theta = np.deg2rad(3.0), np.deg2rad(-2.0)
    m = A.dcm_from_quat(A.quat_body_from_orbit(beta, np.deg2rad(180.0), theta))[0]
    ref = _frame_dcm_z(np.pi) @ _frame_dcm_y(theta) @ _frame_dcm_x(beta)
    assert np.abs(m - ref).max() < 1e-15 * 10
    expect = [np.sin(theta), -np.sin(beta) * np.cos(theta), np.cos(beta) * np.cos(theta)]
    assert np.abs(m[2] - expect).max() < 1e-15 * 10


def test_command_quaternion_composition_and_orbit_frame_axes():
    """q_B_GCRF = q_B_O ⊗ q_O_GCRF: the body boresight equals cos β n − sin β Y_o in GCRF."""
    t = 8.1e8 + np.arange(0.0, 6000.0, 7.0)
    w = 2 * np.pi / 5800.0
    r = 6.97e6 * np.stack([np.cos(w * t) * 0.1, np.cos(w * t), np.sin(w * t)], axis=1) / np.sqrt(1.01)
    v = 6.97e6 * w * np.stack([-np.sin(w * t) * 0.1, -np.sin(w * t), np.cos(w * t)], axis=1) / np.sqrt(1.01)
    m_o = A.orbit_frame_dcm(t, r, v)
    # orthonormal, right-handed; X_o horizontal along the velocity; Z_o within 0.2 deg of -r (geodetic vs geocentric)
    assert np.abs(m_o @ m_o.transpose(0, 2, 1) - np.eye(3)).max() < 1e-14
    assert np.abs(np.linalg.det(m_o) - 1).max() < 1e-14
    assert np.abs(np.einsum("ij,ij->i", m_o[:, 0], m_o[:, 2])).max() < 1e-15 * 10
    assert np.all(np.einsum("ij,ij->i", m_o[:, 0], v) > 0)
    geoc = -r / np.linalg.norm(r, axis=1, keepdims=True)
    ang = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", geoc, m_o[:, 2]), -1, 1)))
    assert ang.max() < 0.2 and ang.max() > 0.15  # geodetic/geocentric difference reaches ~0.19 deg
    beta = np.deg2rad(RNG.uniform(-5, 5, t.size))
    yaw = np.deg2rad(RNG.choice([0.0, 180.0, 90.0, -90.0], t.size))
    q = A.command_quaternions(t, r, v, beta, yaw)
    bore = A.boresight_gcrf(q)
    expect = np.cos(beta)[:, None] * m_o[:, 2] - np.sin(beta)[:, None] * m_o[:, 1]
    assert np.abs(bore - expect).max() < 1e-14
    # the composition in DCMs
    m_b = A.dcm_from_quat(q)
    ref = np.stack([_frame_dcm_z(y) @ _frame_dcm_x(b) for b, y in zip(beta, yaw)]) @ m_o
    assert np.abs(m_b - ref).max() < 1e-14
