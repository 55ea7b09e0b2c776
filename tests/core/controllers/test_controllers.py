"""Controller plug-ins: one conformance suite for every registered plug-in, the registry, entry points."""


import numpy as np
import pytest

from weaver_sandbox.core.controllers import (
    Controller,
    LegCommand,
    build_controller,
    build_stack,
    registry,
    stack_from_scenario,
)
from weaver_sandbox.core.estimation import static_load_shares
from weaver_sandbox.core.gait import nominal_feet_body
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.kinematics import feet_in_body, jacobian, nominal_stance_q, within_joint_limits
from weaver_sandbox.core.params import param_defaults
from weaver_sandbox.core.robot import WEAVER

DT = 1.0 / 38.0
Q0 = nominal_stance_q()


def standing_torques(q=Q0):
    """Joint torques of the robot standing level on six feet (static shares, M = J_v^T F)."""
    share = static_load_shares(feet_in_body(q), np.ones(6, bool), [0, 0, 1.0], WEAVER.weight_n)
    f = np.zeros((6, 3))
    f[:, 2] = share
    return np.einsum("lij,li->lj", jacobian(q)[:, :3, :], f)


def obs(t, q=Q0, roll=0.0, pitch=0.0):
    return Observation(t_s=t, q_rad=q.copy(), current_a=np.zeros((6, 5)), torque_nm=standing_torques(q),
                       imu_roll_rad=roll, imu_pitch_rad=pitch)


def drive(ctrl, n, command_source=None, roll=0.0, pitch=0.0):
    """Reset and run n ticks with an ideal servo (the present q is the last goal)."""
    ctrl.reset(obs(0.0, roll=roll, pitch=pitch))
    q, goals = Q0.copy(), []
    for k in range(1, n + 1):
        q = ctrl.step(obs(k * DT, q, roll, pitch))
        goals.append(q)
    return np.array(goals)


LEGS = registry.available("leg")
POSTURES = registry.available("posture")


def test_builtins_are_registered():
    assert {"position", "impedance"} <= set(LEGS)
    assert {"none", "inclination"} <= set(POSTURES)


@pytest.mark.parametrize("leg", LEGS)
@pytest.mark.parametrize("posture", POSTURES)
def test_conformance_of_every_registered_plugin(leg, posture):
    ctrl = build_stack(leg, None, posture, None, {"pattern": "tripod"}, (0.08, 0.0, 0.1), dt_s=DT)
    assert isinstance(ctrl, Controller)
    # standing on the nominal stance: the first goal is (close to) the stance itself and within limits
    ctrl.reset(obs(0.0))
    q1 = ctrl.step(obs(DT))
    assert q1.shape == (6, 5) and np.all(np.isfinite(q1))
    assert within_joint_limits(q1).all()
    np.testing.assert_allclose(q1, Q0, atol=0.05)
    # walking: finite goals within limits every tick, feet actually move
    goals = drive(ctrl, 150)
    assert np.all(np.isfinite(goals)) and within_joint_limits(goals).all()
    assert np.ptp(goals, axis=0).max() > 0.1
    # deterministic: a second, independently built stack gives bit-identical goals
    again = drive(build_stack(leg, None, posture, None, {"pattern": "tripod"}, (0.08, 0.0, 0.1), dt_s=DT), 150)
    np.testing.assert_array_equal(goals, again)
    # reset restarts from scratch
    np.testing.assert_array_equal(drive(ctrl, 150), goals)


@pytest.mark.parametrize("name", LEGS + POSTURES)
def test_every_plugin_declares_and_validates_its_parameters(name):
    defaults = registry.parameters(name)
    assert defaults == param_defaults(registry.load(name).Params)
    with pytest.raises(ValueError, match="unknown parameter 'no_such_param'"):
        registry.make(name, no_such_param=1.0)
    registry.make(name, **defaults)  # the declared defaults are accepted as given values


def test_impedance_lists_the_values_it_uses():
    """`weaver controllers` shows the paper's omega0 and D (core/paper.py), not None; given m and b, the
    Params carry the omega0 and D those imply."""
    from weaver_sandbox.core import paper
    from weaver_sandbox.core.impedance_model import DEFAULT_TIME_SCALE

    d = registry.parameters("impedance")
    assert (d["omega0_rad_s"], d["damping_ratio"]) == (paper.IMPEDANCE_OMEGA0_RAD_S, paper.IMPEDANCE_DAMPING_RATIO)
    assert d["time_scale"] == DEFAULT_TIME_SCALE and d["gravity_compensation"] == "constant_prestress"
    p = registry.make("impedance", m_virt_kg=1044.0 / 4.0, b_virt_n_s_per_m=2.0 * 0.5 * (1044.0 / 4.0 * 1044.0) ** 0.5)
    assert p.params.omega0_rad_s == pytest.approx(2.0) and p.params.damping_ratio == pytest.approx(0.5)
    with pytest.raises(ValueError, match="impedance.: give either"):
        registry.make("impedance", m_virt_kg=10.0, b_virt_n_s_per_m=1.0, omega0_rad_s=1.5)


def test_the_four_combinations_are_different_controllers():
    """Same observations, four different goal sequences: on a slope (inclination matters) with the
    robot loaded more on one leg (impedance matters)."""
    roll, pitch = np.radians(12.0), np.radians(-8.0)
    out = {}
    for leg in ("position", "impedance"):
        for inc in (False, True):
            ctrl = build_controller(leg, {}, inc, {}, {"pattern": "tripod"}, (0.06, 0.0, 0.0), dt_s=DT)
            out[leg, inc] = drive(ctrl, 60, roll=roll, pitch=pitch)
    keys = list(out)
    for i in range(4):
        for j in range(i + 1, 4):
            assert np.abs(out[keys[i]] - out[keys[j]]).max() > 1e-3, (keys[i], keys[j])


def test_registry_errors_are_clear():
    with pytest.raises(ValueError, match="unknown controller plug-in 'nope'.*position"):
        registry.make("nope")
    with pytest.raises(ValueError, match="is a posture plug-in, expected a leg plug-in"):
        build_stack(leg="inclination")
    with pytest.raises(ValueError, match="cannot import controller plug-in module 'no_such_module'"):
        registry.make("no_such_module:Thing")
    with pytest.raises(ValueError, match="already registered"):
        registry.register("position", "somewhere:Else")
    with pytest.raises(ValueError, match="plug-in target must look like"):
        registry.register("x", "not a target")


STUDENT_CODE = '''
"""A student's leg controller in its own file: position control with the feet 1 cm lower."""
from dataclasses import dataclass

import numpy as np

from weaver_sandbox.core.controllers import LegCommand
from weaver_sandbox.core.kinematics import inverse_kinematics_direction


@dataclass(frozen=True)
class Params:
    extra_depth_m: float = 0.01


class {cls}:
    kind = "leg"
    Params = Params

    def __init__(self, params, *, robot, dt_s, rng):
        self.params, self.robot = params, robot

    def reset(self, obs, ctx):
        pass

    def step(self, obs, ctx):
        p = ctx.foot_coxa_m.copy()
        p[:, 2] += self.params.extra_depth_m
        res = inverse_kinematics_direction(p, ctx.tarsus_dir_coxa, params=self.robot)
        return LegCommand(res.q_rad)
'''


def test_a_controller_in_its_own_file_is_selectable_by_path(tmp_path):
    (tmp_path / "my_ctrl.py").write_text(STUDENT_CODE.format(cls="MyCtrl"))
    ctrl = build_controller("my_ctrl.py:MyCtrl", {"extra_depth_m": 0.02}, False, None, None, None, dt_s=DT,
                            base_dir=tmp_path)
    ctrl.reset(obs(0.0))
    q = ctrl.step(obs(DT))
    from weaver_sandbox.core.kinematics import forward_kinematics

    np.testing.assert_allclose(forward_kinematics(q)[:, 2], WEAVER.nominal_foot_coxa_m[2] + 0.02, atol=1e-9)
    abs_target = f"{tmp_path / 'my_ctrl.py'}:MyCtrl"
    assert isinstance(registry.make(abs_target).step(obs(0.0), ctrl._last["ctx"]), LegCommand)
    with pytest.raises(ValueError, match="unknown parameter 'depth'"):
        build_controller("my_ctrl.py:MyCtrl", {"depth": 0.02}, base_dir=tmp_path)
    with pytest.raises(ValueError, match="file not found"):
        build_controller("missing.py:MyCtrl", base_dir=tmp_path)


def test_a_controller_of_another_installed_package_is_found_through_its_entry_point(tmp_path, monkeypatch):
    site = tmp_path / "site"
    pkg = site / "student_pkg"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(STUDENT_CODE.format(cls="DeepFeet"))
    dist = site / "student_pkg-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: student-pkg\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[weaver_sandbox.controllers]\ndeep_feet = student_pkg:DeepFeet\n")
    assert "deep_feet" not in registry.available()
    monkeypatch.syspath_prepend(str(site))
    assert "deep_feet" in registry.available("leg")
    assert registry.parameters("deep_feet") == {"extra_depth_m": 0.01}
    # built and run like any built-in, also through a scenario
    ctrl = build_controller("deep_feet", {}, True, {}, {"pattern": "wave"}, (0.05, 0.0, 0.0), dt_s=DT)
    goals = drive(ctrl, 60)
    assert np.all(np.isfinite(goals))
    scenario = pytest.importorskip("weaver_sandbox.config.scenario")
    sc = scenario.Scenario(name="ep_test", controller={"leg": "deep_feet", "inclination": True},
                           gait={"pattern": "ripple"})
    ctrl = stack_from_scenario(sc, dt_s=DT)
    assert type(ctrl.leg).__name__ == "DeepFeet" and ctrl.gait.params.pattern == "ripple"
    assert np.all(np.isfinite(drive(ctrl, 40)))


def test_scenario_command_is_ramped_in_and_out():
    scenario = pytest.importorskip("weaver_sandbox.config.scenario")
    sc = scenario.Scenario(name="ramp", duration_s=10.0, command={"forward_mps": 0.1, "ramp_s": 2.0})
    ctrl = stack_from_scenario(sc, dt_s=DT)
    src = ctrl._command
    assert src(0.0)[0] == 0.0 and src(1.0)[0] == pytest.approx(0.05) and src(5.0)[0] == pytest.approx(0.1)
    assert src(9.0)[0] == pytest.approx(0.05) and src(10.0)[0] == 0.0


def test_set_command_changes_the_walk_at_run_time():
    ctrl = build_controller("position", dt_s=DT)
    goals = drive(ctrl, 40)
    np.testing.assert_allclose(goals[-1], Q0, atol=1e-9)  # no command: stands still
    ctrl.set_command((0.08, 0.0, 0.0))
    q = goals[-1]
    moved = []
    for k in range(41, 120):
        q = ctrl.step(obs(k * DT, q))
        moved.append(np.abs(q - Q0).max())
    assert max(moved) > 0.1
    assert np.allclose(nominal_feet_body(), ctrl.gait.nominal)
