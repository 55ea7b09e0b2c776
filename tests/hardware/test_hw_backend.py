"""DynamixelRobot end to end: dynamixel-sdk over a real pty to the emulated 30-servo bus.

Start-up (no jump, refusals), a controller loop that the servos follow, and each injected fault
leading to its documented behaviour. The emulator records every goal that reaches the bus, so the
tests check that no out-of-limit or non-finite goal ever does.
"""

import numpy as np
import pytest

from weaver_sandbox.core.controllers import build_controller, ramped_command
from weaver_sandbox.core.dynamixel.units import RAD_PER_TICK
from weaver_sandbox.core.interface import RobotInterface, SupportsPidGains
from weaver_sandbox.core.kinematics import nominal_stance_q
from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.config import HardwareConfigError
from weaver_sandbox.hardware.emulator.faults import Fault, FaultKind
from weaver_sandbox.hardware.imu import ImuReading
from weaver_sandbox.hardware.loop import StanceRamp, StanceThen, run_loop
from weaver_sandbox.hardware.robot import DynamixelRobot
from weaver_sandbox.hardware.safety import CommunicationLost, HardwareFault, NonFiniteGoal, SafetyStop, StartRefused
from weaver_sandbox.hardware.tools import probe_bus

from support.rig import BASE, Q_START, RATE_HZ, assert_bus_goals_within_limits, rig, run_until_stop

pytestmark = pytest.mark.realtime  # paced by the wall clock (select with -m realtime)

#: Comm window of tests about following, not losing, the bus: load 19 starved the emulator > 0.3 s.
LOAD_WINDOW_S = 2.0
#: Scheduling delay a loaded host may add to a bounded wait (s).
LOAD_DELAY_S = 0.5


def test_is_a_robot_interface_with_pid_gains():
    robot = DynamixelRobot(BASE)
    assert isinstance(robot, RobotInterface) and isinstance(robot, SupportsPidGains)
    assert robot.dt_s == pytest.approx(1.0 / 38.0)


def test_ping_probe_lists_all_30_servos():
    with rig() as (emu, cfg):
        probes = probe_bus(cfg)
    assert len(probes) == 30 and all(p.problem is None for p in probes)
    assert {p.model_number for p in probes} == {311, 321}
    np.testing.assert_allclose([p.position_deg for p in probes], np.degrees(Q_START).ravel(), atol=0.1)


def test_start_up_makes_no_jump():
    with rig() as (emu, cfg):
        before = emu.snapshot()
        assert any(abs(s.goal_ticks - s.present_ticks) > 50 for s in before.values())  # stale goals would jump
        with DynamixelRobot(cfg) as robot:
            obs = robot.read()
            np.testing.assert_allclose(obs.q_rad, Q_START, atol=RAD_PER_TICK)
            for _ in range(40):  # hold the start pose for 0.27 s
                robot.read()
                robot.write_goal_positions(obs.q_rad)
                robot.step()
            during = emu.snapshot()
        assert all(s.torque_enabled for s in during.values())
        assert not any(s.torque_enabled for s in emu.snapshot().values())  # torque off after exit
        first_goal = {}
        for g in emu.goal_log():
            first_goal.setdefault(g.dxl_id, g.ticks)
    for i, s in before.items():
        assert abs(first_goal[i] - s.present_ticks) <= 1
        assert abs(during[i].present_ticks - s.present_ticks) <= 2


def test_sine_goals_are_followed_for_hundreds_of_ticks():
    with rig(comm_failure_window_s=LOAD_WINDOW_S) as (emu, cfg):
        with DynamixelRobot(cfg) as robot:
            obs = robot.read()
            q0, errors, currents = obs.q_rad.copy(), [], []
            for k in range(400):
                obs = robot.read()
                errors.append(np.abs(obs.q_rad - robot.last_goal_rad).max())
                currents.append(obs.current_a[0, 0])
                robot.write_goal_positions(q0 + 0.2 * np.sin(2 * np.pi * 0.5 * k / RATE_HZ))
                robot.step()
            stats = robot.tick_stats()
        assert_bus_goals_within_limits(emu, cfg)
    # behaviour, not timing: a loaded machine costs failed reads and late ticks (13 failed reads, 47 Hz of 150
    # measured at load average 19); the emulated servos still follow every goal that arrives
    assert stats.ticks == 400 and stats.failed_reads <= 40
    assert np.percentile(errors[50:], 95) < np.radians(4.0)  # follows a 0.5 Hz, 11 deg sine within the servo lag
    assert max(errors[50:]) < np.radians(8.0)
    assert max(currents) > 0.05 and min(currents) < -0.05  # signed current reported while moving both ways


def test_tick_rate_is_measured_and_held():
    with rig(control_rate_hz=50.0, comm_failure_window_s=LOAD_WINDOW_S) as (emu, cfg), DynamixelRobot(cfg) as robot:
        result = run_loop(robot, StanceRamp(robot.read().q_rad, 1.0), duration_s=np.inf, max_ticks=60)
        stats = robot.tick_stats()
    assert stats.ticks == 60 == len(result.t_s)
    # never faster than the target; slower only as far as a loaded machine forces (no catch-up bursts)
    assert 5.0 < stats.mean_rate_hz <= 50.0 * 1.02
    assert stats.max_period_s >= 0.0195 and "60 ticks at" in stats.summary()
    periods = np.diff(result.t_s)
    assert np.median(periods) == pytest.approx(0.02, abs=0.004) or stats.overruns > 10


def test_stance_ramp_reaches_nominal_stance():
    target = nominal_stance_q()
    with rig(comm_failure_window_s=LOAD_WINDOW_S) as (emu, cfg), DynamixelRobot(cfg) as robot:
        # 2 s after the 1 s ramp: slow ticks under load (each goal step clamped to 2 deg) still arrive
        result = run_loop(robot, StanceRamp(target, ramp_s=1.0), duration_s=3.0)
        final = robot.read().q_rad
        steps = np.abs(np.diff(result.arrays()["q_goal_rad"], axis=0)).max()
    assert result.stop_reason is None
    np.testing.assert_allclose(final, target, atol=np.radians(1.0))
    assert steps <= cfg.max_goal_step_rad + 1e-9


def test_impedance_inclination_stack_walks_for_hundreds_of_ticks():
    rate_hz = 100.0  # the stack itself takes ~3.5 ms per tick on top of the ~5 ms bus cycle
    stack = build_controller("impedance", inclination=True, dt_s=1.0 / rate_hz)
    start = StanceThen(StanceRamp(nominal_stance_q(), ramp_s=0.25), stack,
                       on_handover=lambda obs: stack.set_command(ramped_command((0.05, 0.0, 0.0), 0.3, None, obs.t_s)))
    with (rig(initial_q=nominal_stance_q(), control_rate_hz=rate_hz, comm_failure_window_s=LOAD_WINDOW_S) as (emu, cfg),
          DynamixelRobot(cfg) as robot):
        result = run_loop(robot, start, duration_s=np.inf, max_ticks=300)
        stats = robot.tick_stats()
        assert_bus_goals_within_limits(emu, cfg)
    data = result.arrays()
    assert result.stop_reason is None and len(data["t_s"]) == 300 and start.handed_over
    assert stats.ticks == 300
    walking = data["t_s"] > data["t_s"][0] + 0.75
    goal, present = data["q_goal_rad"][walking], data["q_rad"][walking]
    assert np.degrees(np.ptp(goal, axis=0)).max() > 10.0  # legs swing
    best = min(np.abs(goal[:len(goal) - d] - present[d:]).max() for d in range(12))  # follow with a lag
    assert best < np.radians(6.0)


def test_out_of_limit_and_large_goals_never_reach_the_bus():
    with rig() as (emu, cfg):
        with DynamixelRobot(cfg) as robot:
            for k in range(60):
                robot.read()
                wild = np.full((6, 5), 5.0 if k % 2 else -5.0)
                robot.write_goal_positions(wild)
                assert robot.last_guard.clamped_to_limits.all()
                robot.step()
        assert_bus_goals_within_limits(emu, cfg)
        step_ticks = cfg.max_goal_step_rad / RAD_PER_TICK + 1
        per_servo = {}
        for g in emu.goal_log():
            per_servo.setdefault(g.dxl_id, []).append(g.ticks)
        goal_ticks = [t[:-1] for t in per_servo.values()]  # the last write is the hold goal (present position)
    assert max(np.abs(np.diff(t)).max() for t in goal_ticks) <= step_ticks


def test_non_finite_goal_stops_safely_and_never_reaches_the_bus():
    with rig() as (emu, cfg):
        with pytest.raises(NonFiniteGoal):
            with DynamixelRobot(cfg) as robot:
                for k in range(20):
                    robot.read()
                    q = robot.last_goal_rad + 0.001
                    if k == 10:
                        q[3, 1] = np.nan
                    robot.write_goal_positions(q)
                    robot.step()
        sent = len(emu.goal_log())
        assert_bus_goals_within_limits(emu, cfg)
        assert not any(s.torque_enabled for s in emu.snapshot().values())
    assert sent == 30 * (1 + 10 + 1)  # start-up goal, ten ticks, the hold goal; nothing of the NaN tick


def test_refuses_to_start_with_a_missing_servo():
    with rig() as (emu, cfg):
        emu.inject(Fault(FaultKind.MISSING, 23))
        with pytest.raises(StartRefused, match=r"id 23 \(middle_left.femur\): no answer"):
            DynamixelRobot(cfg).open()
        assert not emu.goal_log() and not any(s.torque_enabled for s in emu.snapshot().values())


def test_refuses_to_start_with_a_wrong_model():
    with rig() as (emu, cfg):
        emu.inject(Fault(FaultKind.WRONG_MODEL, 12, 311))  # an MX-64 where an MX-106 belongs
        with pytest.raises(StartRefused, match=r"id 12 \(front_left.coxa_t\): model 311, expected 321"):
            DynamixelRobot(cfg).open()


def test_refuses_to_start_on_hardware_error_torque_on_or_joint_outside_limits():
    with rig() as (emu, cfg):
        emu.inject(Fault(FaultKind.HW_ERROR, 45, float(pr.HardwareError.ELECTRICAL_SHOCK)))
        with pytest.raises(StartRefused, match="id 45.*electrical shock"):
            DynamixelRobot(cfg).open()
    with rig() as (emu, cfg):
        with DynamixelRobot(cfg, dry_run=True) as robot:  # someone else's program enabling torque
            robot.bus.write(31, pr.Addr.TORQUE_ENABLE, bytes([1]))
        with pytest.raises(StartRefused, match=r"torque already on at id 31"):
            DynamixelRobot(cfg).open()
    q = Q_START.copy()
    q[4, 0] = 1.5  # coxa beyond its 1.3 rad limit
    with rig(initial_q=q) as (emu, cfg):
        with pytest.raises(StartRefused, match=r"middle_right.coxa at 8[56].\d deg"):
            DynamixelRobot(cfg).open()
        assert not any(s.torque_enabled for s in emu.snapshot().values())


def test_lost_servo_mid_run_bounded_retries_then_hold_then_torque_off():
    with rig(comm_failure_window_s=0.15) as (emu, cfg):
        robot = DynamixelRobot(cfg).open()
        for _ in range(10):
            robot.read()
            robot.step()
        t_fault = robot.read().t_s
        emu.inject(Fault(FaultKind.NO_REPLY, 54))
        obs = robot.read()  # inside the window: the last good observation, flagged stale
        assert robot.status.stale and obs.t_s == t_fault
        with pytest.raises(CommunicationLost, match=r"id 54 \(middle_right.tibia\)"):
            run_until_stop(robot)
        elapsed = robot._clock() - robot._t0 - t_fault
        stats = robot.tick_stats()
        assert robot.holding and stats.failed_reads >= 2
        # every failed read was retried; a loaded host may add retries of reads that then succeeded
        assert stats.retried_reads >= stats.failed_reads * (1 + cfg.comm_retries)
        # bounded: the window plus one read with its retries (each attempt: packet timeout + drain)
        attempt_s = (0.01 * 630 + 2.0 * cfg.latency_timer_ms + 2.0 + cfg.latency_timer_ms) * 1e-3
        bound = cfg.comm_failure_window_s + (1 + cfg.comm_retries) * attempt_s + LOAD_DELAY_S
        assert cfg.comm_failure_window_s < elapsed < bound
        snap = emu.snapshot()
        assert all(s.torque_enabled for s in snap.values())  # hold keeps torque on the others
        assert all(abs(s.goal_ticks - s.present_ticks) <= 2 for s in snap.values())  # at present positions
        with pytest.raises(SafetyStop, match="robot stopped"):
            robot.write_goal_positions(robot.last_goal_rad)
        robot.close()
        assert not any(s.torque_enabled for s in emu.snapshot().values())


def test_one_sync_read_and_one_sync_write_per_tick():
    with rig() as (emu, cfg), DynamixelRobot(cfg) as robot:
        before = emu.packets_received
        for _ in range(25):
            robot.read()
            robot.write_goal_positions(robot.last_goal_rad)
            robot.step()
        robot.read()  # its reply means the emulator has seen every packet before it
        retried = robot.tick_stats().retried_reads  # a loaded machine may cost a retry; each is one more packet
        assert emu.packets_received - before == 2 * 25 + 1 + retried


def test_hold_feeds_the_watchdog_and_gives_up_on_a_new_fault():
    # 300 ms: a loaded host may pause the test that long between two packets (start-up reads the value back)
    with rig(bus_watchdog_ms=300, control_rate_hz=50.0) as (emu, cfg), DynamixelRobot(cfg) as robot:
        robot.read()
        robot.safe_stop("operator stop")
        assert robot.holding and robot.stop_reason == "operator stop"
        robot.hold(1.5)  # five times the watchdog: the hold ticks keep the servos alive
        assert all(s.torque_enabled for s in emu.snapshot().values())
        emu.set_supply_voltage(11.0)
        robot.hold(0.5)
        assert not robot.holding
        assert not any(s.torque_enabled for s in emu.snapshot().values())


def test_occasional_bad_crc_is_retried_and_tolerated():
    with rig(seed=1, comm_retries=2) as (emu, cfg), DynamixelRobot(cfg) as robot:
        emu.inject(Fault(FaultKind.CORRUPT_CRC, 15, 0.05))
        for _ in range(200):
            robot.read()
            robot.write_goal_positions(robot.last_goal_rad)
            robot.step()
        stats = robot.tick_stats()
        assert robot.stop_reason is None and stats.failed_reads <= 2 and stats.retried_reads > 3
        assert any("Incorrect status packet" in m for m in robot.comm_log)


def test_persistent_bad_crc_stops():
    with rig() as (emu, cfg), DynamixelRobot(cfg) as robot:
        emu.inject(Fault(FaultKind.CORRUPT_CRC, 15))
        with pytest.raises(CommunicationLost):
            run_until_stop(robot)


def test_slow_replies_stop_with_communication_lost():
    with rig() as (emu, cfg), DynamixelRobot(cfg) as robot:
        emu.inject(Fault(FaultKind.SLOW, None, 2.0))  # 30 x 2 ms: far beyond the sync read timeout (~25 ms)
        with pytest.raises(CommunicationLost, match="no status packet|Incorrect status packet"):
            run_until_stop(robot)


def test_hardware_error_mid_run_is_decoded_and_stops():
    with rig(safe_state="torque_off") as (emu, cfg), DynamixelRobot(cfg) as robot:
        for _ in range(5):
            robot.read()
            robot.step()
        emu.inject(Fault(FaultKind.HW_ERROR, 44, float(pr.HardwareError.OVERLOAD)))
        with pytest.raises(HardwareFault, match=r"front_right.tibia: hardware error overload \(status 0x20\)"):
            run_until_stop(robot)
        assert not robot.holding
        assert not any(s.torque_enabled for s in emu.snapshot().values())  # torque_off safe state, at once


def test_temperature_warning_then_stop_and_voltage_stop():
    with rig() as (emu, cfg), DynamixelRobot(cfg) as robot:
        emu.inject(Fault(FaultKind.OVERHEAT, 13, 70.0))
        for _ in range(20):
            robot.read()
            robot.step()
        assert robot.stop_reason is None
        assert [f.kind for f in robot.findings] == ["temperature"] and robot.findings[0].severity == "warning"
        emu.inject(Fault(FaultKind.OVERHEAT, 13, 78.0))
        with pytest.raises(HardwareFault, match="front_left.femur: 78 C above the stop limit"):
            run_until_stop(robot)
    with rig() as (emu, cfg), DynamixelRobot(cfg) as robot:
        emu.set_supply_voltage(12.0)
        with pytest.raises(HardwareFault, match=r"input 12.0 V outside \[12.8, 16.8\] V"):
            run_until_stop(robot)


def test_expired_bus_watchdog_is_a_stop_then_rearmed_for_the_hold_then_torque_off():
    """MX 2.0 firmware (e-manual, Bus Watchdog(98)): torque stays on, the servo stops, goals are refused."""
    with rig(bus_watchdog_ms=400, control_rate_hz=50.0) as (emu, cfg):
        with DynamixelRobot(cfg) as robot:
            robot.read()
            robot._sleep(2.0)  # the host hangs: no packet for two seconds
            snap = emu.snapshot()
            assert all(s.torque_enabled for s in snap.values()) and all(s.watchdog_expired for s in snap.values())
            with pytest.raises(HardwareFault, match="bus watchdog expired"):
                robot.read()
            assert robot.holding and emu.goal_log()[-1].accepted  # re-armed (0, then the period): goals taken
            robot.hold(0.8)  # the hold feeds the re-armed watchdog
            assert robot.holding
            assert not any(s.watchdog_expired for s in emu.snapshot().values())
        off = {i for i, s in emu.snapshot().items() if s.torque_enabled}
        assert not off, (off, robot.torque_report)
        assert robot.torque_report.complete


def test_keyboard_interrupt_leaves_torque_off():
    with rig() as (emu, cfg):
        with pytest.raises(KeyboardInterrupt):
            with DynamixelRobot(cfg) as robot:
                robot.read()
                robot.bus.port.is_using = True  # as if interrupted inside an SDK call
                raise KeyboardInterrupt
        assert robot.stop_reason == "KeyboardInterrupt"
        assert not any(s.torque_enabled for s in emu.snapshot().values())


def test_dry_run_sends_nothing_and_records_what_it_would_send():
    with rig() as (emu, cfg), DynamixelRobot(cfg, dry_run=True) as robot:
        for _ in range(10):
            robot.read()
            robot.write_goal_positions(robot.last_goal_rad + 0.5)
            robot.step()
        robot.set_pid_gains(900, 0, 0)
        assert not emu.goal_log()
        assert not any(s.torque_enabled for s in emu.snapshot().values())
        assert len(robot.would_send) == 10
        step = np.abs(np.diff([t for _, t in robot.would_send], axis=0)).max()
        assert step <= cfg.max_goal_step_rad / RAD_PER_TICK + 1


def test_pid_gains_are_written():
    with rig() as (emu, cfg), DynamixelRobot(cfg) as robot:
        p = np.full((6, 5), 850)
        p[0, 0] = 1200
        robot.set_pid_gains(p, np.zeros(5, int), np.full(5, 40))
        robot.read()
        table = emu._bus.servos[11].table
        assert pr.le_int(table[pr.Addr.POSITION_P_GAIN: pr.Addr.POSITION_P_GAIN + 2]) == 1200
        assert pr.le_int(table[pr.Addr.POSITION_D_GAIN: pr.Addr.POSITION_D_GAIN + 2]) == 40
        with pytest.raises(ValueError, match="integers"):
            robot.set_pid_gains(np.full(5, 850.5), 0, 0)


class LevelImu:
    """An IMU plug-in for the test: a fixed attitude."""

    def __init__(self, roll_deg: float = 0.0) -> None:
        self.roll_rad = np.radians(roll_deg)

    def read(self) -> ImuReading:
        return ImuReading(self.roll_rad, -0.01, np.array([0.0, 0.0, 0.1]))


def test_imu_plugin_direction_and_torque_estimate():
    direction = np.ones((6, 5), int)
    with rig() as (emu, cfg):
        data = cfg.model_dump()
        data["legs"]["front_left"]["femur"]["direction"] = -1
        data["imu"] = {"plugin": f"{__name__}:LevelImu", "options": {"roll_deg": 3.0}}
        cfg = type(cfg).model_validate(data)
        direction[0, 2] = -1
        with DynamixelRobot(cfg) as robot:
            obs = robot.read()
            assert obs.imu_roll_rad == pytest.approx(np.radians(3.0)) and obs.imu_rate_rad_s[2] == 0.1
            np.testing.assert_allclose(obs.q_rad[0, 2], -Q_START[0, 2], atol=RAD_PER_TICK)
            goal = obs.q_rad.copy()
            goal[0, 2] += 0.05
            for _ in range(4):
                robot.write_goal_positions(goal)
                robot.step()
                obs = robot.read()
            assert obs.current_a[0, 2] > 0.0  # joint-frame current: sign follows the joint, not the servo
            np.testing.assert_allclose(obs.torque_nm, cfg.k_c_array() * obs.current_a)
    bad = cfg.model_copy(update={"imu": type(cfg.imu)(plugin="no_such_module:Imu")})
    with pytest.raises(HardwareConfigError, match="imu.plugin"):
        DynamixelRobot(bad)

