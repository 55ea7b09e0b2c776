"""The physics-backed servo bus: a simulation behind the pty, driven through dynamixel-sdk.

A fake simulation checks the plant's pacing (held until torque on, one step per lag, slip when the
host cannot keep up) and the lockstep stepping (one step per goal sync write, no clock); a short
PyBullet run checks that currents carry gravity through the bus; lockstep bus runs of slope_20 equal
the direct session tick for tick (2.5 s here, 12 s twice in the slow acceptance run); the clocked
pacings keep a smoke test.
"""

import subprocess
import sys
import time

import numpy as np
import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.config.hardware import load_hardware_config
from weaver_sandbox.config.scenario import load_scenario
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.emulator.physics import SimPlant
from weaver_sandbox.hardware.emulator.servo import EmulatedServo, ServoSetup
from weaver_sandbox.hardware.protocol import Addr
from weaver_sandbox.studies.bus_comparison import compare, run_direct, run_through_bus
from weaver_sandbox.studies.lockstep import differences, run_direct_lockstep

pytestmark = pytest.mark.realtime  # paced by the wall clock (select with -m realtime)

CFG = load_hardware_config()


class FakeSim:
    """A RobotInterface stand-in: joints follow their goals at once, current = 0.1 A * goal."""

    dt_s = 0.01

    def __init__(self):
        self.q, self.steps, self.gains = np.zeros((6, 5)), 0, []

    def read(self):
        return Observation(t_s=self.steps * self.dt_s, q_rad=self.q.copy(), current_a=0.1 * self.q,
                           torque_nm=self.q.copy(), imu_roll_rad=0.01, imu_pitch_rad=-0.02, imu_rate_rad_s=np.zeros(3))

    def write_goal_positions(self, q):
        self._goal = np.asarray(q)

    def step(self):
        self.q, self.steps = self._goal.copy(), self.steps + 1

    def ground_truth(self):
        return type("Truth", (), {"qdot_rad_s": np.zeros((6, 5))})()

    def set_pid_gains(self, p, i, d):
        self.gains.append(np.array(p))


def _plant_and_servos(pacing="wall"):
    sim = FakeSim()
    ids = [int(i) for i in CFG.id_array().ravel()]
    plant = SimPlant(sim, ids, CFG.direction_array(), CFG.zero_offset_array(), pacing=pacing)
    specs = CFG.servo_spec_array()
    servos = {i: EmulatedServo(ServoSetup(i, specs[k // 5][k % 5]), 14.8, 0.0) for k, i in enumerate(ids)}
    plant.advance(servos, 0.0)
    return sim, plant, servos


def test_plant_is_held_until_torque_on_then_paced_and_slips_when_behind():
    sim, plant, servos = _plant_and_servos()
    assert plant.pace(5.0) == 0.0 and sim.steps == 0  # torque off: the robot is held, time stands still
    for s in servos.values():
        s.table[Addr.TORQUE_ENABLE] = 1
        s.table[Addr.GOAL_POSITION:Addr.GOAL_POSITION + 4] = (2148).to_bytes(4, "little")
    assert plant.pace(5.0) == 0.0  # starts now: wall 5.0 s is simulated 0
    assert plant.pace(5.015) == pytest.approx(0.01) and sim.steps == 1  # one step per call when behind
    assert plant.pace(5.016) == pytest.approx(0.01)  # not yet due
    plant.pace(9.0)  # the host stalled 4 s: at most max_lag_s is caught up, the rest slips
    for _ in range(20):
        plant.pace(9.0)
    assert plant.now(9.0) <= 0.01 + plant.max_lag_s + 2 * sim.dt_s
    assert plant.real_time_factor(9.0) < 0.1
    q = sim.q.ravel()[0]
    assert servos[11].position_ticks == pytest.approx(2148, abs=1e-6) and q != 0.0  # goal went in, present out
    assert sim.gains and sim.gains[-1].min() > 0  # torque on: the table's P gain


def test_bus_pacing_waits_for_a_quiet_client():
    sim, plant, servos = _plant_and_servos(pacing="bus")
    for s in servos.values():
        s.table[Addr.TORQUE_ENABLE] = 1
    plant.pace(0.0)
    plant.heard(0.0)
    for k in range(1, 200):  # 2 s of wall time, no packet after t = 0
        plant.pace(0.01 * k)
    assert plant.now(2.0) <= plant.bus_horizon_s + sim.dt_s  # the world waited for the client
    plant.heard(plant.now(2.0))
    for k in range(1, 10):
        plant.pace(2.0 + 0.01 * k)
    assert plant.now(2.1) > plant.bus_horizon_s + 2 * sim.dt_s  # and went on, without a burst
    assert plant.now(2.1) <= plant.bus_horizon_s + 11 * sim.dt_s
    with pytest.raises(ValueError, match="pacing"):
        SimPlant(sim, plant.ids, CFG.direction_array(), CFG.zero_offset_array(), pacing="sometimes")


@pytest.mark.sim
def test_physics_bus_reports_gravity_loaded_currents_and_ends_with_torque_off():
    """Standing on flat ground through the bus: the femurs carry the body (no such current on a bench)."""
    run = run_through_bus("flat", [], duration_s=2.5, forward_mps=0.0, ramp_s=1.0)
    current = np.abs(run.adapter["current_a"][-20:])  # (ticks, 6, 5), the last half second
    assert np.median(current[:, :, 2]) > 0.2  # femur, A
    assert "torque off confirmed by all 30 servos" in run.bus_summary and "stop: none" in run.bus_summary
    assert run.series["t_s"][-1] >= 2.0


def _packet(instruction, addr, body=b""):
    return pr.Packet(pr.BROADCAST_ID, instruction, pr.le_bytes(addr, 2) + pr.le_bytes(4, 2) + body)


def test_lockstep_steps_once_per_goal_sync_write_after_torque_on_and_never_on_the_clock():
    sim, plant, servos = _plant_and_servos(pacing="lockstep")
    write = _packet(pr.Instruction.SYNC_WRITE, Addr.GOAL_POSITION)
    assert not plant.received(write, 1.0) and sim.steps == 0  # torque off: held
    for s in servos.values():
        s.table[Addr.TORQUE_ENABLE] = 1
        s.table[Addr.GOAL_POSITION:Addr.GOAL_POSITION + 4] = (2148).to_bytes(4, "little")
    for wall in (1.0, 5.0, 100.0):
        assert plant.pace(wall) == 0.0  # the wall clock never steps it
    assert not plant.received(_packet(pr.Instruction.SYNC_READ, Addr.INDIRECT_DATA_1), 100.0)
    assert not plant.received(_packet(pr.Instruction.SYNC_WRITE, Addr.TORQUE_ENABLE), 100.0)
    assert plant.received(write, 100.0) and sim.steps == 1 and plant.now(0.0) == pytest.approx(sim.dt_s)
    assert servos[11].position_ticks == pytest.approx(2148, abs=1e-6)  # the goals of that write went in
    assert plant.received(write, 100.0) and sim.steps == 2


def _equal_within_rounding(direct, bus):
    """The adapter's records of two runs: same length, same times, positions and goals within one encoder
    tick, currents within one current unit (measured: 0 everywhere); the body path within 1 mm."""
    gaps = differences(direct.adapter, bus.adapter)
    assert gaps["length_gap"] == 0 and gaps["t_s"] == 0.0, gaps
    assert gaps["q_rad"] <= 1 and gaps["q_goal_rad"] <= 1 and gaps["current_a"] <= 1, gaps
    n = len(bus.series["t_s"])
    assert np.abs(direct.series["body_pos_m"][:n] - bus.series["body_pos_m"]).max() < 1e-3
    return gaps


LOCKSTEP_OVERRIDES = ["terrain.run_up_m=0.2"]


def _direct_lockstep(duration_s):
    scenario = load_scenario("slope_20", LOCKSTEP_OVERRIDES)
    return run_direct_lockstep(scenario, duration_s, 0.1, 1.0, CFG)


@pytest.mark.sim
def test_lockstep_bus_equals_the_direct_simulation_tick_for_tick():
    """2.5 s of slope_20 (impedance + inclination) through a lockstep bus: what the adapter read and sent
    is the direct session's behind the protocol's rounding, tick for tick."""
    direct = _direct_lockstep(2.5)
    bus = run_through_bus("slope_20", LOCKSTEP_OVERRIDES, 2.5, 0.1, 1.0, pacing="lockstep")
    assert len(bus.adapter["t_s"]) == int(np.ceil(2.5 * CFG.control_rate_hz))  # none lost or doubled
    _equal_within_rounding(direct, bus)
    assert "torque off confirmed by all 30 servos" in bus.bus_summary and "stop: none" in bus.bus_summary


@pytest.mark.slow
@pytest.mark.sim
def test_slope_20_climb_through_a_lockstep_bus_is_the_direct_climb():
    """Acceptance (issues 16, 29): impedance + inclination climbing slope_20 for 12 s through a lockstep
    bus twice gives identical records, equal to the direct session's tick for tick; it climbs and walks."""
    duration_s = 12.0
    direct = _direct_lockstep(duration_s)
    first, second = (run_through_bus("slope_20", LOCKSTEP_OVERRIDES, duration_s, 0.1, 1.0, pacing="lockstep")
                     for _ in range(2))
    for key in ("t_s", "q_rad", "q_goal_rad", "current_a"):
        assert np.array_equal(first.adapter[key], second.adapter[key]), key
    assert np.array_equal(first.series["body_pos_m"], second.series["body_pos_m"])
    print(_equal_within_rounding(direct, first))
    summary = compare(direct, first, walk_from_s=1.0)
    assert summary["direct"]["rise_m"] > 0.01 and summary["bus"]["distance_m"] > 0.05, summary
    assert "torque off confirmed by all 30 servos" in first.bus_summary


@pytest.mark.sim
@pytest.mark.parametrize("pacing", ["wall", "bus"])
def test_asynchronous_pacings_walk_at_rate_and_end_with_torque_off(pacing):
    """Smoke test of the clocked pacings: the robot walks on flat ground through the bus at >= 37 Hz and
    torque off is confirmed. How far a run lands from the direct one is reported, not asserted (D-201)."""
    direct = run_direct(load_scenario("flat"), 3.0, 0.1, 1.0)
    bus = run_through_bus("flat", [], 3.0, 0.1, 1.0, pacing=pacing)
    summary = compare(direct, bus, walk_from_s=1.0)
    print(pacing, {k: round(v, 3) for k, v in summary["bus"].items() if isinstance(v, float)},
          "direct distance", round(summary["direct"]["distance_m"], 3), "path gap", round(summary["max_path_gap_m"], 3))
    assert summary["bus"]["distance_m"] > 0.03, summary
    assert bus.tick_rate_hz >= 37.0, bus.bus_summary
    assert "torque off confirmed by all 30 servos" in bus.bus_summary


@pytest.mark.sim
@pytest.mark.parametrize("pacing", ["wall", "lockstep"])
def test_cli_run_drives_the_physics_bus(tmp_path, pacing):
    """`weaver hardware run --controller impedance --inclination --port PTY` on `emulate --physics` (on the
    link's simulated time; in lockstep that clock advances one tick per cycle)."""
    link = tmp_path / "link.bin"
    cmd = [sys.executable, "-m", "weaver_sandbox", "hardware", "emulate", "--physics", "flat", "--link", str(link),
           "--duration", "120", "--pacing", pacing]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    try:
        port = proc.stdout.readline().split(" on ")[-1].strip()
        config = tmp_path / "cfg.yaml"
        plugin = "weaver_sandbox.hardware.emulator.link:LinkImu"
        config.write_text(f'imu: {{plugin: "{plugin}", options: {{path: {link}}}}}\n', encoding="utf-8")
        wall0 = time.monotonic()
        res = CliRunner().invoke(main, ["hardware", "run", "--controller", "impedance", "--inclination", "--port", port,
                                        "--config", str(config), "--ramp-s", "1", "--duration", "2",
                                        "--forward-mps", "0.05", "--sim-clock", str(link)])
        wall_s = time.monotonic() - wall0
    finally:
        proc.terminate()
        out, _ = proc.communicate(timeout=60)
    assert res.exit_code == 0, res.output
    assert "torque off confirmed by all 30 servos" in res.output and "0 failed reads" in res.output
    assert "real-time factor" in out
    if pacing == "lockstep":  # one step per cycle, none waited out (a stalled sleep costs 1 s a tick)
        assert "114 ticks at 38.0 Hz" in res.output and wall_s < 60.0, res.output
