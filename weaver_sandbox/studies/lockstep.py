"""Lockstep hardware-in-the-loop: the steppable session behind the bus, and its direct twin (D-200).

* :class:`SessionStepper` puts a :class:`~weaver_sandbox.studies.session.Simulation` behind
  ``weaver hardware emulate --physics SCENARIO --pacing lockstep``: the emulator's plant
  (:class:`~weaver_sandbox.hardware.emulator.physics.SimPlant`) steps it one control tick per Goal
  Position sync write, with the goals that arrived.
* :func:`run_direct_lockstep` is the same scenario and the same walking stack on the session directly,
  behind :class:`~weaver_sandbox.hardware.lockstep.BusRounding` (the protocol's conversions), so its
  per-tick record equals what the adapter records through a lockstep bus.
* :func:`differences` is the largest difference per channel between two runs' adapter records.
"""

from __future__ import annotations

import time

import numpy as np

from weaver_sandbox.core.dynamixel.units import CURRENT_UNIT_A, RAD_PER_TICK
from weaver_sandbox.hardware.lockstep import POWER_UP_GAINS, BusRounding
from weaver_sandbox.studies.bus_comparison import RunRecord, walking_stack
from weaver_sandbox.studies.session import Simulation

#: The unit each channel's difference is stated in: (key, unit name, size of one unit).
CHANNELS = (("t_s", "s", 1.0), ("q_rad", "ticks", RAD_PER_TICK), ("q_goal_rad", "ticks", RAD_PER_TICK),
            ("current_a", "current units", CURRENT_UNIT_A))


class SessionStepper:
    """A reset :class:`Simulation` as the plant's :class:`~weaver_sandbox.hardware.emulator.physics.Stepper`.

    Each :meth:`step` is ``session.step(goals)``; once the session has ended (its termination monitor,
    or its ``duration_s``) the robot is stepped directly, so the bus keeps serving (recording stops)."""

    def __init__(self, session: Simulation) -> None:
        self.session = session
        self.dt_s = session.dt_s
        self._goal = np.array(session.observation.q_rad, dtype=float)

    def read(self):
        return self.session.observation if not self.session.done else self.session.robot.read()

    def ground_truth(self):
        return self.session.truth if not self.session.done else self.session.robot.ground_truth()

    def write_goal_positions(self, q_goal_rad: np.ndarray) -> None:
        self._goal = np.array(q_goal_rad, dtype=float)

    def step(self) -> None:
        if not self.session.done:
            self.session.step(self._goal)
            return
        robot = self.session.robot
        robot.write_goal_positions(self._goal)
        robot.step()

    def set_pid_gains(self, p_gain, i_gain, d_gain) -> None:
        self.session.robot.set_pid_gains(p_gain, i_gain, d_gain)

    def close(self) -> None:
        self.session.close()


def run_direct_lockstep(scenario, duration_s: float, forward_mps: float, ramp_s: float, config) -> RunRecord:
    """The walking stack of :func:`~weaver_sandbox.studies.bus_comparison.walking_stack` on the session of
    ``scenario`` directly, behind the protocol's rounding of hardware ``config``, for ``duration_s``.
    ``adapter``: what the adapter would record (run_loop's keys); ``series``: the session's ground truth.
    The simulation's control rate is the config's (one adapter cycle, one step), as on the lockstep bus."""
    def factory(_scenario, dt_s, _rng, _params):
        return BusRounding(walking_stack(config.dt_s, forward_mps, ramp_s, duration_s - ramp_s), config, dt_s)

    wall0 = time.perf_counter()
    sim_keys = scenario.sim.model_copy(update={"control_rate_hz": config.control_rate_hz})
    scenario = scenario.model_copy(update={"duration_s": duration_s, "sim": sim_keys})
    with Simulation(scenario, controller=factory) as sim:
        sim.reset()
        sim.robot.set_pid_gains(*(np.full((6, 5), g) for g in POWER_UP_GAINS))  # as the plant's first step
        while not sim.done:
            sim.step()
        rounding, series = sim.controller, sim.result().series
    return RunRecord("direct simulation, bus rounding", series, 1.0 / sim.dt_s, time.perf_counter() - wall0,
                     adapter=rounding.log.arrays())


def differences(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> dict[str, float]:
    """Largest difference per channel of two adapter records over their common ticks, in the units of
    :data:`CHANNELS` (encoder ticks, current units, s), plus ``ticks`` (the common length) and
    ``length_gap`` (how many more ticks one has)."""
    n = min(len(a["t_s"]), len(b["t_s"]))
    out = {"ticks": float(n), "length_gap": float(abs(len(a["t_s"]) - len(b["t_s"])))}
    for key, _unit, size in CHANNELS:
        d = np.abs(np.asarray(a[key][:n], dtype=float) - np.asarray(b[key][:n], dtype=float))
        out[key] = float(d.max() / size) if n else 0.0
    return out
