"""The protocols a controller and its plug-ins implement, and the data they exchange (numpy only).

A :class:`Controller` is what the runner and the hardware adapter drive: ``reset(obs)`` once, then
``step(obs) -> (6, 5) joint goal positions in rad`` every control tick. The built-in controller is a
:class:`~weaver_sandbox.core.controllers.stack.ControlStack` composed of three parts:

* the gait engine (:mod:`weaver_sandbox.core.gait`): foot references in the gait frame;
* a **posture** plug-in (:class:`PostureController`, ``kind = "posture"``): the desired body pose
  relative to the gait frame and the tarsus direction ("none" keeps the body on the gait frame with
  the tarsus along -z1; "inclination" is eqs. 15-19);
* a **leg** plug-in (:class:`LegController`, ``kind = "leg"``): foot references -> joint goals
  ("position" is IK only; "impedance" adds eq. 20/21 first).

A plug-in class declares ``kind`` and ``Params`` (a dataclass whose fields, with their defaults, are
the plug-in's parameters) and is constructed as ``cls(params, robot=..., dt_s=..., rng=...)`` by
:func:`weaver_sandbox.core.controllers.registry.make`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from weaver_sandbox.core.interface import Observation

if TYPE_CHECKING:
    from weaver_sandbox.core.robot import WeaverParams

LEG = "leg"
POSTURE = "posture"
KINDS = (LEG, POSTURE)


@runtime_checkable
class Controller(Protocol):
    """Anything the runner can drive: sees only :class:`~weaver_sandbox.core.interface.Observation`."""

    def reset(self, obs: Observation) -> None:
        """Start (or restart) from the robot's present state."""
        ...

    def step(self, obs: Observation) -> np.ndarray:
        """One control tick: (6, 5) joint goal positions in rad, legs in paper order."""
        ...


@dataclass(frozen=True)
class LegContext:
    """What a leg plug-in gets every tick besides the raw observation (arrays over the six legs).

    * ``t_s``, ``dt_s``: controller time and the tick length used by the gait (s);
    * ``foot_coxa_m`` (6, 3): foot reference [x_r2, y_r2, z_r2] in each Coxa frame (z2 down), with the
      posture applied: the paper's "foot trajectory" before the impedance adaptation;
    * ``foot_vel_coxa_mps`` (6, 3): its velocity (posture held constant);
    * ``tarsus_dir_coxa`` (6, 3): unit vector tarsus joint -> foot the IK should realise;
    * ``stance`` (6,) bool, ``swing_progress`` (6,) 0..1, ``phase`` (6,) 0..1: from the gait;
    * ``feet_body_m`` (6, 3): measured foot tips in the body frame (forward kinematics of obs.q_rad);
    * ``up_body`` (3,): world up in the body frame, from the IMU roll and pitch;
    * ``step_height_m`` (6,): the step height each leg uses now; ``base_step_height_m``: the gait's
      own step height (m).
    """

    t_s: float
    dt_s: float
    foot_coxa_m: np.ndarray
    foot_vel_coxa_mps: np.ndarray
    tarsus_dir_coxa: np.ndarray
    stance: np.ndarray
    swing_progress: np.ndarray
    phase: np.ndarray
    feet_body_m: np.ndarray
    up_body: np.ndarray
    step_height_m: np.ndarray
    base_step_height_m: float


@dataclass(frozen=True)
class LegCommand:
    """Output of a leg plug-in: (6, 5) joint goals in rad and optional per-leg step heights (m) for
    the gait engine (NaN = the gait's default; ``None`` = no request, e.g. the obstacle reflex off)."""

    q_goal_rad: np.ndarray
    step_height_m: np.ndarray | None = None


@dataclass(frozen=True)
class BodyPose:
    """Output of a posture plug-in: the desired body frame D relative to the gait frame G.

    * ``rotation`` (3, 3): R_GD, columns are D's axes in G;
    * ``translation_m`` (3,): D's origin in G (the paper's Delta o_1);
    * ``tarsus_dir_body`` (3,): unit tarsus direction (tarsus joint -> foot) in D; (0, 0, -1) keeps
      the tarsus fixed to the body, world down aligns it with gravity;
    * ``info``: scalar diagnostics for logging (e.g. estimated inclination).
    """

    rotation: np.ndarray
    translation_m: np.ndarray
    tarsus_dir_body: np.ndarray
    info: Mapping[str, float] = field(default_factory=dict)


@runtime_checkable
class LegController(Protocol):
    """Leg plug-in: turns foot references into joint goals (kind ``"leg"``)."""

    kind: ClassVar[str]
    Params: ClassVar[type]

    def reset(self, obs: Observation, ctx: LegContext) -> None: ...

    def step(self, obs: Observation, ctx: LegContext) -> LegCommand: ...


@runtime_checkable
class PostureController(Protocol):
    """Posture plug-in: desired body pose and tarsus direction (kind ``"posture"``).

    ``feet_body_m`` (6, 3) are the measured foot tips in the body frame, ``stance`` (6,) the gait's
    stance flags.
    """

    kind: ClassVar[str]
    Params: ClassVar[type]

    def reset(self, obs: Observation, feet_body_m: np.ndarray, stance: np.ndarray) -> None: ...

    def step(self, obs: Observation, feet_body_m: np.ndarray, stance: np.ndarray, dt_s: float) -> BodyPose: ...


class ControllerClass(Protocol):
    """A controller plug-in class as the registry hands it out (the class object, not an instance):
    ``kind`` (:data:`LEG` or :data:`POSTURE`), ``Params`` (its parameter dataclass) and the constructor
    ``cls(params, robot=..., dt_s=..., rng=...)`` -> a :class:`LegController` or :class:`PostureController`."""

    kind: str
    Params: type
    __name__: str

    def __call__(self, params: Any, *, robot: WeaverParams, dt_s: float,
                 rng: np.random.Generator) -> Any: ...


def telemetry_of(plugin: Any) -> Mapping[str, Any]:
    """A plug-in's ``telemetry()`` mapping if it offers one (optional), else an empty mapping."""
    fn = getattr(plugin, "telemetry", None)
    return fn() if callable(fn) else {}


def telemetry_columns(plugin: Any) -> tuple[str, ...]:
    """The scalar ``telemetry()`` keys a plug-in wants recorded as series columns, one float per tick.

    Declared by the plug-in that makes them (optional): a class attribute
    ``TELEMETRY_COLUMNS: ClassVar[tuple[str, ...]]``, or, for a composite such as the control stack, a
    method ``telemetry_columns()`` asking its parts. None declared: ``()``.
    """
    fn = getattr(plugin, "telemetry_columns", None)
    if callable(fn):
        return tuple(fn())
    return tuple(getattr(plugin, "TELEMETRY_COLUMNS", ()))
