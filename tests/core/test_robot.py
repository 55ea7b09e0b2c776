"""Robot parameters: every number of tables I and III, and the leg mounts."""

import numpy as np
import pytest

from weaver_sandbox.core.dynamixel.datasheet import MX64, MX106
from weaver_sandbox.core.robot import WEAVER


def test_table_iii_numbers():
    assert WEAVER.mass_kg == 7.03
    assert (WEAVER.body_length_m, WEAVER.body_width_front_m, WEAVER.body_width_middle_m) == (0.35, 0.18, 0.28)
    leg = WEAVER.leg
    assert (leg.coxa_m, leg.coxa_t_m, leg.femur_m, leg.tibia_m, leg.tarsus_m) == (
        0.0665, 0.062, 0.1065, 0.088, 0.135)
    assert WEAVER.joint_servos == ("MX-64", "MX-106", "MX-106", "MX-64", "MX-64")
    assert (MX64.k_c_paper, MX106.k_c_paper) == (16.06, 22.22)


def test_servo_datasheet_at_14v8():
    assert MX64.stall_torque_nm == 7.3 and MX106.stall_torque_nm == 10.0
    assert MX64.no_load_speed_rad_s == pytest.approx(78 * 2 * np.pi / 60)
    assert MX106.no_load_speed_rad_s == pytest.approx(55 * 2 * np.pi / 60)
    # the paper's k_C scale the same normalised current to each stall torque (see ServoSpec)
    assert MX64.stall_torque_nm / MX64.k_c_paper == pytest.approx(MX106.stall_torque_nm / MX106.k_c_paper, rel=0.02)


def test_leg_mounts_numbered_and_rotated():
    legs = WEAVER.legs
    assert [m.index for m in legs] == [1, 2, 3, 4, 5, 6]
    assert legs[1].name == "middle_left"  # the paper's leg 2
    for m in legs:
        r = m.rotation_body_from_coxa()
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)
        np.testing.assert_allclose(r[:, 2], [0, 0, -1])  # z2 points to the ground
        # y2 points away from the body centre
        assert np.dot(r[:, 1], np.asarray(m.position_m)) > 0
    # front and rear coxa frames are turned by 45 deg against the middle ones
    assert abs(legs[0].yaw_rad - legs[1].yaw_rad) == pytest.approx(np.pi / 4)
    assert abs(legs[2].yaw_rad - legs[1].yaw_rad) == pytest.approx(np.pi / 4)
    assert [m.b1 for m in legs[:3]] == [1.0, 0.0, -1.0]
