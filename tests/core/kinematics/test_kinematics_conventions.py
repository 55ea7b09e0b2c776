"""What the control angles (delta, beta) and the b1, b2 of eqs. (8)-(10) mean for each of the six legs."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from weaver_sandbox.core.kinematics import (
    PAPER_B1_B2,
    body_from_coxa,
    control_angles_to_direction,
    control_frame_yaw,
    coxa_from_body_points,
    coxa_from_body_vectors,
    direction_to_control_angles,
    effective_b1_b2,
    forward_kinematics,
    gravity_direction_coxa,
    inverse_kinematics_direction,
    joint_frames,
    plane_angles,
    tarsus_direction,
    tarsus_offset_ratios,
)
from weaver_sandbox.core.robot import WEAVER

LEGS = WEAVER.legs
NAMES = [m.name for m in LEGS]
LEFT = [m for m in LEGS if m.side == "left"]
RIGHT = [m for m in LEGS if m.side == "right"]
G = WEAVER.leg


def _eq10_offset(delta, beta, b1, b2):
    """Eq. (10) with the brackets restored: (p_TA - p_foot) / L_TA."""
    sd, cd, sb, cb = np.sin(delta), np.cos(delta), np.sin(beta), np.cos(beta)
    return np.array([(sd * cb - b1 * sb) * b2, (sb + b1 * sd * cb) * b2, -cd * cb])


def test_control_frame_yaw_and_effective_b1_per_leg():
    expected_deg = {"front_left": -45, "middle_left": 0, "rear_left": 45,
                    "front_right": 45, "middle_right": 0, "rear_right": -45}
    np.testing.assert_allclose(np.degrees(control_frame_yaw(LEGS)), [expected_deg[n] for n in NAMES], atol=1e-12)
    b1, b2 = effective_b1_b2(LEGS)
    np.testing.assert_allclose(b1, [-1, 0, 1, 1, 0, -1], atol=1e-12)
    np.testing.assert_allclose(b2, [np.sqrt(0.5), 1, np.sqrt(0.5)] * 2, atol=1e-12)
    # the paper's printed b1 is the right-side convention; a bare leg type reproduces it literally
    for leg in RIGHT:
        assert control_frame_yaw(leg) == pytest.approx(float(control_frame_yaw(leg.leg_type)), abs=1e-12)
        assert leg.b1 == PAPER_B1_B2[leg.leg_type][0]
    # names and numbers resolve to the same mounts
    np.testing.assert_allclose(control_frame_yaw(NAMES), control_frame_yaw(LEGS))
    np.testing.assert_allclose(control_frame_yaw([m.index for m in LEGS]), control_frame_yaw(LEGS))


@settings(max_examples=100, deadline=None)
@given(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.sampled_from(LEGS))
def test_direction_is_minus_the_bracket_corrected_eq10(delta, beta, leg):
    b1, b2 = effective_b1_b2(leg)
    np.testing.assert_allclose(control_angles_to_direction(delta, beta, leg), -_eq10_offset(delta, beta, b1, b2),
                               atol=1e-12)
    d, b = direction_to_control_angles(control_angles_to_direction(delta, beta, leg), leg)
    np.testing.assert_allclose([d, b], [delta, beta], atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6))
def test_one_gravity_vector_gives_one_angle_pair_per_side(roll, pitch):
    """The proof of the convention: with the per-side b1, the three legs of a side need the same
    (delta, beta) to align with gravity, and the right side needs exactly the negated pair."""
    g = gravity_direction_coxa(roll, pitch)  # (6, 3)
    delta, beta = direction_to_control_angles(g, LEGS)
    left = [i for i, m in enumerate(LEGS) if m.side == "left"]
    right = [i for i, m in enumerate(LEGS) if m.side == "right"]
    np.testing.assert_allclose(delta[left], delta[left[0]], atol=1e-12)
    np.testing.assert_allclose(beta[left], beta[left[0]], atol=1e-12)
    np.testing.assert_allclose(delta[right], -delta[left[0]], atol=1e-12)
    np.testing.assert_allclose(beta[right], -beta[left[0]], atol=1e-12)


def test_paper_literal_b1_holds_for_right_legs_only():
    """Take the middle leg's angles for a tilted body and apply the printed b1 to the front/rear legs."""
    g = gravity_direction_coxa(0.2, 0.3)
    delta, beta = direction_to_control_angles(g, LEGS)
    for i, leg in enumerate(LEGS):
        literal = control_angles_to_direction(delta[i], beta[i], leg.leg_type)
        miss = np.arccos(np.clip(literal @ g[i], -1, 1))
        if leg.side == "right" or leg.leg_type == "middle":
            assert miss < 1e-7
        else:
            assert miss > 0.1  # front_left / rear_left: the printed sign turns the tarsus the wrong way


def test_control_angles_meaning_in_the_body_frame():
    """Pure pitch (nose down, +pitch): left legs delta = pitch, right legs delta = -pitch, beta = 0.
    Pure roll (left side up, +roll): left legs beta = roll, right legs beta = -roll, delta = 0."""
    sign = np.array([1.0 if m.side == "left" else -1.0 for m in LEGS])
    d, b = direction_to_control_angles(gravity_direction_coxa(0.0, 0.25), LEGS)
    np.testing.assert_allclose(d, 0.25 * sign, atol=1e-12)
    np.testing.assert_allclose(b, 0.0, atol=1e-12)
    d, b = direction_to_control_angles(gravity_direction_coxa(0.25, 0.0), LEGS)
    np.testing.assert_allclose(d, 0.0, atol=1e-12)
    np.testing.assert_allclose(b, 0.25 * sign, atol=1e-12)
    # beta > 0 swings the foot inward (toward the body, -y2) for every leg
    for leg in LEGS:
        assert control_angles_to_direction(0.0, 0.3, leg)[1] < 0.0


def test_gravity_and_vector_transforms():
    np.testing.assert_allclose(gravity_direction_coxa(0.0, 0.0), np.tile([0, 0, 1.0], (6, 1)), atol=1e-15)
    rng = np.random.default_rng(2)
    v = rng.normal(size=(4, 6, 3))
    p = rng.normal(size=(4, 6, 3))
    h = body_from_coxa()
    # a free vector transforms like a difference of points
    np.testing.assert_allclose(coxa_from_body_vectors(v), coxa_from_body_points(p + v) - coxa_from_body_points(p),
                               atol=1e-12)
    np.testing.assert_allclose(np.einsum("lij,...lj->...li", h[:, :3, :3], coxa_from_body_vectors(v)), v, atol=1e-12)
    assert coxa_from_body_vectors([0.0, 0.0, -1.0]).shape == (6, 3)
    assert gravity_direction_coxa(np.zeros(7), np.zeros(7)).shape == (7, 6, 3)


def test_a1_a2_are_ratios_of_the_tarsus_offset_and_the_printed_denominator_is_wrong():
    """Eq. (5) holds for the tarsus joint iff tan q2 = a1 c1 + a2 s1 with a1 = u_x/u_z, a2 = u_y/u_z."""
    rng = np.random.default_rng(11)
    q = rng.uniform(WEAVER.joint_lower_rad, WEAVER.joint_upper_rad, size=(500, 5))
    q[:, 1] = np.clip(q[:, 1], -1.4, 1.4)
    a1, a2 = tarsus_offset_ratios(tarsus_direction(q))
    np.testing.assert_allclose(np.tan(q[:, 1]), a1 * np.cos(q[:, 0]) + a2 * np.sin(q[:, 0]), atol=1e-9)
    # the printed eq. (8)-(9): same numerators times L_TA over (-c_d c_b L_TA - L_C), here for middle legs
    leg = LEGS[1]
    delta, beta = 0.3, 0.2
    u = _eq10_offset(delta, beta, 0.0, 1.0)
    a1_printed = u[0] * G.tarsus_m / (-np.cos(delta) * np.cos(beta) * G.tarsus_m - G.coxa_m)
    a2_printed = u[1] * G.tarsus_m / (-np.cos(delta) * np.cos(beta) * G.tarsus_m - G.coxa_m)
    p = np.array([0.02, 0.2, 0.14])
    q1_ok, q2_ok = plane_angles(p, control_angles_to_direction(delta, beta, leg))
    q1_pr = np.arctan2(a1_printed * (p[2] - G.coxa_m) - p[0], p[1] - a2_printed * (p[2] - G.coxa_m))
    q2_pr = np.arctan(a1_printed * np.cos(q1_pr) + a2_printed * np.sin(q1_pr))
    normal = joint_frames([q1_pr, q2_pr, 0, 0, 0])[2, :3, 2]
    assert abs(normal @ u) > 0.05  # with -L_C the tarsus offset is not in the leg plane
    normal_ok = joint_frames([q1_ok, q2_ok, 0, 0, 0])[2, :3, 2]
    assert abs(normal_ok @ u) < 1e-12


def test_eq4_plane_normal_is_z4():
    q = np.array([0.3, -0.4, 0.5, -0.6, 0.2])
    c1, s1, c2, s2 = np.cos(q[0]), np.sin(q[0]), np.cos(q[1]), np.sin(q[1])
    np.testing.assert_allclose(joint_frames(q)[2, :3, 2], [-c1 * c2, -s1 * c2, s2], atol=1e-15)


def test_tarsus_follows_gravity_for_all_legs_on_a_tilted_body():
    """Inclination use case: body tilted, feet fixed on flat ground, tarsi vertical in the world."""
    roll, pitch = 0.15, -0.2
    g2 = gravity_direction_coxa(roll, pitch)
    p2 = np.tile(WEAVER.nominal_foot_coxa_m, (6, 1)) - [0.0, 0.03, 0.0]
    res = inverse_kinematics_direction(p2, g2)
    assert np.all(res.ok)
    np.testing.assert_allclose(forward_kinematics(res.q_rad), p2, atol=1e-12)
    np.testing.assert_allclose(tarsus_direction(res.q_rad), g2, atol=1e-12)
