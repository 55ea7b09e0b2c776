"""What an operator is: a command source that sees the robot's planar pose (world frame 0)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class PlanarPose:
    """Body position (m) and yaw (rad, about z0) in the world frame 0, as a person watching sees it."""

    x_m: float
    y_m: float
    yaw_rad: float


@dataclass(frozen=True)
class CourseLine:
    """The course: the line through the start position along the start heading (world frame 0)."""

    x_m: float
    y_m: float
    heading_rad: float

    def lateral_error_m(self, pose: PlanarPose) -> float:
        """Signed distance of ``pose`` from the line, positive to the left of the course direction."""
        dx, dy = pose.x_m - self.x_m, pose.y_m - self.y_m
        return -math.sin(self.heading_rad) * dx + math.cos(self.heading_rad) * dy


def wrap_angle(a_rad: float) -> float:
    """``a_rad`` wrapped to [-pi, pi)."""
    return (a_rad + math.pi) % (2.0 * math.pi) - math.pi


@runtime_checkable
class Operator(Protocol):
    """A command-layer plug-in. ``reset`` once with the course; ``command`` every control tick with
    the time (s), the observed pose and the scripted twist (forward m/s, lateral m/s, yaw rad/s, body
    frame 1); it returns the twist to send. ``kind`` is ``"operator"``; ``Params`` a dataclass."""

    kind: str

    def reset(self, course: CourseLine) -> None: ...

    def command(self, t_s: float, pose: PlanarPose, scripted: np.ndarray) -> np.ndarray: ...


class OperatorClass(Protocol):
    """An operator plug-in class as the registry hands it out (the class object): ``kind``
    (``"operator"``), ``Params`` (its parameter dataclass) and the constructor ``cls(params)`` -> an
    :class:`Operator`."""

    kind: str
    Params: type

    def __call__(self, params: Any) -> Operator: ...
