"""The PyBullet world: standing on flat ground, determinism, rates, interface, terrain components."""

from __future__ import annotations

import ctypes
import time

import numpy as np
import pybullet
import pytest

from weaver_sandbox.core.interface import RobotInterface, SupportsPidGains
from weaver_sandbox.core.kinematics import (
    body_from_coxa,
    forward_kinematics,
    nominal_stance_q,
    transform_points,
    world_from_body,
)
from weaver_sandbox.core.robot import WEAVER
from weaver_sandbox.sim.engine import REFERENCE_SUBSTEPS, substeps_for
from weaver_sandbox.sim.flat_ground import FlatGround
from weaver_sandbox.sim.imu_model import ImuModel
from weaver_sandbox.sim.materials import RUBBER_ON
from weaver_sandbox.sim.servo_model import ServoBank
from weaver_sandbox.sim.world import SimRobot

from support.fds import BANNER, captured_fds

pytestmark = pytest.mark.sim


class Stand:
    """Hold a fixed pose: the goal is ``q_rad`` (6, 5) every tick (default: the stance)."""

    def __init__(self, q_rad=None) -> None:
        self.q_rad = nominal_stance_q() if q_rad is None else np.array(q_rad, dtype=float)

    def reset(self, obs) -> None:
        """Nothing to remember."""

    def step(self, obs) -> np.ndarray:
        return self.q_rad


STAND_S = 3.0
def stand(sim: SimRobot, duration_s: float) -> dict[str, np.ndarray]:
    """Hold the stance with the test-only Stand loop; one row per control tick."""
    controller = Stand()
    controller.reset(sim.read())
    rows: dict[str, list] = {}
    for _ in range(int(round(duration_s / sim.dt_s))):
        sim.write_goal_positions(controller.step(sim.read()))
        sim.step()
        obs, truth = sim.read(), sim.ground_truth()
        for name, value in list(vars(obs).items()) + [(f"true_{k}", v) for k, v in vars(truth).items()]:
            rows.setdefault(name, []).append(value)
    return {k: np.array(v) for k, v in rows.items()}


@pytest.fixture(scope="module")
def standing():
    """Build the world and stand STAND_S seconds, capturing output and timing."""
    with captured_fds() as output:
        sim = SimRobot()
        wall = time.perf_counter()
        series = stand(sim, STAND_S)
        wall = time.perf_counter() - wall
        sim.close()
    return {"series": series, "output": output, "rtf": STAND_S / wall}


def test_fd_capture_sees_c_level_output():
    with captured_fds() as output:
        ctypes.CDLL(None).puts(b"b3Warning: from C")
    assert output == ["b3Warning: from C"]


def test_no_pybullet_warnings(standing):
    assert [line for line in standing["output"] if line.strip() and line.strip() != BANNER] == []


def test_feet_carry_the_weight(standing):
    s = standing["series"]
    ratio = s["true_normal_force_n"].sum(axis=1) / WEAVER.weight_n
    print(f"\nnormal force sum / m g: mean {ratio.mean():.4f}, range {ratio.min():.4f} .. {ratio.max():.4f}")
    assert np.all(np.abs(ratio - 1.0) < 0.02)
    assert np.all(s["true_contact"])
    assert not np.any(s["true_body_contact"]) and not np.any(s["true_leg_link_contact"])  # only feet touch


def test_body_height_steady_near_the_stance(standing):
    s = standing["series"]
    z = s["true_body_pos_m"][:, 2]
    print(f"\nbody height {z.mean():.4f} m (nominal {WEAVER.nominal_body_height_m} m), peak-to-peak {np.ptp(z):.2e} m")
    assert np.ptp(z) < 5e-4
    assert abs(z.mean() - WEAVER.nominal_body_height_m) < 0.01  # servo sag under 7 kg stays below 1 cm
    assert np.max(np.abs(s["true_body_rpy_rad"][:, :2])) < 1e-3
    assert np.max(np.linalg.norm(s["true_body_vel_mps"], axis=1)) < 1e-3


def test_standing_feet_stick_at_the_carpet_static_coefficient(standing):
    """Holding the stance on flat carpet no foot slides, and every foot link carries rubber-on-carpet
    mu_static (the ground's own coefficient is 1.0, so that is the engine's effective value)."""
    s = standing["series"]
    carpet = RUBBER_ON["carpet"]
    assert not np.any(s["true_foot_sliding"])
    assert np.all(s["true_foot_friction"] == carpet.mu_static)
    assert np.max(s["true_foot_slip_speed_mps"]) < 1e-3


def test_standing_servo_power_is_plausible(standing):
    power = standing["series"]["true_servo_power_w"]
    standby = 30 * WEAVER.supply_voltage_v * 0.1
    print(f"\nservo power standing: {power.mean():.1f} W (standby floor {standby:.1f} W)")
    assert standby < power.mean() < standby + 60.0
    assert np.ptp(power) < 5.0


def test_real_time_factor_reported(standing):
    print(f"\nreal-time factor standing: {standing['rtf']:.2f} (sim s / wall s)")
    # about 1 on an idle core; a loaded 2-core machine (load 10) gave 0.33: only a gross slowdown fails
    assert standing["rtf"] > 0.05


def test_observation_is_what_the_servos_report(standing):
    s = standing["series"]
    k_c = WEAVER.k_c_nm_per_a
    np.testing.assert_allclose(s["torque_nm"], k_c * s["current_a"], rtol=1e-12)
    np.testing.assert_allclose(s["q_rad"], s["true_q_rad"], atol=np.pi / 4096)  # encoder ticks
    steps = np.diff(s["t_s"])
    np.testing.assert_allclose(steps, 1.0 / 38.0, rtol=1e-9)
    # the estimate k_C I carries the gearbox friction (BAM model): where the applied torque is clear
    # of zero it has the applied torque's sign, and friction carries part of the static load
    big = np.abs(s["true_torque_true_nm"]) > 0.3
    est, true = s["torque_nm"][big], s["true_torque_true_nm"][big]
    assert np.mean(np.sign(est) == np.sign(true)) > 0.95
    assert 0.2 < np.median(est / true) < 1.1


def test_ground_truth_feet_agree_with_forward_kinematics(standing):
    s = standing["series"]
    k = -1
    pose = world_from_body(s["true_body_pos_m"][k], *s["true_body_rpy_rad"][k])
    feet = transform_points(pose @ body_from_coxa(), forward_kinematics(s["true_q_rad"][k]))
    np.testing.assert_allclose(s["true_foot_world_m"][k], feet, atol=1e-6)
    assert np.all(np.abs(feet[:, 2]) < 2e-3)  # the sphere feet touch the ground at the foot tip


def _noisy_run(seed: int) -> dict[str, np.ndarray]:
    children = np.random.SeedSequence(seed).spawn(2)
    specs = [WEAVER.servo(j) for _ in range(6) for j in range(5)]
    servos = ServoBank(specs, current_noise_a=0.01, rng=np.random.default_rng(children[0]))
    imu = ImuModel(100.0, 1e-3, 1e-3, rng=np.random.default_rng(children[1]))
    with SimRobot(servos=servos, imu=imu, settle_s=0.2) as sim:
        return stand(sim, 0.5)


def test_deterministic_bit_identical():
    a, b, c = _noisy_run(5), _noisy_run(5), _noisy_run(6)
    assert a.keys() == b.keys()
    for name in a:
        assert np.array_equal(a[name], b[name]), name
    assert not np.array_equal(a["current_a"], c["current_a"])  # the seed reaches the noise


def test_control_period_must_be_a_multiple_of_the_physics_step():
    assert substeps_for(1 / 38, 1 / (38 * REFERENCE_SUBSTEPS)) == REFERENCE_SUBSTEPS
    assert substeps_for(0.02, 0.001) == 20
    for control, physics in ((1 / 38, 1e-3), (0.01, 0.003), (0.001, 0.002), (0.0, 0.001), (0.01, float("nan"))):
        with pytest.raises(ValueError):
            substeps_for(control, physics)
    with pytest.raises(ValueError, match="integer multiple"):
        SimRobot(physics_dt_s=1e-3)


def test_interface_gains_and_goal_validation():
    with SimRobot(settle_s=0.2) as sim:
        assert isinstance(sim, RobotInterface) and isinstance(sim, SupportsPidGains)
        assert sim.dt_s == pytest.approx(1 / 38) and sim.substeps == REFERENCE_SUBSTEPS
        obs = sim.read()
        assert obs.t_s == 0.0 and obs.q_rad.shape == obs.current_a.shape == (6, 5)
        with pytest.raises(ValueError):
            sim.write_goal_positions(np.zeros((6, 4)))
        with pytest.raises(ValueError):
            sim.write_goal_positions(np.full((6, 5), np.nan))
        z_stiff = stand(sim, 0.3)["true_body_pos_m"][-1, 2]
        sim.set_pid_gains(300, 0, 0)  # softer position loop: the body sags further
        z_soft = stand(sim, 0.6)["true_body_pos_m"][-1, 2]
        assert z_soft < z_stiff - 3e-4  # less than without gearbox friction, which holds part of the load


class RaisedPlatform:
    """A terrain component written outside the world module: a 0.1 m high slab with height_at."""

    def build(self, client) -> list[int]:
        shape = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[2.0, 2.0, 0.05])
        return [client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape, basePosition=[0, 0, 0.05])]

    def height_at(self, x: float, y: float) -> float:
        return 0.1


def test_any_terrain_with_build_works():
    with SimRobot(terrain=RaisedPlatform(), settle_s=0.3, spawn_xy_m=(0.2, -0.1), spawn_yaw_rad=0.5) as sim:
        truth = stand(sim, 0.3)
        assert len(sim.terrain_ids) == 1
    assert truth["true_body_pos_m"][-1, 2] == pytest.approx(0.1 + WEAVER.nominal_body_height_m, abs=0.01)
    np.testing.assert_allclose(truth["true_body_pos_m"][-1, :2], [0.2, -0.1], atol=2e-3)
    assert truth["true_body_rpy_rad"][-1, 2] == pytest.approx(0.5, abs=2e-3)
    assert np.all(truth["true_contact"][-1])
    ratio = truth["true_normal_force_n"][-1].sum() / WEAVER.weight_n
    assert ratio == pytest.approx(1.0, abs=0.02)
    assert FlatGround().height_at(3.0, -1.0) == 0.0
