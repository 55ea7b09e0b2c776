"""Operators (command-layer plug-ins): a kinematic unicycle closed loop, bounded rates, registry."""

import math

import numpy as np
import pytest

from weaver_sandbox.core.operators import REGISTRY, CourseLine, PlanarPose, make_operator
from weaver_sandbox.core.operators.steering import SteeringParams

DT = 1 / 38.0


def _drive(op, pose, seconds=40.0, v=0.1, drift_rad_s=0.0):
    """Unicycle driven by the operator's yaw rate (plus a constant drift, like a robot that curves)."""
    x, y, yaw = pose
    op.reset(CourseLine(0.0, 0.0, 0.0))
    rates = []
    for i in range(int(seconds / DT)):
        cmd = op.command(i * DT, PlanarPose(x, y, yaw), np.array([v, 0.0, 0.0]))
        rates.append(cmd[2])
        yaw += (cmd[2] + drift_rad_s) * DT
        x += v * math.cos(yaw) * DT
        y += v * math.sin(yaw) * DT
    return (x, y, yaw), np.array(rates)


def test_registry_names_the_three_built_ins():
    assert {"none", "heading", "course"} <= set(REGISTRY.registered())
    with pytest.raises(ValueError, match="unknown operator plug-in 'steer'"):
        make_operator("steer")
    with pytest.raises(ValueError, match="unknown parameter 'gain'"):
        make_operator("course", {"gain": 1.0})


def test_none_passes_the_scripted_command_through():
    op = make_operator("none")
    op.reset(CourseLine(0.0, 0.0, 0.0))
    np.testing.assert_array_equal(op.command(0.0, PlanarPose(1, 2, 3), np.array([0.1, 0.0, 0.05])), [0.1, 0.0, 0.05])


@pytest.mark.parametrize("drift", [0.0, 0.03, -0.03])
def test_course_returns_to_the_line_against_a_drift(drift):
    (x, y, yaw), rates = _drive(make_operator("course"), (0.0, 0.4, math.radians(20)), drift_rad_s=drift)
    assert x > 3.0
    assert abs(y) < 0.1, y  # back within 10 cm of the centre line
    limit = math.radians(SteeringParams().max_yaw_rate_deg_s)
    assert np.max(np.abs(rates)) <= limit + 1e-12


def test_heading_holds_the_heading_but_not_the_line():
    (x, y, yaw), _ = _drive(make_operator("heading"), (0.0, 0.4, math.radians(20)))
    assert abs(math.degrees(yaw)) < 3.0
    assert y > 0.4  # it kept the offset (and the drift of the first seconds)


def test_yaw_rate_is_slew_limited():
    p = SteeringParams()
    op = make_operator("heading")
    op.reset(CourseLine(0.0, 0.0, 0.0))
    rates = [op.command(i * DT, PlanarPose(0, 0, math.radians(40)), np.array([0.1, 0, 0]))[2] for i in range(80)]
    steps = np.abs(np.diff(rates))
    assert np.max(steps) <= math.radians(p.max_yaw_accel_deg_s2) * DT + 1e-12
    assert rates[-1] < 0  # turns back toward the course heading


def test_standing_robot_gets_no_steering():
    op = make_operator("course")
    op.reset(CourseLine(0.0, 0.0, 0.0))
    for i in range(50):
        cmd = op.command(i * DT, PlanarPose(0.0, 0.5, 0.3), np.zeros(3))
    np.testing.assert_array_equal(cmd, np.zeros(3))


def test_bad_params_are_refused():
    with pytest.raises(ValueError, match="lookahead_m must be > 0"):
        SteeringParams(lookahead_m=0.0)


def test_operator_acts_on_what_it_saw_a_reaction_time_ago():
    p = SteeringParams(max_yaw_accel_deg_s2=1e6)  # no slew limit: the rate shows the seen pose at once
    op = make_operator("heading", {"max_yaw_accel_deg_s2": 1e6})
    op.reset(CourseLine(0.0, 0.0, 0.0))
    rates = []
    for i in range(60):
        t = i * DT
        yaw = 0.0 if t < 0.5 else math.radians(20)
        rates.append(op.command(t, PlanarPose(0, 0, yaw), np.array([0.1, 0, 0]))[2])
    first = next(i for i, r in enumerate(rates) if r != 0.0)
    assert first * DT == pytest.approx(0.5 + p.reaction_time_s, abs=DT + 1e-9)
