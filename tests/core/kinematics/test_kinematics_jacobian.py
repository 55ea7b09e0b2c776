"""Geometric Jacobian against finite differences of FK, and the static force estimates of eq. (3)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from weaver_sandbox.core.kinematics import (
    foot_force,
    foot_wrench,
    forward_kinematics,
    jacobian,
    joint_frames,
    nominal_stance_q,
)
from weaver_sandbox.core.robot import WEAVER

LOWER, UPPER = np.array(WEAVER.joint_lower_rad), np.array(WEAVER.joint_upper_rad)
angles = arrays(np.float64, 5, elements=st.floats(-np.pi, np.pi, allow_nan=False))


def _vee(skew):
    return np.array([skew[2, 1] - skew[1, 2], skew[0, 2] - skew[2, 0], skew[1, 0] - skew[0, 1]]) / 2.0


def _finite_difference_jacobian(q, h=1e-6):
    """Central differences of the foot position and of the end-effector orientation."""
    rot = joint_frames(q)[5, :3, :3]
    j = np.empty((6, 5))
    for k in range(5):
        dq = np.zeros(5)
        dq[k] = h
        j[:3, k] = (forward_kinematics(q + dq) - forward_kinematics(q - dq)) / (2 * h)
        d_rot = (joint_frames(q + dq)[5, :3, :3] - joint_frames(q - dq)[5, :3, :3]) / (2 * h)
        j[3:, k] = _vee(d_rot @ rot.T)  # dR/dq R^T = [omega]x
    return j


@settings(max_examples=60, deadline=None)
@given(angles)
def test_jacobian_matches_finite_differences(q):
    np.testing.assert_allclose(jacobian(q), _finite_difference_jacobian(q), atol=1e-8)


def test_jacobian_by_hand_for_stretched_leg():
    """q = 0: leg straight along y2 at height L_C; q1 about z2, q2 about the leg axis, q3..q5 about -x2."""
    g = WEAVER.leg
    j = jacobian(np.zeros(5))
    reach = g.coxa_t_m + g.femur_m + g.tibia_m + g.tarsus_m
    expected = np.zeros((6, 5))
    expected[0, 0] = -reach  # z2 x (0, reach, L_C) = (-reach, 0, 0)
    expected[2, 2:] = -np.array([g.femur_m + g.tibia_m + g.tarsus_m, g.tibia_m + g.tarsus_m, g.tarsus_m])
    expected[3:, 0] = [0, 0, 1]
    expected[3:, 1] = [0, 1, 0]
    expected[3:, 2:] = np.array([-1.0, 0.0, 0.0])[:, None]
    np.testing.assert_allclose(j, expected, atol=1e-12)


def test_jacobian_batch_shapes():
    rng = np.random.default_rng(3)
    q = rng.uniform(LOWER, UPPER, size=(4, 6, 5))
    j = jacobian(q)
    assert jacobian(q[0, 0]).shape == (6, 5)
    assert jacobian(q[0]).shape == (6, 6, 5)
    assert j.shape == (4, 6, 6, 5)
    np.testing.assert_allclose(j[2, 4], jacobian(q[2, 4]))


def test_foot_force_recovers_a_known_point_force():
    rng = np.random.default_rng(4)
    q = rng.uniform(LOWER, UPPER, size=(200, 5))
    f_true = rng.normal(0.0, 20.0, size=(200, 3))
    tau = np.einsum("...ji,...j->...i", jacobian(q)[..., :3, :], f_true)  # M_q = J_v^T F
    np.testing.assert_allclose(foot_force(q, tau), f_true, atol=1e-9)
    # a small damping barely changes a well-conditioned estimate
    np.testing.assert_allclose(foot_force(q[:1], tau[:1], damping=1e-6), f_true[:1], atol=1e-4)


def test_foot_force_sign_convention_standing_foot_pushes_down():
    """F is what the foot exerts on the ground: standing, F_z2 > 0 and the femur servo drives down (q3 < 0)."""
    q = nominal_stance_q()[1]
    f_on_ground = np.array([0.0, 0.0, WEAVER.weight_n / 6.0])
    tau = jacobian(q)[:3, :].T @ f_on_ground
    assert tau[2] < 0.0  # positive q3 lifts the femur, so pushing the foot down needs negative torque
    np.testing.assert_allclose(foot_force(q, tau), f_on_ground, atol=1e-9)


def test_foot_force_least_squares_ignores_unexplained_torque():
    """Torques outside range(J_v^T) (e.g. leg weight, friction) are projected away, not amplified."""
    q = nominal_stance_q()[0]
    j_v = jacobian(q)[:3, :]
    f_true = np.array([3.0, -4.0, 12.0])
    _, _, vt = np.linalg.svd(j_v)
    disturbance = vt[3:].T @ np.array([0.7, -0.4])  # orthogonal to every J_v^T F
    np.testing.assert_allclose(foot_force(q, j_v.T @ f_true + disturbance), f_true, atol=1e-9)


def test_foot_force_near_singularity_stays_finite_and_damping_bounds_it():
    """Stretched leg: force along the leg axis y2 is unobservable; pinv drops it, damping keeps F bounded."""
    q_sing = np.zeros(5)
    tau = np.array([0.1, 0.2, -0.3, 0.05, 0.01])
    f0 = foot_force(q_sing, tau)
    assert np.all(np.isfinite(f0)) and abs(f0[1]) < 1e-9
    q_near = np.array([0.0, 0.0, 0.0, -1e-7, 0.0])
    f_undamped = foot_force(q_near, tau)
    f_damped = foot_force(q_near, tau, damping=0.01)
    assert np.linalg.norm(f_undamped) > 1e4  # near singular: torque noise blows up
    assert np.linalg.norm(f_damped) < 100.0
    with pytest.raises(ValueError):
        foot_force(q_near, tau, damping=-1.0)


def test_foot_wrench_is_the_minimum_norm_solution_of_eq3():
    rng = np.random.default_rng(5)
    q = rng.uniform(LOWER, UPPER, size=(50, 5))
    j = jacobian(q)
    tau = rng.normal(0.0, 1.0, size=(50, 5))
    w = foot_wrench(q, tau)
    assert w.shape == (50, 6)
    np.testing.assert_allclose(np.einsum("...ji,...j->...i", j, w), tau, atol=1e-9)  # J^T w = M_q
    # minimum norm: w lies in range(J), i.e. is orthogonal to the null space of J^T
    for jk, wk in zip(j, w, strict=True):
        null = np.linalg.svd(jk.T)[2][-1]
        assert abs(null @ wk) < 1e-9
    # a wrench already in range(J) is recovered exactly, a pure force in general is not
    w_true = np.einsum("...ij,...j->...i", j, rng.normal(size=(50, 5)))
    np.testing.assert_allclose(foot_wrench(q, np.einsum("...ji,...j->...i", j, w_true)), w_true, atol=1e-9)
    f_only = np.concatenate([rng.normal(size=(50, 3)), np.zeros((50, 3))], axis=-1)
    tau_f = np.einsum("...ji,...j->...i", j, f_only)
    assert np.max(np.abs(foot_wrench(q, tau_f) - f_only)) > 1e-3
    np.testing.assert_allclose(foot_force(q, tau_f), f_only[:, :3], atol=1e-9)
