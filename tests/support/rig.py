"""The rig of the hardware tests: an emulator of the 30-servo bus on a pty and a matching config."""

from contextlib import contextmanager

import numpy as np

from weaver_sandbox.config.hardware import load_hardware_config
from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.emulator.server import ServoBusEmulator

#: The hardware config loaded with no file and no overrides.
BASE = load_hardware_config()
#: Control rate of the rig (Hz).
RATE_HZ = 150.0  # the in-process bus cycle (read + write of 30 servos) takes ~5 ms
#: The emulated servos' start angles (rad), one row per leg: a fixed, irregular pose.
Q_START = np.random.default_rng(7).uniform(-0.25, 0.25, (6, 5))


@contextmanager
def rig(initial_q=Q_START, seed=0, **overrides):
    """An emulator and a matching config: 150 Hz, generous timeouts, comm window and bus watchdog.

    Tests count ticks rather than time and assert the tick rate only at 50 Hz, so a loaded machine
    (the emulator shares the CPU) slows them down but does not fail them."""
    settings = dict(latency_timer_ms=8.0, control_rate_hz=RATE_HZ, comm_failure_window_s=0.3, max_goal_step_deg=2.0,
                    bus_watchdog_ms=1000)  # 1 s: a starved test process must not trip it (watchdog tests set their own)
    settings.update(overrides)
    with ServoBusEmulator.from_config(BASE, initial_q_rad=initial_q, seed=seed) as emu:
        yield emu, load_hardware_config(port=emu.port, **settings)


def tick_range(cfg):
    """The lowest and highest goal (encoder ticks) of each servo ID that the joint limits allow."""
    lo, hi = cfg.joint_limits_rad()
    a = pr.rad_to_ticks(lo, cfg.direction_array(), cfg.zero_offset_array())
    b = pr.rad_to_ticks(hi, cfg.direction_array(), cfg.zero_offset_array())
    ids = cfg.id_array().ravel()
    return dict(zip(ids, np.minimum(a, b).ravel(), strict=True)), dict(zip(ids, np.maximum(a, b).ravel(), strict=True))


def assert_bus_goals_within_limits(emu, cfg):
    """Every goal position that reached the emulated bus lies within its servo's tick range."""
    low, high = tick_range(cfg)
    log = emu.goal_log()
    assert log, "no goal reached the bus"
    for g in log:
        assert low[g.dxl_id] <= g.ticks <= high[g.dxl_id], g


def run_until_stop(robot, ticks=400):
    """Run the read-write-step loop, holding the last goal, until a safety stop is raised (at most ``ticks``)."""
    for _ in range(ticks):
        robot.read()
        robot.write_goal_positions(robot.last_goal_rad)
        robot.step()
    raise AssertionError("no safety stop")
