"""A policy (observation vector -> action) as a :class:`~.protocol.Controller` (D-211, numpy only).

The Gymnasium environment (:mod:`weaver_sandbox.envs`) and a deployed policy share this one class, so a
policy trained or searched in the environment runs unchanged wherever a controller runs: in
:class:`weaver_sandbox.Simulation`, and through ``run_loop`` on the hardware adapter, under the adapter's
joint, velocity and torque-off limits (it only ever returns joint goals).

The **observation vector** (:class:`ObservationEncoder`, :data:`OBS_LAYOUT`) holds only what the robot
senses, flat, float32, 98 values: joint positions (30, rad), joint velocities (30, rad/s, the difference
quotient of the last two position readings: :class:`~weaver_sandbox.core.interface.Observation` carries no
velocity), motor currents (30, A), IMU roll and pitch (2, rad), IMU body rate (3, rad/s) and the commanded
body twist of the last tick (3: forward m/s, lateral m/s, yaw rad/s). Arrays are flattened ``[leg, joint]``.

The **action** is a vector in [-1, 1] read by one of three modes (:data:`ACTION_MODES`):

* ``impedance`` (2): omega0 (rad/s, virtual clock) and damping ratio D of the impedance leg plug-in,
  mapped linearly onto :data:`IMPEDANCE_BOUNDS`; the inner stack then computes the goals. The inner
  stack's leg plug-in must be ``impedance``; its c_virt and time scale stay as configured.
* ``gait_residual`` (30): joint offsets of at most ``residual_max_rad`` added to the inner stack's goals.
* ``joint_targets`` (30): absolute joint goals, mapped linearly onto the joint limits of
  :class:`~weaver_sandbox.core.robot.WeaverParams`; the inner stack is not stepped.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from weaver_sandbox.core.controllers.stack import constant_command
from weaver_sandbox.core.impedance_model import ImpedanceModel
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.paper import IMPEDANCE_DAMPING_RATIO, IMPEDANCE_OMEGA0_RAD_S
from weaver_sandbox.core.robot import N_JOINTS, N_LEGS, WEAVER, WeaverParams

IMPEDANCE, GAIT_RESIDUAL, JOINT_TARGETS = "impedance", "gait_residual", "joint_targets"
ACTION_MODES = (IMPEDANCE, GAIT_RESIDUAL, JOINT_TARGETS)
N_Q = N_LEGS * N_JOINTS
#: Search range of the impedance action: parameter -> (low, high) the action -1 and +1 map to. The
#: declared bounds (omega0 > 0, D >= 0) are open-ended; these are a search box around the paper's
#: 0.89 rad/s and 0.7 (D-212).
IMPEDANCE_BOUNDS: dict[str, tuple[float, float]] = {"omega0_rad_s": (0.3, 3.0), "damping_ratio": (0.2, 2.0)}
#: Largest residual joint offset of the ``gait_residual`` mode by default (rad).
RESIDUAL_MAX_RAD = 0.1
#: Observation vector: (name, size) in order; units in the module docstring.
OBS_LAYOUT: tuple[tuple[str, int], ...] = (("q_rad", N_Q), ("qdot_rad_s", N_Q), ("current_a", N_Q),
                                           ("imu_roll_pitch_rad", 2), ("imu_rate_rad_s", 3), ("command", 3))
OBS_SIZE = sum(n for _, n in OBS_LAYOUT)

#: ``policy(observation_vector) -> action``; may also have ``reset()``.
Policy = Callable[[np.ndarray], Any]


def action_size(mode: str) -> int:
    """Length of the action vector of ``mode`` (ValueError for an unknown mode)."""
    if mode not in ACTION_MODES:
        raise ValueError(f"action mode must be one of {', '.join(ACTION_MODES)}, got {mode!r}")
    return len(IMPEDANCE_BOUNDS) if mode == IMPEDANCE else N_Q


def unit_to_range(a, lo, hi) -> np.ndarray:
    """Map a in [-1, 1] (clipped) linearly onto [lo, hi]."""
    a = np.clip(np.asarray(a, dtype=float), -1.0, 1.0)
    return np.asarray(lo, dtype=float) + 0.5 * (a + 1.0) * (np.asarray(hi, dtype=float) - np.asarray(lo, dtype=float))


def range_to_unit(x, lo, hi) -> np.ndarray:
    """The inverse of :func:`unit_to_range` (not clipped)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return 2.0 * (np.asarray(x, dtype=float) - lo) / (hi - lo) - 1.0


def impedance_action(omega0_rad_s: float = IMPEDANCE_OMEGA0_RAD_S,
                     damping_ratio: float = IMPEDANCE_DAMPING_RATIO) -> np.ndarray:
    """The ``impedance`` action of a setting (default: the paper's 0.89 rad/s, 0.7)."""
    lo, hi = zip(*IMPEDANCE_BOUNDS.values(), strict=True)
    return range_to_unit((omega0_rad_s, damping_ratio), lo, hi)


def impedance_setting(action) -> dict[str, float]:
    """The impedance parameters an ``impedance`` action means: ``{"omega0_rad_s": .., "damping_ratio": ..}``."""
    lo, hi = zip(*IMPEDANCE_BOUNDS.values(), strict=True)
    return dict(zip(IMPEDANCE_BOUNDS, map(float, unit_to_range(action, lo, hi)), strict=True))


class ObservationEncoder:
    """:class:`Observation` + the last commanded twist -> the flat observation vector (:data:`OBS_LAYOUT`).

    Keeps the previous joint reading for the velocity; :meth:`reset` clears it (velocity 0 at a reset).
    Everything is copied: the vector shares no memory with the observation."""

    def __init__(self) -> None:
        self._q_prev: np.ndarray | None = None
        self._t_prev = 0.0

    def reset(self) -> None:
        self._q_prev = None

    def encode(self, obs: Observation, command) -> np.ndarray:
        q = np.asarray(obs.q_rad, dtype=float).reshape(N_Q)
        dt = float(obs.t_s) - self._t_prev
        qdot = np.zeros(N_Q) if self._q_prev is None or dt <= 0 else (q - self._q_prev) / dt
        self._q_prev, self._t_prev = q.copy(), float(obs.t_s)
        parts = (q, qdot, np.asarray(obs.current_a, dtype=float).reshape(N_Q),
                 (obs.imu_roll_rad, obs.imu_pitch_rad), np.asarray(obs.imu_rate_rad_s, dtype=float).reshape(3),
                 np.asarray(command, dtype=float).reshape(3))
        return np.concatenate([np.asarray(p, dtype=float).ravel() for p in parts]).astype(np.float32)


class PolicyController:
    """A policy driving the robot through the Controller protocol (``reset(obs)``, ``step(obs)``).

    ``policy(vector) -> action`` in the given ``mode`` (module docstring); ``inner``: the controller stack
    the ``impedance`` and ``gait_residual`` modes act on (required for them; optional for
    ``joint_targets``, whose command source is then called directly). ``set_command`` is passed on to
    ``inner``; :attr:`last_command` is the twist the stack was given at the latest tick (zeros before)."""

    def __init__(self, policy: Policy, mode: str = GAIT_RESIDUAL, inner: Any = None, *,
                 robot: WeaverParams = WEAVER, residual_max_rad: float = RESIDUAL_MAX_RAD) -> None:
        action_size(mode)
        if mode != JOINT_TARGETS and inner is None:
            raise ValueError(f"action mode {mode!r} acts on a controller stack: pass inner=")
        if mode == IMPEDANCE and not isinstance(getattr(getattr(inner, "leg", None), "model", None), ImpedanceModel):
            raise ValueError("action mode 'impedance' needs a stack whose leg plug-in is 'impedance'")
        self.policy, self.mode, self.inner, self.robot = policy, mode, inner, robot
        self.residual_max_rad = float(residual_max_rad)
        self.encoder = ObservationEncoder()
        self.last_command = np.zeros(3)
        self._source: Callable[[float], Any] | None = None
        self._impedance: tuple[float, float] | None = None  #: the (omega0, D) last applied

    def set_command(self, command) -> None:
        """The command source (a twist or ``t -> twist``), recorded on its way to the inner stack."""
        source = command if callable(command) else constant_command(command)

        def recorded(t_s: float):
            twist = source(t_s)
            self.last_command = np.array(twist, dtype=float).reshape(3)
            return twist

        self._source = recorded
        if self.inner is not None and hasattr(self.inner, "set_command"):
            self.inner.set_command(recorded)

    def reset(self, obs: Observation) -> None:
        self.encoder.reset()
        self.last_command = np.zeros(3)
        if self.inner is not None:
            self.inner.reset(obs)
        policy_reset = getattr(self.policy, "reset", None)  # a stateful policy may restart with the run
        if callable(policy_reset):
            policy_reset()

    def step(self, obs: Observation) -> np.ndarray:
        """One tick: the policy's action on the encoded observation, turned into (6, 5) joint goals (rad)."""
        action = np.asarray(self.policy(self.encoder.encode(obs, self.last_command)), dtype=float)
        if action.size != action_size(self.mode):
            raise ValueError(f"the policy's {self.mode} action has {action.size} values, expected "
                             f"{action_size(self.mode)}")
        return self.goals(action.ravel(), obs)

    def goals(self, action: np.ndarray, obs: Observation) -> np.ndarray:
        """(6, 5) joint goals (rad) of an action in this controller's mode."""
        if self.mode == JOINT_TARGETS:
            if self._source is not None and self.inner is None:
                self._source(float(obs.t_s))
            lo = np.broadcast_to(self.robot.joint_lower_rad, (N_LEGS, N_JOINTS))
            hi = np.broadcast_to(self.robot.joint_upper_rad, (N_LEGS, N_JOINTS))
            return unit_to_range(action.reshape(N_LEGS, N_JOINTS), lo, hi)
        if self.mode == IMPEDANCE:
            self._set_impedance(impedance_setting(action))
            return np.asarray(self.inner.step(obs), dtype=float)
        residual = self.residual_max_rad * np.clip(action, -1.0, 1.0).reshape(N_LEGS, N_JOINTS)
        return np.asarray(self.inner.step(obs), dtype=float) + residual

    def _set_impedance(self, setting: dict[str, float]) -> None:
        key = (setting["omega0_rad_s"], setting["damping_ratio"])
        if key != self._impedance:  # rebuild the model only when the setting changes
            leg = self.inner.leg
            leg.model = ImpedanceModel.from_natural(leg.model.c_n_per_m, *key, leg.model.time_scale)
            self._impedance = key

    def telemetry(self) -> dict[str, Any]:
        """The inner stack's telemetry (none in ``joint_targets`` mode: the stack is not stepped)."""
        if self.inner is None or self.mode == JOINT_TARGETS or not hasattr(self.inner, "telemetry"):
            return {}
        return self.inner.telemetry()

    def telemetry_columns(self) -> tuple[str, ...]:
        fn = getattr(self.inner, "telemetry_columns", None)
        return tuple(fn()) if callable(fn) and self.mode != JOINT_TARGETS else ()
