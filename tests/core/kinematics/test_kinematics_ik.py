"""Closed-form inverse kinematics (eqs. 4-14): IK then FK, golden poses, unreachable targets, shapes."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from weaver_sandbox.core.kinematics import (
    TIBIA_DOWN,
    TIBIA_UP,
    control_angles_to_direction,
    forward_kinematics,
    inverse_kinematics,
    inverse_kinematics_direction,
    joint_positions,
    nominal_stance_q,
    tarsus_direction,
)
from weaver_sandbox.core.robot import WEAVER

G = WEAVER.leg
LOWER, UPPER = np.array(WEAVER.joint_lower_rad), np.array(WEAVER.joint_upper_rad)
LEGS = WEAVER.legs
DEG30 = np.radians(30.0)


def _angle_between(a, b):
    """Angle (rad) between unit vectors, accurate near 0."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def _random_targets(rng, n):
    """Foot positions in a box around the workspace and control angles in +-30 deg."""
    p = rng.uniform([-0.2, 0.0, -0.05], [0.2, 0.35, 0.3], size=(n, 3))
    return p, rng.uniform(-DEG30, DEG30, n), rng.uniform(-DEG30, DEG30, n)


@pytest.mark.parametrize("tibia", [TIBIA_UP, TIBIA_DOWN])
@pytest.mark.parametrize("leg", LEGS, ids=[m.name for m in LEGS])
def test_ik_then_fk_reproduces_reachable_targets(leg, tibia):
    rng = np.random.default_rng(leg.index)
    p, delta, beta = _random_targets(rng, 4000)
    res = inverse_kinematics(p, delta, beta, leg, tibia=tibia)
    ok = res.reachable
    assert ok.mean() > 0.25 and (~ok).mean() > 0.05  # both cases exercised
    q = res.q_rad[ok]
    assert np.max(np.linalg.norm(forward_kinematics(q) - p[ok], axis=-1)) < 1e-9
    wanted = control_angles_to_direction(delta[ok], beta[ok], leg)
    assert np.max(_angle_between(tarsus_direction(q), wanted)) < 1e-9
    assert np.all(q[:, 3] <= 0.0) if tibia == TIBIA_UP else np.all(q[:, 3] >= 0.0)
    assert np.all(np.cos(q[:, 0]) >= 0.0)  # coxa_t link points outward (y2 > 0 side)
    assert np.all(joint_positions(q)[:, 2, 1] >= 0.0)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, 5, elements=st.floats(0.001, 0.999)))
def test_ik_recovers_joint_angles_of_any_pose_within_limits(u):
    """Property: for q inside the joint limits, IK of (FK(q), tarsus direction(q)) gives back q."""
    q = LOWER + u * (UPPER - LOWER)
    tibia = TIBIA_UP if q[3] <= 0.0 else TIBIA_DOWN
    res = inverse_kinematics_direction(forward_kinematics(q), tarsus_direction(q), tibia=tibia)
    assert res.reachable and res.within_limits
    np.testing.assert_allclose(forward_kinematics(res.q_rad), forward_kinematics(q), atol=1e-9)
    assert _angle_between(tarsus_direction(res.q_rad), tarsus_direction(q)) < 1e-9
    if abs(q[3]) > 1e-3 and np.cos(q[1]) > 1e-3:  # away from the knee-straight and q2 = +-90 deg singularities
        np.testing.assert_allclose(res.q_rad, q, atol=1e-6)


@settings(max_examples=200, deadline=None)
@given(st.floats(-DEG30, DEG30), st.floats(-DEG30, DEG30), st.sampled_from(LEGS),
       st.sampled_from([TIBIA_UP, TIBIA_DOWN]),
       arrays(np.float64, 3, elements=st.floats(-0.3, 0.3)))
def test_ik_result_is_consistent_whatever_the_target(delta, beta, leg, tibia, p):
    """Property: angles always finite; reachable targets are met, unreachable ones are flagged."""
    res = inverse_kinematics(p, delta, beta, leg, tibia=tibia)
    assert np.all(np.isfinite(res.q_rad))
    err = np.linalg.norm(forward_kinematics(res.q_rad) - p)
    if res.reachable:
        assert err < 1e-9
    else:
        assert err > 1e-6


def test_golden_nominal_stance_by_hand():
    """Nominal foot (0, y, z), tarsus vertical: planar two-link problem solved by hand in the y2-z2 plane."""
    _, y, z = WEAVER.nominal_foot_coxa_m
    ty, tz = y - G.coxa_t_m, (z - G.tarsus_m) - G.coxa_m  # tarsus joint relative to the femur joint o4
    r = np.hypot(ty, tz)
    knee = np.arccos((G.femur_m**2 + G.tibia_m**2 - r**2) / (2 * G.femur_m * G.tibia_m))
    q4 = -(np.pi - knee)  # tibia up: knee above the chord
    lift = -np.arctan2(tz, ty) + np.arccos((G.femur_m**2 + r**2 - G.tibia_m**2) / (2 * G.femur_m * r))
    q3 = lift  # femur elevation above the horizontal (z2 down, so "up" is -z2)
    q5 = -np.pi / 2 - q3 - q4  # total pitch q3 + q4 + q5 = -90 deg: tarsus straight down
    q = nominal_stance_q()
    assert q.shape == (6, 5)
    np.testing.assert_allclose(q, np.tile([0.0, 0.0, q3, q4, q5], (6, 1)), atol=1e-12)
    if WEAVER.nominal_foot_coxa_m == (0.0, 0.175, 0.15):  # the numbers quoted in robot.py's comment
        np.testing.assert_allclose(np.degrees(q[0, 2:]), [68.525, -101.276, -57.249], atol=1e-3)


def test_golden_poses():
    reach = G.coxa_t_m + G.femur_m + G.tibia_m + G.tarsus_m
    # stretched leg, tarsus horizontal (u_z = 0, the denominators of eqs. 8-9 vanish) and exactly at D = 1
    res = inverse_kinematics_direction([0.0, reach, G.coxa_m], [0.0, 1.0, 0.0])
    assert res.reachable
    np.testing.assert_allclose(res.q_rad, np.zeros(5), atol=1e-7)
    # the FK test's pose: knee bent 90 deg, tibia and tarsus straight down
    res = inverse_kinematics_direction([0.0, G.coxa_t_m + G.femur_m, G.coxa_m + G.tibia_m + G.tarsus_m], [0, 0, 1])
    np.testing.assert_allclose(res.q_rad, [0.0, 0.0, 0.0, -np.pi / 2, 0.0], atol=1e-12)
    # coxa yawed 30 deg forward (toward -x2): the whole leg turns with it
    q = np.array([0.5236, 0.0, 0.3, -1.0, -0.8])
    res = inverse_kinematics_direction(forward_kinematics(q), tarsus_direction(q))
    np.testing.assert_allclose(res.q_rad, q, atol=1e-12)


def test_tibia_up_is_the_standing_configuration_allowed_by_the_limits():
    p, down = np.array(WEAVER.nominal_foot_coxa_m), np.array([0.0, 0.0, 1.0])
    up = inverse_kinematics_direction(p, down, TIBIA_UP)
    dn = inverse_kinematics_direction(p, down, TIBIA_DOWN)
    assert up.ok and dn.reachable and not dn.within_limits
    np.testing.assert_allclose(forward_kinematics(dn.q_rad), p, atol=1e-12)
    for res, knee_above in ((up, True), (dn, False)):
        o = joint_positions(res.q_rad)
        femur, knee, tarsus = o[2], o[3], o[4]
        chord_z = femur[2] + (tarsus[2] - femur[2]) * (knee[1] - femur[1]) / (tarsus[1] - femur[1])
        assert (knee[2] < chord_z) == knee_above  # z2 points down: "above" is smaller z2


def test_nominal_stance_tarsi_vertical_and_feet_in_place():
    q = nominal_stance_q()
    np.testing.assert_allclose(forward_kinematics(q), np.tile(WEAVER.nominal_foot_coxa_m, (6, 1)), atol=1e-12)
    np.testing.assert_allclose(tarsus_direction(q), np.tile([0.0, 0.0, 1.0], (6, 1)), atol=1e-12)
    assert np.all((q >= LOWER) & (q <= UPPER))


def test_unreachable_targets_are_flagged_with_finite_clamped_angles():
    down = [0.0, 0.0, 1.0]
    far = inverse_kinematics_direction([0.0, 1.0, 0.2], down)
    assert not far.reachable and not far.ok and np.all(np.isfinite(far.q_rad))
    assert abs(far.q_rad[3]) < 1e-12  # clamped to a stretched knee, pointing at the target
    # tarsus joint on top of the femur joint: closer than |L_F - L_TI|
    near = inverse_kinematics_direction([0.0, G.coxa_t_m, G.coxa_m + G.tarsus_m], down)
    assert not near.reachable and np.all(np.isfinite(near.q_rad))
    batch = inverse_kinematics_direction([[0.0, 0.22, 0.15], [0.0, 1.0, 0.2]], down)
    np.testing.assert_array_equal(batch.reachable, [True, False])


def test_bad_input_raises_clear_errors():
    with pytest.raises(ValueError, match="finite"):
        inverse_kinematics_direction([np.nan, 0.2, 0.1], [0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="non-zero"):
        inverse_kinematics_direction([0.0, 0.2, 0.1], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="tibia"):
        inverse_kinematics_direction([0.0, 0.2, 0.1], [0.0, 0.0, 1.0], tibia="sideways")
    with pytest.raises(ValueError, match="unknown leg"):
        inverse_kinematics([0.0, 0.2, 0.1], 0.0, 0.0, "front_center")


def test_batch_shapes_over_legs_and_time():
    rng = np.random.default_rng(7)
    n = 5
    q0 = np.tile(nominal_stance_q(), (n, 1, 1)) + rng.uniform(-0.1, 0.1, size=(n, 6, 5))
    p, d = forward_kinematics(q0), tarsus_direction(q0)
    res = inverse_kinematics_direction(p, d)
    assert res.q_rad.shape == (n, 6, 5) and res.reachable.shape == (n, 6) and res.within_limits.shape == (n, 6)
    np.testing.assert_allclose(res.q_rad, q0, atol=1e-9)
    # the same through control angles, one leg per column
    delta, beta = rng.uniform(-0.3, 0.3, size=(2, n, 6))
    target = np.broadcast_to(WEAVER.nominal_foot_coxa_m, (n, 6, 3)) - [0.0, 0.04, 0.0]
    res = inverse_kinematics(target, delta, beta, LEGS)
    assert res.q_rad.shape == (n, 6, 5) and np.all(res.reachable)
    for leg_i, leg in enumerate(LEGS):
        one = inverse_kinematics(target[2, leg_i], delta[2, leg_i], beta[2, leg_i], leg)
        np.testing.assert_allclose(res.q_rad[2, leg_i], one.q_rad, atol=1e-15)
    single = inverse_kinematics_direction(WEAVER.nominal_foot_coxa_m, [0, 0, 1])
    assert single.q_rad.shape == (5,) and single.reachable.shape == ()
