"""The bus's rounding on a direct simulation: the reference a lockstep bus run must equal tick for tick.

Through a lockstep bus (``weaver hardware emulate --physics SCENARIO --pacing lockstep``) the controller
sees what the protocol carries and the simulation gets what arrives, so a direct run is comparable only
with the same conversions around its controller (D-200). :class:`BusRounding` wraps a controller
(``reset(obs)`` / ``step(obs) -> (6, 5) goals``) and applies them:

* in: present position through the config's ticks (``rad -> ticks -> rad``; the simulation's servo
  model already reports whole encoder ticks, so this is a float re-expression, not a new rounding),
  present current through whole current units with the mounting direction (the simulation quantises to
  3.36 mA already), ``torque_nm = k_C I`` as :func:`~weaver_sandbox.hardware.joints.decode_block`
  computes it, time as ``tick * dt_s`` (the link file's simulated time);
* out: :func:`~weaver_sandbox.hardware.safety.guard_goal` from the previous goal (limits, largest
  step), then whole goal ticks back to rad -- exactly what :class:`~weaver_sandbox.hardware.robot.DynamixelRobot`
  sends and :class:`~weaver_sandbox.hardware.emulator.physics.SimPlant` applies.

``log`` keeps what the adapter's :func:`~weaver_sandbox.hardware.loop.run_loop` records (its
``LoopResult`` keys), so the two runs compare array by array.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from weaver_sandbox.core.dynamixel.units import CURRENT_UNIT_A
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.hardware.config import HardwareConfig
from weaver_sandbox.hardware.emulator.servo import DEFAULT_P_GAIN
from weaver_sandbox.hardware.joints import JointMap
from weaver_sandbox.hardware.loop import LoopResult
from weaver_sandbox.hardware.safety import guard_goal

#: Position P, I, D gains (control-table units) of an emulated servo after power-up: what the plant sends
#: the simulation at its first step when the adapter writes no gains.
POWER_UP_GAINS = (float(DEFAULT_P_GAIN), 0.0, 0.0)


class BusRounding:
    """``controller`` behind the protocol's conversions of ``config`` (see the module docstring);
    ``dt_s``: the simulation's control period (s)."""

    def __init__(self, controller, config: HardwareConfig, dt_s: float) -> None:
        self.controller, self.joints, self.dt_s = controller, JointMap(config), float(dt_s)
        self.log = LoopResult()
        self._tick = 0
        self._last_goal_rad = np.zeros((6, 5))

    def observe(self, obs: Observation) -> Observation:
        """``obs`` as the adapter decodes it off the bus after tick :attr:`_tick`."""
        j = self.joints
        q = j.to_rad(j.to_ticks(obs.q_rad))
        current = j.direction * np.rint(j.direction * np.asarray(obs.current_a) / CURRENT_UNIT_A) * CURRENT_UNIT_A
        return replace(obs, t_s=self._tick * self.dt_s, q_rad=q, current_a=current, torque_nm=j.k_c * current)

    def reset(self, obs: Observation) -> None:
        self._tick, self.log = 0, LoopResult()
        seen = self.observe(obs)
        self._last_goal_rad = seen.q_rad.copy()  # the adapter starts with goal = present position
        self.controller.reset(seen)

    def step(self, obs: Observation) -> np.ndarray:
        """The goals the plant applies (rad, whole ticks) for the controller's request on ``obs``."""
        seen = self.observe(obs)
        request = np.asarray(self.controller.step(seen), dtype=float)
        guarded = guard_goal(request, self._last_goal_rad, self.joints.limits).q_rad
        self._last_goal_rad = guarded
        log = self.log
        log.t_s.append(seen.t_s)
        log.q_rad.append(seen.q_rad.copy())
        log.q_request_rad.append(request.copy())
        log.q_goal_rad.append(guarded.copy())
        log.current_a.append(np.array(seen.current_a))
        self._tick += 1
        return self.joints.to_rad(self.joints.to_ticks(guarded))
