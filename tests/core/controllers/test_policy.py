"""PolicyController: the environment's action modes as a Controller, deployable like any other."""

import importlib.util

import numpy as np
import pytest

from weaver_sandbox.core.controllers import build_controller
from weaver_sandbox.core.controllers.policy import (
    IMPEDANCE_BOUNDS,
    OBS_SIZE,
    ObservationEncoder,
    PolicyController,
    impedance_action,
    impedance_setting,
)
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.kinematics import nominal_stance_q
from weaver_sandbox.core.robot import WEAVER

from support.paths import REPO_ROOT


def _obs(t_s=0.0, q=None) -> Observation:
    q = nominal_stance_q() if q is None else q
    return Observation(t_s, np.array(q, dtype=float), np.zeros((6, 5)), np.zeros((6, 5)))


def test_modes_need_what_they_act_on():
    with pytest.raises(ValueError, match="action mode must be"):
        PolicyController(lambda v: 0, "torques")
    with pytest.raises(ValueError, match="pass inner"):
        PolicyController(lambda v: np.zeros(30), "gait_residual")
    with pytest.raises(ValueError, match="leg plug-in is 'impedance'"):
        PolicyController(lambda v: np.zeros(2), "impedance", build_controller("position"))


def test_joint_targets_map_onto_the_joint_limits():
    ctrl = PolicyController(lambda v: -np.ones(30), "joint_targets")
    ctrl.reset(_obs())
    q = ctrl.step(_obs())
    np.testing.assert_allclose(q, np.broadcast_to(WEAVER.joint_lower_rad, (6, 5)))


def test_residual_is_added_to_the_stack_goals_and_bounded():
    stack = build_controller("position", command=(0.1, 0.0, 0.0))
    plain = build_controller("position", command=(0.1, 0.0, 0.0))
    ctrl = PolicyController(lambda v: np.full(30, 5.0), "gait_residual", stack, residual_max_rad=0.05)
    ctrl.set_command((0.1, 0.0, 0.0))
    ctrl.reset(_obs())
    plain.reset(_obs())
    np.testing.assert_allclose(ctrl.step(_obs(0.03)) - plain.step(_obs(0.03)), 0.05)
    np.testing.assert_allclose(ctrl.last_command, (0.1, 0.0, 0.0))


def test_impedance_action_sets_the_leg_model():
    stack = build_controller("impedance")
    ctrl = PolicyController(lambda v: np.ones(2), "impedance", stack)
    ctrl.reset(_obs())
    ctrl.step(_obs(0.03))
    assert stack.leg.model.omega0_virtual_rad_s == pytest.approx(IMPEDANCE_BOUNDS["omega0_rad_s"][1])
    assert stack.leg.model.damping_ratio == pytest.approx(IMPEDANCE_BOUNDS["damping_ratio"][1])
    assert impedance_setting(impedance_action()) == pytest.approx({"omega0_rad_s": 0.89, "damping_ratio": 0.7})


def test_encoder_layout_and_velocity():
    enc = ObservationEncoder()
    q0 = nominal_stance_q()
    v0 = enc.encode(_obs(0.0, q0), (0.1, 0.0, 0.0))
    v1 = enc.encode(_obs(0.5, q0 + 0.1), (0.1, 0.0, 0.0))
    assert v0.shape == (OBS_SIZE,) and v0.dtype == np.float32
    np.testing.assert_allclose(v0[30:60], 0.0)
    np.testing.assert_allclose(v1[30:60], 0.2, rtol=1e-5)
    np.testing.assert_allclose(v1[-3:], (0.1, 0.0, 0.0), rtol=1e-6)


@pytest.mark.sim
def test_a_policy_runs_through_the_hardware_loop():
    """The adapter's loop (run_loop) drives any Controller; here on the simulated robot."""
    from weaver_sandbox.config.scenario import load_scenario
    from weaver_sandbox.hardware.loop import run_loop
    from weaver_sandbox.studies.runner import build_simulation, random_streams

    robot = build_simulation(load_scenario("flat"), random_streams(0))
    try:
        stack = build_controller("position", command=(0.1, 0.0, 0.0), dt_s=robot.dt_s)
        result = run_loop(robot, PolicyController(lambda v: np.zeros(30), "gait_residual", stack), 0.2)
    finally:
        robot.close()
    assert len(result.t_s) >= 7 and result.stop_reason in (None, "")


def test_tutorial_11_plugin_file_is_a_leg_plugin(tmp_path):
    spec = importlib.util.spec_from_file_location("t11", REPO_ROOT / "tutorials" / "11_tune_impedance.py")
    t11 = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(t11)
    path = t11.write_plugin(tmp_path, {"omega0_rad_s": 1.25, "damping_ratio": 0.9})
    stack = build_controller(f"{path}:TunedImpedance")
    assert stack.leg.model.omega0_virtual_rad_s == pytest.approx(1.25)
    assert stack.leg.model.damping_ratio == pytest.approx(0.9)
