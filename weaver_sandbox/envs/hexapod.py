"""The Gymnasium environment of Weaver: one scenario run per episode, one control tick per step (D-210).

``WeaverEnv(scenario="flat", action="impedance")`` wraps :class:`weaver_sandbox.Simulation`: ``reset(seed)``
builds the run (the scenario with ``duration_s = max_episode_s`` and that seed), ``step(action)`` advances
one control tick (1/38 s). The controller between the action and the robot is
:class:`weaver_sandbox.core.controllers.policy.PolicyController` -- the same one a deployed policy uses --
so what the agent learns is what runs elsewhere.

* **Observation**: ``Box(98,)`` float32, only what the robot senses (layout ``OBS_LAYOUT``: joint
  positions, velocities, currents, IMU roll/pitch and rate, commanded twist); never ground truth.
* **Action**: ``Box(-1, 1)`` float32 in one of three modes (``ACTION_MODES``; units and ranges in
  :mod:`weaver_sandbox.core.controllers.policy`): ``impedance`` (2: omega0, D of the impedance plug-in,
  the scenario's stack walks with them; the leg plug-in is set to ``impedance``), ``gait_residual`` (30:
  offsets of at most ``residual_max_rad`` on the stack's goals), ``joint_targets`` (30: goals within
  the joint limits; the gait does not run).
* **Reward** (:class:`Reward`, weights configurable): ``progress`` x forward progress along the course
  (m) - ``energy`` x electrical energy / (m g) (m: the CoT's numerator, so the episode's sum is
  d (progress - energy CoT) for a run of forward progress d) - ``failure`` once on an early end.
  Computed from ground truth (the simulator's judge), which the observation never contains.
* **Termination** from the session's status: fell, stuck, left terrain, diverged (failures) and goal
  reached end the episode (``terminated``); reaching ``max_episode_s`` (status completed) truncates it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import gymnasium as gym
import numpy as np

from weaver_sandbox.config.overrides import apply_overrides
from weaver_sandbox.config.scenario import Scenario, load_scenario, validate_scenario
from weaver_sandbox.core.controllers.policy import (
    ACTION_MODES,
    IMPEDANCE,
    OBS_LAYOUT,
    OBS_SIZE,
    RESIDUAL_MAX_RAD,
    ObservationEncoder,
    PolicyController,
    action_size,
    impedance_setting,
)
from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.metrics.cot import ELECTRONICS_POWER_W
from weaver_sandbox.core.robot import GRAVITY_M_S2, WEAVER, WeaverParams
from weaver_sandbox.core.termination import COMPLETED, GOAL_REACHED
from weaver_sandbox.studies.runner import build_scenario_controller, course_heading_rad
from weaver_sandbox.studies.session import MAX_SEED, Simulation

#: Episode length when none is given (s of simulated time).
DEFAULT_EPISODE_S = 10.0


@dataclass(frozen=True)
class Reward:
    """Weights of the reward per tick (see the module docstring): ``progress`` per m along the course,
    ``energy`` per m of energy / (m g) (servo power plus ``electronics_power_w`` W, as the CoT counts it),
    ``failure`` subtracted once when the run ends early (fell, stuck, left terrain, diverged)."""

    progress: float = 1.0
    energy: float = 0.05
    failure: float = 1.0
    electronics_power_w: float = ELECTRONICS_POWER_W

    @classmethod
    def of(cls, value: Reward | Mapping[str, float] | None) -> Reward:
        """A Reward from itself, a mapping of its fields, or None (the defaults)."""
        if value is None or isinstance(value, Reward):
            return value or cls()
        names = {f.name for f in fields(cls)}
        bad = sorted(set(value) - names)
        if bad:
            raise InputError(f"unknown reward weight(s) {bad}; allowed: {sorted(names)}", key="reward")
        return cls(**{k: float(v) for k, v in value.items()})


class _HeldAction:
    """The policy of the environment's controller: the action of the present :meth:`WeaverEnv.step`."""

    def __init__(self, size: int) -> None:
        self.action = np.zeros(size)

    def __call__(self, _vector: np.ndarray) -> np.ndarray:
        return self.action


class WeaverEnv(gym.Env):
    """Weaver on a scenario (built-in name, YAML file or a :class:`Scenario`); see the module docstring.

    ``overrides``: scenario ``key=value`` overrides; ``reward``: a :class:`Reward` or a mapping of its
    weights; ``max_episode_s``: the episode's simulated time (None: the scenario's ``duration_s``);
    ``residual_max_rad``: the largest offset of the ``gait_residual`` mode."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, scenario: str | Scenario = "flat", action: str = IMPEDANCE, overrides: Sequence[str] = (),
                 reward: Reward | Mapping[str, float] | None = None, max_episode_s: float | None = DEFAULT_EPISODE_S,
                 residual_max_rad: float = RESIDUAL_MAX_RAD, params: WeaverParams = WEAVER,
                 render_mode: str | None = None) -> None:
        if action not in ACTION_MODES:
            raise InputError(f"action must be one of {', '.join(ACTION_MODES)}, got {action!r}", key="action")
        if render_mode is not None:
            raise InputError("WeaverEnv renders nothing (watch a run with `weaver view`)", key="render_mode")
        self.mode, self.params, self.reward_weights = action, params, Reward.of(reward)
        self.residual_max_rad = float(residual_max_rad)
        self.scenario = _episode_scenario(scenario, action, overrides, max_episode_s)
        self.heading_rad = course_heading_rad(self.scenario)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (action_size(action),), dtype=np.float32)
        self.observation_space = _observation_space()
        self._held = _HeldAction(action_size(action))
        self._encoder = ObservationEncoder()
        self._controller: PolicyController | None = None
        self.sim = Simulation(self.scenario, params=params, controller=self._make_controller)
        self._xy = np.zeros(2)

    def _make_controller(self, scenario: Scenario, dt_s: float, rng: np.random.Generator,
                         params: WeaverParams) -> PolicyController:
        inner = build_scenario_controller(scenario, dt_s, rng, params)
        self._controller = PolicyController(self._held, self.mode, inner, robot=params,
                                            residual_max_rad=self.residual_max_rad)
        return self._controller

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode: the run of the scenario with ``seed`` (None: one drawn from the env's generator)."""
        super().reset(seed=seed)
        run_seed = int(seed) if seed is not None else int(self.np_random.integers(MAX_SEED))
        self._held.action = np.zeros(self.action_space.shape or ())
        obs = self.sim.reset(seed=run_seed)
        self._encoder.reset()
        self._xy = np.asarray(self.sim.truth.body_pos_m[:2], dtype=float).copy()
        return self._encoder.encode(obs, np.zeros(3)), self._info(0.0, 0.0)

    def step(self, action):
        """One control tick with ``action`` (clipped to [-1, 1]); the Gymnasium 5-tuple."""
        self._held.action = np.clip(np.asarray(action, dtype=float).reshape(self.action_space.shape), -1.0, 1.0)
        step = self.sim.step()
        truth = self.sim.truth
        xy = np.asarray(truth.body_pos_m[:2], dtype=float)
        progress = float((xy - self._xy) @ (np.cos(self.heading_rad), np.sin(self.heading_rad)))
        self._xy = xy.copy()
        w = self.reward_weights
        energy_j = (float(truth.servo_power_w) + w.electronics_power_w) * self.sim.dt_s
        terminated = step.status is not None and step.status != COMPLETED
        failed = terminated and step.status != GOAL_REACHED
        reward = (w.progress * progress - w.energy * energy_j / (self.params.mass_kg * GRAVITY_M_S2)
                  - (w.failure if failed else 0.0))
        truncated = step.status == COMPLETED
        command = self._controller.last_command if self._controller is not None else np.zeros(3)
        return (self._encoder.encode(step.observation, command), float(reward), bool(terminated), bool(truncated),
                self._info(progress, energy_j))

    def _info(self, progress_m: float, energy_j: float) -> dict[str, Any]:
        info: dict[str, Any] = {"t_s": float(self.sim.truth.t_s), "progress_m": progress_m, "energy_j": energy_j,
                                "status": "" if self.sim.status is None else str(self.sim.status)}
        if self.mode == IMPEDANCE:
            info["impedance"] = impedance_setting(self._held.action)
        return info

    def close(self) -> None:
        self.sim.close()


def _episode_scenario(scenario: str | Scenario, action: str, overrides: Sequence[str],
                      max_episode_s: float | None) -> Scenario:
    """The scenario an episode runs: ``overrides``, the episode length, and the impedance leg plug-in in
    the ``impedance`` mode."""
    extra = list(overrides)
    if max_episode_s is not None:
        extra.append(f"duration_s={float(max_episode_s)!r}")
    if action == IMPEDANCE:
        extra.append("controller.leg=impedance")
    if not isinstance(scenario, Scenario):
        return load_scenario(scenario, extra)
    data = scenario.model_dump(mode="json")
    apply_overrides(data, extra, shown=scenario.name)
    return validate_scenario(data, scenario.name, import_files=True)


def _observation_space() -> gym.spaces.Box:
    """The observation box: joint positions and IMU angles within +-pi, the rest unbounded."""
    bounded = {"q_rad", "imu_roll_pitch_rad"}
    high = np.concatenate([np.full(n, np.pi if name in bounded else np.inf) for name, n in OBS_LAYOUT])
    assert high.size == OBS_SIZE
    return gym.spaces.Box(-high.astype(np.float32), high.astype(np.float32), dtype=np.float32)
