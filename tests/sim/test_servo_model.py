"""Servo model: datasheet torque-speed line, PID units, reported current, power, stability."""

import numpy as np
import pytest

from weaver_sandbox.core.dynamixel.datasheet import MX64, MX106
from weaver_sandbox.core.robot import WEAVER
from weaver_sandbox.sim.servo_model import (
    CURRENT_UNIT_A,
    TICKS_PER_RAD,
    PidGains,
    ServoBank,
    quantise_position_rad,
)
from weaver_sandbox.sim.servo_stability import max_stable_dt_s

SPECS = (MX64, MX106)
FAR = 10.0  # rad of goal offset: far past the 0.2 rad at which the duty saturates


def full_duty_torque(bank: ServoBank, qdot: np.ndarray) -> np.ndarray:
    """Torque with the goal far ahead (duty +100 %) at speed qdot, joints at q = 0."""
    bank.reset(np.zeros(bank.n))
    bank.set_goal(np.full(bank.n, FAR))
    return bank.torque(np.zeros(bank.n), qdot, 1e-3).copy()


def test_stall_current_and_motor_torque_at_zero_speed():
    """Full duty at rest: the bam H-bridge limit 96.25 %, I = d V / R, the first step's output = k_t I."""
    bank = ServoBank(SPECS)
    tau = full_duty_torque(bank, np.zeros(2))
    np.testing.assert_allclose(bank.duty, 0.9625)
    np.testing.assert_allclose(bank.motor_current_a, 0.9625 * 14.8 / np.array([2.3164, 2.0142]))
    np.testing.assert_allclose(tau, bank.kt_nm_per_a * bank.motor_current_a)  # friction unloaded at rest
    np.testing.assert_allclose(bank.stall_torque_nm, [9.85, 15.62], rtol=1e-3)


def test_no_load_speed_near_the_datasheet():
    """Not fitted: bam's constants give 82 / 60 rpm, 5 % / 9 % above the datasheet 78 / 55 rpm."""
    bank = ServoBank(SPECS)
    speed = simulate_bank(bank, FAR, 1.0, load=np.zeros(2))
    w0 = np.array([s.no_load_speed_rad_s for s in SPECS])
    ratio = speed / w0
    assert np.all((ratio > 1.0) & (ratio < 1.15)), ratio


def test_p_gain_850_gives_documented_stiffness_at_small_error():
    bank = ServoBank(SPECS)
    per_duty = bank.kt_nm_per_a * 14.8 / np.array([2.3164, 2.0142])
    expected = 850 / 128 * (4096 / (2 * np.pi)) / 885 * per_duty
    np.testing.assert_allclose(bank.stiffness_nm_per_rad, expected, rtol=1e-12)
    np.testing.assert_allclose(expected, [50.06, 79.39], rtol=1e-3)
    for ticks in (1, 7, 100):
        bank.reset(np.zeros(2))
        bank.set_goal(np.full(2, ticks / TICKS_PER_RAD))
        tau = bank.torque(np.zeros(2), np.zeros(2), 1e-3)
        np.testing.assert_allclose(bank.duty, 850 / 128 * ticks / 885)
        np.testing.assert_allclose(tau, expected * ticks / TICKS_PER_RAD, rtol=1e-9)
    # saturation: beyond 0.9625 * 885 / (850/128) = 128.3 ticks the duty is at the H-bridge limit
    bank.set_goal(np.full(2, 129 / TICKS_PER_RAD))
    bank.torque(np.zeros(2), np.zeros(2), 1e-3)
    np.testing.assert_allclose(bank.duty, 0.9625)


def test_p_gain_scales_and_pwm_limit_caps():
    bank = ServoBank(SPECS, PidGains(p=425.0), pwm_limit=np.array([442.5, 885.0]))
    bank.reset(np.zeros(2))
    bank.set_goal(np.full(2, 100 / TICKS_PER_RAD))
    bank.torque(np.zeros(2), np.zeros(2), 1e-3)
    np.testing.assert_allclose(bank.duty, [425 / 128 * 100 / 885] * 2)
    bank.set_goal(np.full(2, FAR))
    bank.torque(np.zeros(2), np.zeros(2), 1e-3)
    np.testing.assert_allclose(bank.duty, [0.5, 0.9625], rtol=1e-9)


def test_encoder_quantisation_gives_a_half_tick_dead_band():
    bank = ServoBank([MX64])
    bank.reset(np.zeros(1))
    assert bank.torque(np.array([0.49 / TICKS_PER_RAD]), np.zeros(1), 1e-3)[0] == 0.0
    assert bank.torque(np.array([0.51 / TICKS_PER_RAD]), np.zeros(1), 1e-3)[0] < 0.0
    smooth = ServoBank([MX64], quantise_encoder=False)
    smooth.reset(np.zeros(1))
    assert smooth.torque(np.array([0.49 / TICKS_PER_RAD]), np.zeros(1), 1e-3)[0] < 0.0
    np.testing.assert_allclose(quantise_position_rad(np.array([0.49, 0.51]) / TICKS_PER_RAD),
                               [0.0, 1 / TICKS_PER_RAD])


def test_integral_and_derivative_units():
    dt = 1e-3
    bank = ServoBank([MX64], PidGains(p=0.0, i=6553.6, d=160.0))  # K_I = 0.1, K_D = 10
    bank.reset(np.zeros(1))
    bank.set_goal(np.array([10 / TICKS_PER_RAD]))
    for _ in range(5):  # integral of 10 ticks over 5 firmware periods
        bank.torque(np.zeros(1), np.zeros(1), dt)
    np.testing.assert_allclose(bank.duty, 0.1 * 10 * 5 / 885)
    # D on measured speed: 1 rad/s = TICKS_PER_RAD * T_fw ticks per cycle, opposing motion
    d_only = ServoBank([MX64], PidGains(p=0.0, i=0.0, d=160.0))
    d_only.reset(np.zeros(1))
    d_only.torque(np.zeros(1), np.ones(1), dt)
    np.testing.assert_allclose(d_only.duty, -10 * TICKS_PER_RAD * 1e-3 / 885)
    # anti-windup: the integral term alone never exceeds the PWM limit
    for _ in range(2000):  # 10 ticks * 0.1 per cycle: the PWM limit after 885 cycles
        bank.torque(np.zeros(1), np.zeros(1), dt)
    np.testing.assert_allclose(bank.duty, 0.9625)
    bank.set_goal(np.zeros(1))
    bank.torque(np.zeros(1), np.zeros(1), dt)
    assert bank.duty[0] <= 1.0 + 1e-12
    with pytest.raises(ValueError, match="PID gain p"):
        bank.set_pid_gains(PidGains(p=-1.0))
    with pytest.raises(ValueError, match="PID gain d"):
        bank.set_pid_gains(PidGains(d=20000.0))


def test_present_current_quantised_signed_and_noise_free_by_default():
    bank = ServoBank(SPECS)
    for sign in (1.0, -1.0):
        bank.reset(np.zeros(2))
        bank.set_goal(np.full(2, sign * 37 / TICKS_PER_RAD))
        bank.torque(np.zeros(2), np.zeros(2), 1e-3)
        reported = bank.present_current_a()
        units = reported / CURRENT_UNIT_A
        np.testing.assert_allclose(units, np.rint(units), atol=1e-9)
        assert np.all(np.sign(reported) == sign)
        np.testing.assert_allclose(reported, bank.motor_current_a, atol=CURRENT_UNIT_A / 2)
        np.testing.assert_array_equal(bank.present_current_a(), reported)  # no noise: repeatable
    assert ServoBank([MX64]).present_current_a()[0] == 0.0


def test_current_noise_deterministic_per_seed():
    def readings(seed):
        bank = ServoBank(SPECS * 15, current_noise_a=0.02, rng=np.random.default_rng(seed))
        bank.reset(np.zeros(30))
        bank.set_goal(np.full(30, 0.05))
        bank.torque(np.zeros(30), np.zeros(30), 1e-3)
        return np.array([bank.present_current_a() for _ in range(200)]), bank.motor_current_a.copy()

    a, true = readings(1)
    b, _ = readings(1)
    c, _ = readings(2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    err = a - true
    assert abs(err.mean()) < 0.003
    assert err.std() == pytest.approx(0.02, rel=0.05)
    with pytest.raises(ValueError, match="Generator"):
        ServoBank(SPECS, current_noise_a=0.01)


def test_electrical_power_non_negative_and_stall_value():
    bank = ServoBank(SPECS, standby_current_a=0.0)
    full_duty_torque(bank, np.zeros(2))
    np.testing.assert_allclose(bank.electrical_power_w(), 0.9625 * 14.8 * bank.stall_current_a, rtol=1e-9)
    default = ServoBank(SPECS)
    full_duty_torque(default, np.zeros(2))
    np.testing.assert_allclose(default.electrical_power_w() - bank.electrical_power_w(), 14.8 * 0.1)
    w0 = np.array([s.no_load_speed_rad_s for s in SPECS])
    for qdot in (-2.0 * w0, 2.0 * w0, 0.5 * w0, np.zeros(2)):
        for goal in (FAR, -FAR, 0.01):
            bank.reset(np.zeros(2))
            bank.set_goal(np.full(2, goal))
            bank.torque(np.zeros(2), qdot, 1e-3)
            assert np.all(bank.electrical_power_w() >= 0.0)
    bank.reset(np.zeros(2))
    bank.set_goal(np.full(2, FAR))
    bank.torque(np.zeros(2), 2.0 * w0, 1e-3)  # over-speeded: motor current negative, generating
    assert np.all(bank.motor_current_a < 0) and np.all(bank.electrical_power_w() == 0.0)


def test_torque_output_is_preallocated_and_read_only():
    bank = ServoBank(SPECS)
    bank.reset(np.zeros(2))
    first = bank.torque(np.zeros(2), np.zeros(2), 1e-3)
    second = bank.torque(np.ones(2), np.zeros(2), 1e-3)
    assert np.shares_memory(first, second)
    with pytest.raises(ValueError):
        first[0] = 1.0
    with pytest.raises(ValueError, match="shape"):
        bank.torque(np.zeros(3), np.zeros(2), 1e-3)


# ------------------------------------------------------------------ 1-DoF standalone integration
LINK_INERTIA = 1e-4  # kg m^2, a light distal link


def simulate(bank, goal, t_end, dt=1e-3, load=lambda q, qd: 0.0, inertia=None):
    """Semi-implicit Euler (velocity first, as PyBullet) of one joint; returns t, q, qdot, tau."""
    j = LINK_INERTIA + bank.armature_kg_m2[0] if inertia is None else inertia
    q = np.zeros(1)
    qd = np.zeros(1)
    bank.reset(q)
    bank.set_goal(np.array([goal]))
    n = int(round(t_end / dt))
    out = np.zeros((n, 4))
    for k in range(n):
        tau = bank.torque(q, qd, dt)[0]
        qd = qd + dt * (tau + load(q[0], qd[0])) / j
        q = q + dt * qd
        out[k] = (k * dt, q[0], qd[0], tau)
        if not np.isfinite(q[0]) or abs(q[0]) > 1e3:
            out[k + 1:] = np.nan
            break
    return out


def simulate_bank(bank, goal, t_end, load, dt=1e-3):
    """All servos of a bank against constant loads (Nm); returns the final speeds, rad/s."""
    j = LINK_INERTIA + bank.armature_kg_m2
    q = np.zeros(bank.n)
    qd = np.zeros(bank.n)
    bank.reset(q)
    bank.set_goal(np.full(bank.n, goal))
    for _ in range(int(round(t_end / dt))):
        qd = qd + dt * (bank.torque(q, qd, dt) + load) / j
        q = q + dt * qd
    return qd


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.model)
def test_1dof_tracks_a_goal_without_oscillation(spec):
    bank = ServoBank([spec])
    goal = 0.3
    run = simulate(bank, goal, 1.5)
    q, qd = run[:, 1], run[:, 2]
    assert np.max(np.abs(qd)) <= 1.2 * spec.no_load_speed_rad_s
    t_90 = run[np.argmax(q > 0.9 * goal), 0]
    assert t_90 < 0.25
    assert np.max(q) - goal < 0.05 * goal
    reversals = np.count_nonzero(np.diff(np.sign(qd[np.abs(qd) > 1e-3])) != 0)
    assert reversals <= 1
    tail = run[run[:, 0] > 1.0]
    assert np.max(np.abs(tail[:, 1] - goal)) <= 3 / TICKS_PER_RAD  # friction holds within a few ticks
    assert np.max(np.abs(tail[:, 2])) < 1e-2


def test_1dof_needs_the_armature_at_1khz():
    bank = ServoBank([MX64])
    assert max_stable_dt_s(bank, LINK_INERTIA)[0] > 2e-3  # with armature: margin > 2 at 1 ms
    run = simulate(ServoBank([MX64]), 0.3, 0.2, inertia=LINK_INERTIA)  # PyBullet without the armature
    assert not np.all(np.isfinite(run[:, 1])) or np.max(np.abs(run[:, 2])) > 20.0


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.model)
def test_1dof_static_load_is_shared_by_motor_and_friction(spec):
    """A load ramped on at rest back-drives the gearbox: friction helps hold it, so k_t I < load."""
    bank = ServoBank([spec], quantise_encoder=False)
    load = 0.3 * bank.stall_torque_nm[0]
    run = simulate(bank, 0.0, 2.0, load=lambda q, qd: -load)
    assert abs(run[-1, 2]) < 1e-3 and run[-1, 3] == pytest.approx(load, rel=1e-3)
    motor = bank.motor_torque_nm[0]
    assert 0.4 * load < motor < 0.9 * load
    assert bank.housing_temperature_c[0] > 25.0 and bank.winding_temperature_c[0] > bank.housing_temperature_c[0]


def test_weaver_bank_is_30_joints_with_the_paper_servos():
    specs = [WEAVER.servo(j) for _ in range(6) for j in range(5)]
    bank = ServoBank(specs)
    assert bank.armature_kg_m2.shape == (30,)
    kt = {"MX-64": 1.6017, "MX-106": 2.2088}
    np.testing.assert_allclose(bank.kt_nm_per_a, [kt[s.model] for s in specs])
    assert np.all(max_stable_dt_s(bank, 1e-4) > 2.0 / 1140)  # margin > 2 at the scenarios' 1140 Hz


def test_unknown_servo_type_and_numpy_only_modules():
    import subprocess
    import sys
    from dataclasses import replace

    with pytest.raises(ValueError, match="no identified parameters"):
        ServoBank([replace(MX64, model="XM-430")])
    code = ("import sys, weaver_sandbox.sim.servo_stability, weaver_sandbox.studies.servo_bench; "
            "assert 'pybullet' not in sys.modules and 'matplotlib' not in sys.modules")
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
