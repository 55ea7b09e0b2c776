"""Forward kinematics against table I by hand."""

import numpy as np

from weaver_sandbox.core.kinematics import feet_in_body, forward_kinematics, joint_positions
from weaver_sandbox.core.robot import WEAVER

L = WEAVER.leg


def test_stretched_leg_points_along_y2():
    np.testing.assert_allclose(
        forward_kinematics(np.zeros(5)),
        [0.0, L.coxa_t_m + L.femur_m + L.tibia_m + L.tarsus_m, L.coxa_m], atol=1e-12)


def test_tibia_down_puts_foot_below_coxa_z2_positive():
    p = forward_kinematics([0.0, 0.0, 0.0, -np.pi / 2, 0.0])
    np.testing.assert_allclose(p, [0.0, L.coxa_t_m + L.femur_m, L.coxa_m + L.tibia_m + L.tarsus_m], atol=1e-12)


def test_vectorised_over_legs_and_batches():
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, size=(7, 6, 5))
    p = forward_kinematics(q)
    assert p.shape == (7, 6, 3)
    np.testing.assert_allclose(p[3, 2], forward_kinematics(q[3, 2]))
    # link lengths are preserved whatever the angles
    j = joint_positions(q)
    np.testing.assert_allclose(np.linalg.norm(j[..., 5, :] - j[..., 4, :], axis=-1), L.tarsus_m)
    np.testing.assert_allclose(np.linalg.norm(j[..., 3, :] - j[..., 2, :], axis=-1), L.femur_m)
    assert feet_in_body(q).shape == (7, 6, 3)
