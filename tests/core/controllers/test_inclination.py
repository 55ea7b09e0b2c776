"""Inclination posture plug-in: eqs. (15)-(19) on slopes of any heading, synthesised observations."""

import numpy as np
import pytest

from weaver_sandbox.core.controllers import build_controller, registry
from weaver_sandbox.core.controllers.inclination import InclinationParams, rot_x, rot_y
from weaver_sandbox.core.estimation import ground_inclination, rotvec_to_matrix
from weaver_sandbox.core.gait import gait_to_coxa, nominal_feet_body
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.kinematics import (
    body_from_coxa,
    coxa_from_body_vectors,
    forward_kinematics,
    inverse_kinematics_direction,
    tarsus_direction,
)
from weaver_sandbox.core.robot import WEAVER

DT = 1.0 / 38.0
H = WEAVER.nominal_body_height_m
K1, K2 = 0.35, 0.75
SLOPES_DEG = (10, 20, 30)
HEADINGS_DEG = (0, 45, 90, 180)


def slope_rotvec(slope_deg, heading_deg):
    """(q_inc_r, q_inc_p, 0): the ground rises toward ``heading`` (deg from x1, counter-clockwise)."""
    a, psi = np.radians(slope_deg), np.radians(heading_deg)
    return a * np.array([np.sin(psi), -np.cos(psi), 0.0])


def prescribed(theta):
    """Eqs. (16)-(18): body rotation relative to the ground (back toward level by k1 of the slope) and the
    CoM shift (the normal [0, 0, h] turned toward the vertical by k2 of the slope), in G; one rotation
    about the slope's horizontal axis (equal to the paper's Rot_y Rot_x for pure pitch or roll)."""
    r_gd = rotvec_to_matrix(-K1 * theta)
    h = np.array([0.0, 0.0, H])
    shift = rotvec_to_matrix(-K2 * theta) @ h - h
    return r_gd, shift


@pytest.mark.parametrize("heading_deg", (0, 90, 180, 270))
def test_pure_pitch_and_roll_slopes_give_the_papers_rot_y_rot_x_exactly(heading_deg):
    theta = slope_rotvec(25, heading_deg)
    r_gd, shift = prescribed(theta)
    np.testing.assert_allclose(r_gd, rot_y(-K1 * theta[1]) @ rot_x(-K1 * theta[0]), atol=1e-12)
    h = np.array([0.0, 0.0, H])
    np.testing.assert_allclose(shift, rot_y(-K2 * theta[1]) @ rot_x(-K2 * theta[0]) @ h - h, atol=1e-12)
    # eq. (17) numbers for walking straight up (heading 0): dx = h sin(k2 a) forward, dz = h (cos(k2 a) - 1)
    if heading_deg == 0:
        a = np.radians(25)
        np.testing.assert_allclose(shift, [H * np.sin(K2 * a), 0.0, H * (np.cos(K2 * a) - 1)], atol=1e-12)


def imu_of(r_wb):
    """Roll and pitch (ZYX) the IMU reports for a body attitude."""
    return float(np.arctan2(r_wb[2, 1], r_wb[2, 2])), float(-np.arcsin(r_wb[2, 0]))


def world_scene(theta, r_gd, shift):
    """World attitude of the body and the feet in the body frame for a body at pose (r_gd, shift) in G."""
    r_wg = rotvec_to_matrix(theta)  # tilts vertical onto the ground normal
    r_wd = r_wg @ r_gd
    feet_d = (nominal_feet_body() - shift) @ r_gd  # footholds fixed on the ground plane z_G = -H
    return r_wd, feet_d


def obs(roll, pitch, q=None, t=0.0):
    q = np.zeros((6, 5)) if q is None else q
    return Observation(t_s=t, q_rad=q, current_a=np.zeros((6, 5)), torque_nm=np.zeros((6, 5)),
                       imu_roll_rad=roll, imu_pitch_rad=pitch)


def angle_deg(a, b):
    a, b = np.asarray(a) / np.linalg.norm(a, axis=-1, keepdims=True), np.asarray(b) / np.linalg.norm(b)
    return np.degrees(np.arccos(np.clip(a @ b, -1, 1)))


def test_estimate_is_the_world_slope_whatever_the_body_pose():
    """Eq. (15) combines IMU and feet: the same slope is found for a level, parallel or posed body."""
    rng = np.random.default_rng(7)
    theta = slope_rotvec(20, 45)
    # any pose without a turn about the ground normal (a turn changes the body's heading on the slope)
    for r_gd in (np.eye(3), prescribed(theta)[0], rotvec_to_matrix([*rng.normal(scale=0.15, size=2), 0.0])):
        r_wd, feet = world_scene(theta, r_gd, np.zeros(3))
        est = ground_inclination(*imu_of(r_wd), feet, np.ones(6, bool))
        np.testing.assert_allclose(est.rotvec_g[:2], theta[:2], atol=1e-9)
    # only stance feet count: a swinging foot in the air does not tilt the plane
    r_wd, feet = world_scene(theta, np.eye(3), np.zeros(3))
    feet[[1, 3, 5], 2] += 0.04
    est = ground_inclination(*imu_of(r_wd), feet, np.array([1, 0, 1, 0, 1, 0], bool))
    np.testing.assert_allclose(est.rotvec_g[:2], theta[:2], atol=1e-9)


@pytest.mark.parametrize("slope_deg", SLOPES_DEG)
@pytest.mark.parametrize("heading_deg", HEADINGS_DEG)
def test_posture_converges_to_the_prescribed_pose_with_vertical_tarsi(slope_deg, heading_deg):
    """The body follows the command (robot at D each tick): pose -> eqs. 16-18, tarsus -> world down."""
    post = registry.make("inclination", dt_s=DT)
    theta = slope_rotvec(slope_deg, heading_deg)
    r_gd, shift = np.eye(3), np.zeros(3)  # starts parallel to the ground
    stance = np.ones(6, bool)
    for k in range(int(10.0 / DT)):
        r_wd, feet = world_scene(theta, r_gd, shift)
        pose = post.step(obs(*imu_of(r_wd), t=k * DT), feet, stance, DT)
        r_gd, shift = pose.rotation, pose.translation_m
    want_r, want_shift = prescribed(theta)
    np.testing.assert_allclose(pose.rotation, want_r, atol=1e-6)
    np.testing.assert_allclose(pose.translation_m, want_shift, atol=1e-6)
    assert pose.info["inclination_pitch_rad"] == pytest.approx(theta[1], abs=1e-6)
    assert pose.info["inclination_roll_rad"] == pytest.approx(theta[0], abs=1e-6)
    r_wd, _ = world_scene(theta, pose.rotation, pose.translation_m)
    assert angle_deg(r_wd @ pose.tarsus_dir_body, [0, 0, -1]) < 2.0
    # for a pure pitch or roll slope the tarsus tilt relative to the body is (1 - k1) q_inc (eq. 19)
    if heading_deg in (0, 90, 180):
        assert angle_deg(pose.tarsus_dir_body, [0, 0, -1]) == pytest.approx((1 - K1) * slope_deg, abs=1e-6)
    # the CoM moves uphill: the shift has a positive component along the uphill direction
    uphill = np.array([np.cos(np.radians(heading_deg)), np.sin(np.radians(heading_deg))])
    assert shift[:2] @ uphill == pytest.approx(H * np.sin(K2 * np.radians(slope_deg)), rel=0.02)


@pytest.mark.parametrize("slope_deg", SLOPES_DEG)
@pytest.mark.parametrize("heading_deg", HEADINGS_DEG)
def test_stack_with_inclination_keeps_the_tarsus_links_vertical_in_the_world(slope_deg, heading_deg):
    """Full stack (position + inclination): the robot stands in the prescribed pose on the slope; the joint
    goals it returns put every tarsus link within 2 deg of world vertical and keep the feet where they are."""
    theta = slope_rotvec(slope_deg, heading_deg)
    r_gd, shift = prescribed(theta)
    r_wd, feet_d = world_scene(theta, r_gd, shift)
    roll, pitch = imu_of(r_wd)
    down_d = r_wd.T @ np.array([0.0, 0.0, -1.0])
    ik = inverse_kinematics_direction(gait_to_coxa(feet_d), coxa_from_body_vectors(down_d))
    assert ik.reachable.all()
    q_robot = ik.q_rad
    ctrl = build_controller("position", {}, True, {}, None, None, dt_s=DT)
    ctrl.reset(obs(roll, pitch, q_robot))
    for k in range(1, int(10.0 / DT)):
        q_goal = ctrl.step(obs(roll, pitch, q_robot, t=k * DT))
    rot = body_from_coxa()[:, :3, :3]
    tarsus_world = np.einsum("ij,ljk,lk->li", r_wd, rot, tarsus_direction(q_goal))
    assert angle_deg(tarsus_world, [0, 0, -1]).max() < 2.0
    feet_goal = gait_to_coxa(feet_d)
    err = np.linalg.norm(forward_kinematics(q_goal) - feet_goal, axis=-1)
    assert err[ik.within_limits].max() < 1e-6  # the goals reproduce the pose (a fixed point)
    # ASSUMED joint limits (robot.py): at 30 deg across the diagonal one tarsus needs ~-2.05 rad (limit -2.0);
    # the IK fallback then keeps the tarsus direction and moves that foot a little toward its nominal place
    assert err.max() < 0.01


def test_without_inclination_the_tarsus_stays_fixed_to_the_body():
    theta = slope_rotvec(20, 45)
    r_wd, feet_d = world_scene(theta, np.eye(3), np.zeros(3))  # body parallel to the ground
    roll, pitch = imu_of(r_wd)
    ik = inverse_kinematics_direction(gait_to_coxa(feet_d), np.array([0.0, 0.0, 1.0]))
    ctrl = build_controller("position", {}, False, None, None, None, dt_s=DT)
    ctrl.reset(obs(roll, pitch, ik.q_rad))
    for k in range(1, 40):
        q_goal = ctrl.step(obs(roll, pitch, ik.q_rad, t=k * DT))
    np.testing.assert_allclose(tarsus_direction(q_goal), np.tile([0, 0, 1.0], (6, 1)), atol=1e-9)
    np.testing.assert_allclose(q_goal, ik.q_rad, atol=1e-9)


def test_filter_and_rate_limit_make_the_pose_change_smooth():
    p = InclinationParams(filter_tau_s=0.5, max_rate_rad_s=0.3)
    post = registry.make("inclination", dt_s=DT, **{k: getattr(p, k) for k in ("filter_tau_s", "max_rate_rad_s")})
    theta = slope_rotvec(30, 0)
    r_wd, feet = world_scene(theta, np.eye(3), np.zeros(3))  # a sudden slope under a body still parallel
    pitch_cmd = []
    for k in range(int(4 / DT)):
        pose = post.step(obs(*imu_of(r_wd), t=k * DT), feet, np.ones(6, bool), DT)
        pitch_cmd.append(pose.info["inclination_pitch_rad"])
    pitch_cmd = np.array(pitch_cmd)
    assert np.abs(np.diff(pitch_cmd)).max() <= 0.3 * DT + 1e-12
    assert np.all(np.diff(pitch_cmd) <= 1e-12)  # monotone toward -30 deg, no overshoot
    assert pitch_cmd[-1] == pytest.approx(theta[1], abs=1e-3)
    # fewer than three stance feet: the estimate is held
    held = post.step(obs(0.0, 0.0), feet, np.array([1, 0, 0, 0, 1, 0], bool), DT)
    assert held.info["inclination_pitch_rad"] == pytest.approx(pitch_cmd[-1], abs=1e-3)


def test_gains_are_validated():
    with pytest.raises(ValueError, match="k_p1 must be in"):
        registry.make("inclination", k_p1=1.5)
    with pytest.raises(ValueError, match="unknown parameter 'kp1'"):
        registry.make("inclination", kp1=0.3)
    with pytest.raises(ValueError, match="inclination_params given but inclination is off"):
        build_controller("position", {}, False, {"k_p1": 0.3})
