"""Terrain bounds, the left_terrain end, on-terrain segment metrics, the operator as command source and
the run-to-run spread (start pose, servo units): fast unit tests, no simulation."""

import math

import numpy as np
import pytest

from weaver_sandbox.config.scenario import ScenarioError, load_scenario, validate_scenario
from weaver_sandbox.core.dynamixel.datasheet import MX64
from weaver_sandbox.core.dynamixel.identified import servo_parameters
from weaver_sandbox.core.metrics import summarize_segments, tick_mask, variance_reduction_runs
from weaver_sandbox.core.operators import CourseLine, OperatedCommand, PlanarPose, make_operator
from weaver_sandbox.core.termination import GOAL_REACHED, LEFT_TERRAIN, STATUSES, TerminationMonitor, TerminationRules
from weaver_sandbox.sim.servo_model import ServoBank
from weaver_sandbox.sim.terrain import make_terrain
from weaver_sandbox.sim.terrain.extent import SurfaceExtent
from weaver_sandbox.studies.runner import (
    STREAMS,
    course_heading_rad,
    random_streams,
    scaled_servo_parameters,
    servo_scales,
    servo_units,
    start_pose,
)

DT = 1 / 38


def _terrain(section, start=None):
    return make_terrain(validate_scenario({"name": "t", "terrain": section}).terrain, np.random.default_rng(0), start)


def test_extent_contains_and_beside_axis_aligned():
    e = SurfaceExtent.box((0.6, 5.4), (-0.675, 0.675))
    assert e.contains(1.0, 0.6) and not e.contains(1.0, 0.7) and not e.contains(0.0, 0.0)
    assert e.beside(1.0, 0.7) and e.beside(5.4, -0.7)
    assert not e.beside(0.0, 1.0)  # approach area: not level with the surface
    assert not e.beside(5.5, 0.0)  # run-out past the far edge
    np.testing.assert_array_equal(e.contains(np.array([1.0, 1.0]), np.array([0.0, 1.0])), [True, False])
    assert e.xy_bounds_m() == ((0.6, 5.4), (-0.675, 0.675))


def test_rotated_extent():
    e = SurfaceExtent((0.0, 2.0), (-0.5, 0.5), origin_xy_m=(1.0, 1.0), yaw_rad=math.pi / 2)
    assert e.contains(1.0, 2.5) and e.contains(1.4, 1.1)
    assert e.beside(2.0, 2.0) and not e.contains(2.0, 2.0)
    (x0, x1), (y0, y1) = e.xy_bounds_m()
    assert (x0, x1, y0, y1) == pytest.approx((0.5, 1.5, 1.0, 3.0))
    with pytest.raises(ValueError, match="along_m"):
        SurfaceExtent((1.0, 1.0), (0.0, 1.0))


def test_every_builtin_terrain_knows_its_extent():
    assert _terrain({"type": "flat"}).surface_extent() is None
    assert _terrain({"type": "flat"}).extent_xy_m() is None
    assert _terrain({"type": "testbed"}).extent_xy_m() == ((0.6, 5.4), (-0.675, 0.675))
    field = {"start_x_m": 0.5, "length_m": 2.0, "width_m": 1.0}
    for kind in ("rubble", "blocks", "heightfield"):
        assert _terrain({"type": kind, **field}).extent_xy_m() == ((0.5, 2.5), (-0.5, 0.5)), kind


def test_slope_extent_follows_the_start_pose():
    from weaver_sandbox.config.sections import Start

    section = {"type": "slope", "angle_deg": 20.0, "length_m": 2.0, "width_m": 1.0, "plateau_m": 0.5, "run_up_m": 0.6}
    e = _terrain(section, Start(x_m=1.0, y_m=0.0, yaw_deg=90.0)).surface_extent()
    run = 2.0 * math.cos(math.radians(20.0))
    (x0, x1), (y0, y1) = e.xy_bounds_m()
    assert (x0, x1) == pytest.approx((0.5, 1.5)) and (y0, y1) == pytest.approx((0.6, 0.6 + run + 0.5))
    assert not e.contains(1.0, 0.0)  # the run-up is floor, not the slope


def _monitor(goal=None):
    return TerminationMonitor(TerminationRules(goal_distance_m=goal), DT, (0.0, 0.0), 0.0, moving=True)


def test_beside_the_terrain_ends_the_run_as_left_terrain_even_at_the_goal():
    assert LEFT_TERRAIN in STATUSES
    z, v = np.zeros(3), np.array([0.1, 0.0, 0.0])
    m = _monitor(goal=1.0)
    assert m.update(np.array([0.5, 0.0, 0.15]), z, v, False, False) is None
    assert m.update(np.array([1.2, 0.9, 0.15]), z, v, False, True) == LEFT_TERRAIN
    assert _monitor(goal=1.0).update(np.array([1.2, 0.0, 0.15]), z, v, False, False) == GOAL_REACHED


def _series(y):
    """10 ticks walking x 0..0.9 m at lateral offsets ``y``."""
    n = len(y)
    pos = np.zeros((n, 3))
    pos[:, 0], pos[:, 1] = np.linspace(0.0, 0.9, n), y
    rng = np.random.default_rng(1)
    rpy = rng.normal(0.0, 0.05, (n, 3))
    on = np.abs(np.asarray(y)) <= 0.5
    return {"t_s": np.arange(n) * 0.1, "body_pos_m": pos, "body_rpy_rad": rpy, "servo_power_w": np.full(n, 20.0),
            "on_terrain": on}


def test_segment_metrics_count_only_ticks_on_the_terrain():
    y = np.array([0.0] * 5 + [0.8] * 5)
    s = _series(y)
    m = tick_mask(s["t_s"], s["body_pos_m"], x_range=(0.0, 1.0), on_terrain=s["on_terrain"])
    np.testing.assert_array_equal(m, s["on_terrain"])
    seg = summarize_segments(s, {"A": (0.0, 1.0)})["A"]
    assert seg["n_ticks"] == 5 and seg["duration_s"] == pytest.approx(0.4)
    whole = summarize_segments({k: v for k, v in s.items() if k != "on_terrain"}, {"A": (0.0, 1.0)})["A"]
    assert whole["n_ticks"] == 10
    off = _series(np.full(10, 0.8))
    s_i = variance_reduction_runs([s], [off], x_range=(0.0, 1.0))
    assert s_i["s_roll_pct"] is None  # no reference tick on the segment


def test_operated_command_sends_and_records_the_operators_twist():
    scripted = lambda t: np.array([0.1, 0.0, 0.0])  # noqa: E731
    none = OperatedCommand(make_operator("none"), scripted, CourseLine(0, 0, 0), PlanarPose(0, 0.3, 0.2))
    np.testing.assert_array_equal(none(0.0), [0.1, 0.0, 0.0])
    course = OperatedCommand(make_operator("course", {"reaction_time_s": 0.0}), scripted, CourseLine(0, 0, 0),
                             PlanarPose(0, 0, 0))
    course.observe(PlanarPose(1.0, 0.4, 0.0))  # left of the line: turn right
    for i in range(40):
        out = course(i * DT)
    assert out[2] < 0 and course.last is out
    assert abs(out[2]) <= math.radians(15.0) + 1e-12


def test_scenario_operator_section_is_validated_at_load():
    assert load_scenario("testbed").operator.name == "course"
    assert load_scenario("flat").operator.name == "none"
    with pytest.raises(ScenarioError, match="operator.name: unknown operator plug-in 'joystick'"):
        load_scenario("flat", ["operator.name=joystick"])
    with pytest.raises(ScenarioError, match="operator.params.gain: unknown parameter 'gain'"):
        load_scenario("flat", ["operator.name=heading", "operator.params.gain=2"])
    with pytest.raises(ScenarioError, match="spread.servo_kt_tolerance"):
        load_scenario("flat", ["spread.servo_kt_tolerance=0.9"])


def test_new_streams_are_appended_so_old_streams_stay():
    assert STREAMS[:4] == ("terrain", "servo", "imu", "controller")
    old = np.random.SeedSequence(7).spawn(4)
    for name, seq in zip(STREAMS[:4], old, strict=True):
        assert random_streams(7)[name].random() == np.random.default_rng(seq).random()


def test_start_pose_jitter_is_bounded_seeded_and_switchable():
    sc = load_scenario("testbed")
    poses = np.array([start_pose(sc, random_streams(k)["start"]) for k in range(50)])
    assert np.all(np.abs(poses[:, :2]) <= 0.03) and np.all(np.abs(poses[:, 2]) <= math.radians(3.0))
    assert poses[:, :2].std() > 0.005
    assert start_pose(sc, random_streams(3)["start"]) == start_pose(sc, random_streams(3)["start"])
    off = load_scenario("testbed", ["spread.start_xy_m=0", "spread.start_yaw_deg=0"])
    assert start_pose(off, random_streams(3)["start"]) == (0.0, 0.0, 0.0)
    assert course_heading_rad(sc) == 0.0


def test_servo_spread_scales_the_units_motor_constants():
    sc = load_scenario("flat")
    kt, r = servo_scales(sc, np.random.default_rng(0), 30)
    assert kt.shape == r.shape == (30,) and np.all(np.abs(kt - 1) <= 0.1) and np.all(np.abs(r - 1) <= 0.1)
    assert len(set(kt)) == 30
    # through the servo bank's public arrays, so the hook is checked whatever the model derives them from
    nominal = ServoBank([MX64, MX64])
    bank = ServoBank(**servo_units([MX64, MX64], np.array([1.08, 1.0]), np.array([0.95, 1.0])))
    np.testing.assert_allclose(bank.kt_nm_per_a, nominal.kt_nm_per_a * [1.08, 1.0])
    np.testing.assert_allclose(bank.resistance_ohm, nominal.resistance_ohm * [0.95, 1.0])
    assert scaled_servo_parameters(MX64, 1.0, 1.0) is servo_parameters(MX64)
    off = load_scenario("flat", ["spread.servo_kt_tolerance=0", "spread.servo_resistance_tolerance=0"])
    assert np.all(servo_scales(off, np.random.default_rng(0), 30)[0] == 1.0)
