"""The control stack: gait engine + posture plug-in + leg plug-in, behind the Controller protocol.

Per tick (:meth:`ControlStack.step`)::

    command(t) --> gait engine --> foot refs in gait frame G, stance flags
    measured q --> forward kinematics --> feet in body frame B;  IMU --> world up in B
    posture plug-in (feet, stance, IMU) --> desired body pose D in G, tarsus direction in D
    foot refs moved into D (feet stay put in the world, the body moves) --> Coxa frames (x_r2, y_r2, z_r2)
    leg plug-in (obs, refs) --> (6, 5) joint goals [+ step-height requests fed back to the gait]

The tick length is taken from the observation clock (``obs.t_s`` differences), clipped to
[0, 4 dt_s] so a stalled loop does not teleport the gait. The servo's PID loop (simulation servo model
or the real Dynamixel) tracks the goals; its gains come from the scenario, not from here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from weaver_sandbox.core.controllers import registry
from weaver_sandbox.core.controllers.protocol import (
    LEG,
    POSTURE,
    LegContext,
    LegController,
    PostureController,
    telemetry_columns,
    telemetry_of,
)
from weaver_sandbox.core.estimation import up_in_body
from weaver_sandbox.core.gait import GaitEngine, GaitParams, VelocityCommand
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.kinematics import body_from_coxa, forward_kinematics
from weaver_sandbox.core.params import parse_params
from weaver_sandbox.core.robot import N_JOINTS, N_LEGS, WEAVER, WeaverParams

CommandLike = VelocityCommand | tuple | list | np.ndarray | Mapping | Callable[[float], Any] | None


def _as_twist(value: Any) -> np.ndarray:
    if isinstance(value, VelocityCommand):
        return value.as_array()
    if isinstance(value, Mapping):
        allowed = {"forward_mps", "lateral_mps", "yaw_rate_rad_s"}
        unknown = set(value) - allowed
        if unknown:
            raise ValueError(f"command: unknown key(s) {sorted(unknown)} (allowed: {sorted(allowed)})")
        return VelocityCommand(**{k: float(v) for k, v in value.items()}).as_array()
    a = np.asarray(value, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"command must be (forward m/s, lateral m/s, yaw rad/s), got {value!r}")
    return a


def constant_command(command: CommandLike) -> Callable[[float], np.ndarray]:
    """A command source t -> (3,) twist that always returns ``command`` (zero if None)."""
    twist = np.zeros(3) if command is None else _as_twist(command)
    return lambda t_s: twist


def ramped_command(command: CommandLike, ramp_s: float, duration_s: float | None = None,
                   t0_s: float = 0.0) -> Callable[[float], np.ndarray]:
    """Trapezoid command: 0 -> ``command`` over ``ramp_s`` from t0_s, back to 0 over the last ``ramp_s``
    before ``t0_s + duration_s`` (held if duration_s is None). A smooth start and stop for a scripted run."""
    twist = _as_twist(command)
    if not ramp_s >= 0:
        raise ValueError(f"ramp_s must be >= 0, got {ramp_s}")

    def source(t_s: float) -> np.ndarray:
        t = t_s - t0_s
        up = 1.0 if ramp_s == 0 else min(max(t / ramp_s, 0.0), 1.0)
        if t < 0:
            up = 0.0
        down = 1.0
        if duration_s is not None:
            left = duration_s - t
            down = (1.0 if left > 0 else 0.0) if ramp_s == 0 else min(max(left / ramp_s, 0.0), 1.0)
        return twist * min(up, down)

    return source


def _command_source(command: CommandLike) -> Callable[[float], np.ndarray]:
    if callable(command) and not isinstance(command, VelocityCommand):
        return lambda t_s: _as_twist(command(t_s))
    return constant_command(command)


class ControlStack:
    """A :class:`~weaver_sandbox.core.controllers.protocol.Controller` made of gait + posture + leg plug-ins."""

    def __init__(self, gait: GaitEngine, leg: LegController, posture: PostureController, *,
                 robot: WeaverParams = WEAVER, dt_s: float | None = None, command: CommandLike = None,
                 leg_name: str = "", posture_name: str = ""):
        if getattr(leg, "kind", None) != LEG:
            raise ValueError(f"leg plug-in must have kind {LEG!r}, got {getattr(leg, 'kind', None)!r}")
        if getattr(posture, "kind", None) != POSTURE:
            raise ValueError(f"posture plug-in must have kind {POSTURE!r}, got {getattr(posture, 'kind', None)!r}")
        self.gait, self.leg, self.posture, self.robot = gait, leg, posture, robot
        self.dt_s = 1.0 / robot.servo_bus_rate_hz if dt_s is None else float(dt_s)
        self.name = f"{leg_name or type(leg).__name__}+{posture_name or type(posture).__name__}"
        self._command = _command_source(command)
        h = body_from_coxa(robot)
        self._r_coxa = h[:, :3, :3].copy()  # R_1^2 per leg
        self._t_coxa = h[:, :3, 3].copy()
        self._t_prev: float | None = None
        self._last: dict[str, Any] = {}

    # --- commands ---------------------------------------------------------------------------------

    def set_command(self, command: CommandLike) -> None:
        """Replace the command source (a joystick at run time): a twist or a callable t -> twist."""
        self._command = _command_source(command)

    # --- frames -----------------------------------------------------------------------------------

    def feet_body(self, q_rad: np.ndarray) -> np.ndarray:
        """(6, 3) measured foot tips in the body frame (FK of the present joints)."""
        p2 = forward_kinematics(q_rad, self.robot.leg)
        return np.einsum("lij,lj->li", self._r_coxa, p2) + self._t_coxa

    def body_to_coxa_points(self, p_body: np.ndarray) -> np.ndarray:
        return np.einsum("lji,lj->li", self._r_coxa, p_body - self._t_coxa)

    def body_to_coxa_vectors(self, v_body: np.ndarray) -> np.ndarray:
        v = v_body if getattr(v_body, "shape", None) == (N_LEGS, 3) else np.broadcast_to(v_body, (N_LEGS, 3))
        return np.einsum("lji,lj->li", self._r_coxa, v)

    # --- Controller protocol ----------------------------------------------------------------------

    def reset(self, obs: Observation) -> None:
        self._t_prev = float(obs.t_s)
        self.gait.reset(obs.t_s)
        feet = self.feet_body(obs.q_rad)
        stance = np.ones(N_LEGS, dtype=bool)
        self.posture.reset(obs, feet, stance)
        ctx = self._context(obs, 0.0, self.gait.step(0.0),
                            self.posture.step(obs, feet, stance, 0.0), feet)
        self.leg.reset(obs, ctx)

    def step(self, obs: Observation) -> np.ndarray:
        if self._t_prev is None:
            raise RuntimeError("ControlStack.step called before reset")
        dt = min(max(float(obs.t_s) - self._t_prev, 0.0), 4.0 * self.dt_s)
        self._t_prev = float(obs.t_s)
        self.gait.set_command(self._command(float(obs.t_s)))
        g = self.gait.step(dt)
        feet = self.feet_body(obs.q_rad)
        pose = self.posture.step(obs, feet, g.stance, dt)
        ctx = self._context(obs, dt, g, pose, feet)
        out = self.leg.step(obs, ctx)
        q = np.asarray(out.q_goal_rad, dtype=float)
        if q.shape != (N_LEGS, N_JOINTS) or not np.isfinite(q).all():
            raise ValueError(f"{self.name}: leg plug-in returned goals of shape {q.shape} "
                             f"(need finite ({N_LEGS}, {N_JOINTS}))")
        self.gait.set_step_height_override(out.step_height_m)
        self._last = {"gait": g, "pose": pose, "ctx": ctx, "q_goal_rad": q}
        return q

    def _context(self, obs: Observation, dt: float, g, pose, feet: np.ndarray) -> LegContext:
        r, o = pose.rotation, pose.translation_m
        p_d = (g.foot_body_m - o) @ r  # R_GD^T (p - o), row-wise
        v_d = g.foot_vel_body_mps @ r
        return LegContext(
            t_s=float(obs.t_s), dt_s=dt,
            foot_coxa_m=self.body_to_coxa_points(p_d),
            foot_vel_coxa_mps=self.body_to_coxa_vectors(v_d),
            tarsus_dir_coxa=self.body_to_coxa_vectors(pose.tarsus_dir_body),
            stance=g.stance, swing_progress=g.swing_progress, phase=g.phase,
            feet_body_m=feet, up_body=up_in_body(obs.imu_roll_rad, obs.imu_pitch_rad),
            step_height_m=g.step_height_m, base_step_height_m=self.gait.params.step_height_m,
        )

    def telemetry(self) -> dict[str, Any]:
        """Signals of the last tick for logging: gait phase/stance, posture info, leg plug-in internals."""
        if not self._last:
            return {}
        g = self._last["gait"]
        out: dict[str, Any] = {"phase": g.phase, "stance": g.stance, "command": g.command,
                               "step_height_m": g.step_height_m, "foot_ref_gait_m": g.foot_body_m,
                               "foot_ref_coxa_m": self._last["ctx"].foot_coxa_m}
        out.update(self._last["pose"].info)
        out.update(telemetry_of(self.leg))
        return out

    def telemetry_columns(self) -> tuple[str, ...]:
        """The series columns its posture and leg plug-ins declare (:func:`.protocol.telemetry_columns`)."""
        cols = telemetry_columns(self.posture) + telemetry_columns(self.leg)
        return tuple(dict.fromkeys(cols))


def build_stack(leg: str = "position", leg_params: Mapping[str, Any] | None = None, posture: str = "none",
                posture_params: Mapping[str, Any] | None = None, gait_params: GaitParams | Mapping | None = None,
                command: CommandLike = None, params: WeaverParams = WEAVER, dt_s: float | None = None, *,
                rng: np.random.Generator | None = None, base_dir: str | Path | None = None) -> ControlStack:
    """Compose a stack from plug-in names (registered, entry point, "module:Class" or "file.py:Class").

    The one build path: the plug-ins' parameters are validated by their ``Params`` here (registry.make).
    """
    gp = gait_params if isinstance(gait_params, GaitParams) else parse_params(GaitParams, gait_params, owner="gait")
    dt = 1.0 / params.servo_bus_rate_hz if dt_s is None else float(dt_s)
    leg_pi = registry.make(leg, robot=params, dt_s=dt, rng=rng, base_dir=base_dir, kind=LEG, **(leg_params or {}))
    post_pi = registry.make(posture, robot=params, dt_s=dt, rng=rng, base_dir=base_dir, kind=POSTURE,
                            **(posture_params or {}))
    return ControlStack(GaitEngine(gp, params), leg_pi, post_pi, robot=params, dt_s=dt, command=command,
                        leg_name=leg, posture_name=posture)


def _posture(inclination: Any, inclination_params: Mapping[str, Any] | None) -> tuple[str, Mapping[str, Any] | None]:
    """(posture plug-in name, its parameters) for the inclination switch."""
    if not isinstance(inclination, bool):
        raise ValueError(f"inclination must be true or false, got {inclination!r}")
    if not inclination and inclination_params:
        raise ValueError("inclination_params given but inclination is off")
    return ("inclination", inclination_params) if inclination else ("none", None)


def build_controller(leg_name: str = "position", leg_params: Mapping[str, Any] | None = None,
                     inclination: bool = False, inclination_params: Mapping[str, Any] | None = None,
                     gait_params: GaitParams | Mapping | None = None, command: CommandLike = None,
                     params: WeaverParams = WEAVER, dt_s: float | None = None, *,
                     rng: np.random.Generator | None = None, base_dir: str | Path | None = None) -> ControlStack:
    """Leg plug-in ``leg_name`` with posture "inclination" (``inclination=True``) or "none".

    ``command``: a twist, a mapping, or a callable t -> twist. ``inclination_params`` must be empty
    when inclination is off. A scenario goes through :func:`stack_from_scenario` instead.
    """
    posture, posture_params = _posture(inclination, inclination_params)
    return build_stack(leg_name, leg_params, posture, posture_params, gait_params, command, params, dt_s,
                       rng=rng, base_dir=base_dir)


def _dump(model: Any) -> dict[str, Any]:
    if hasattr(model, "model_dump"):
        return dict(model.model_dump())
    return dict(vars(model))


def stack_from_scenario(scenario: Any, *, params: WeaverParams = WEAVER, dt_s: float | None = None,
                        rng: np.random.Generator | None = None, base_dir: str | Path | None = None) -> ControlStack:
    """The stack a validated scenario names (anything with ``.controller``, ``.gait`` and ``.command``
    like :class:`weaver_sandbox.config.scenario.Scenario`), built once through :func:`build_stack`.

    Its command becomes a :func:`ramped_command` over ``command.ramp_s`` within ``duration_s``; a
    relative plug-in file resolves against ``base_dir`` (default the scenario's ``source_dir``).
    """
    sel, cmd = scenario.controller, scenario.command
    yaw = cmd.yaw_rate_rad_s if hasattr(cmd, "yaw_rate_rad_s") else math.radians(cmd.yaw_rate_deg_s)
    source = ramped_command((cmd.forward_mps, cmd.lateral_mps, yaw), getattr(cmd, "ramp_s", 0.0),
                            getattr(scenario, "duration_s", None))
    gait = {k: v for k, v in _dump(scenario.gait).items() if v is not None}
    base = base_dir if base_dir is not None else getattr(scenario, "source_dir", None)
    posture, posture_params = _posture(bool(sel.inclination), dict(sel.inclination_params or {}))
    return build_stack(sel.leg, dict(sel.leg_params or {}), posture, posture_params, gait, source, params, dt_s,
                       rng=rng, base_dir=base)
