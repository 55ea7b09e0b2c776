"""The built-in operators: ``none`` (pass-through), ``heading`` (hold the start heading) and ``course``
(hold the heading and return to the course centre line), all with the same human-like limits: a
reaction delay, a dead band and a bounded, slew-limited yaw-rate command."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from annotated_types import Ge, Gt

from weaver_sandbox.core.operators.protocol import CourseLine, PlanarPose, wrap_angle
from weaver_sandbox.core.params import Param, check_declared


@dataclass(frozen=True)
class SteeringParams:
    """Operator parameters (assumed human-like values: D-040).

    ``reaction_time_s``: delay between seeing a pose and acting on it; ``heading_gain_1_s``: yaw rate
    per rad of heading error; ``lookahead_m``: distance ahead on the course line the operator aims at;
    ``max_intercept_deg``: largest heading offset used to return to the line; ``deadband_deg`` and
    ``deadband_m``: errors too small to correct; ``max_yaw_rate_deg_s`` and ``max_yaw_accel_deg_s2``:
    the joystick's yaw-rate range and how fast a thumb moves it.
    """

    reaction_time_s: Annotated[float, Ge(0), Param("s", "delay between seeing a pose and acting on it")] = 0.25
    heading_gain_1_s: Annotated[float, Gt(0), Param("1/s", "yaw rate per rad of heading error")] = 0.8
    lookahead_m: Annotated[float, Gt(0), Param("m", "distance ahead on the course line aimed at")] = 0.6
    max_intercept_deg: Annotated[float, Gt(0), Param("deg", "largest heading offset to return to the line")] = 30.0
    deadband_deg: Annotated[float, Ge(0), Param("deg", "heading error too small to correct")] = 2.0
    deadband_m: Annotated[float, Ge(0), Param("m", "lateral error too small to correct")] = 0.03
    max_yaw_rate_deg_s: Annotated[float, Gt(0), Param("deg/s", "the joystick's yaw-rate range")] = 15.0
    max_yaw_accel_deg_s2: Annotated[float, Gt(0), Param("deg/s^2", "how fast a thumb moves the yaw rate")] = 30.0

    def __post_init__(self) -> None:
        check_declared(self)


class PassThrough:
    """No operator: the scripted command goes to the robot unchanged."""

    kind = "operator"
    Params = SteeringParams

    def __init__(self, params: SteeringParams | None = None) -> None:
        self.params = params or SteeringParams()

    def reset(self, course: CourseLine) -> None:
        self.course = course

    def command(self, t_s: float, pose: PlanarPose, scripted: np.ndarray) -> np.ndarray:
        return np.asarray(scripted, dtype=float)


class Steering:
    """The shared human-like part: the reaction delay, dead bands and the bounded, slew-limited yaw rate."""

    def __init__(self, params: SteeringParams) -> None:
        self.params = params
        self._seen: deque[tuple[float, PlanarPose]] = deque()
        self._yaw_rate = 0.0
        self._t_last: float | None = None

    def delayed(self, t_s: float, pose: PlanarPose) -> PlanarPose:
        """The newest pose seen at least ``reaction_time_s`` ago (the first pose until then)."""
        self._seen.append((t_s, pose))
        while len(self._seen) > 1 and self._seen[1][0] <= t_s - self.params.reaction_time_s:
            self._seen.popleft()
        return self._seen[0][1]

    def _wanted(self, target_rad: float, pose: PlanarPose, scripted_rad_s: float) -> float:
        p = self.params
        err = wrap_angle(target_rad - pose.yaw_rad)
        dead = math.radians(p.deadband_deg)
        err = 0.0 if abs(err) <= dead else err - math.copysign(dead, err)
        limit = math.radians(p.max_yaw_rate_deg_s)
        return float(np.clip(scripted_rad_s + p.heading_gain_1_s * err, -limit, limit))

    def command(self, t_s: float, pose: PlanarPose, scripted: np.ndarray, aim) -> np.ndarray:
        """``scripted`` with its yaw rate replaced by the operator's; ``aim(pose)`` is the target heading."""
        out = np.array(scripted, dtype=float)
        seen = self.delayed(t_s, pose)
        moving = abs(out[0]) + abs(out[1]) > 1e-6
        wanted = self._wanted(aim(seen), seen, float(out[2])) if moving else float(out[2])
        dt = 0.0 if self._t_last is None else max(t_s - self._t_last, 0.0)
        self._t_last = t_s
        step = math.radians(self.params.max_yaw_accel_deg_s2) * dt
        self._yaw_rate += float(np.clip(wanted - self._yaw_rate, -step, step))
        out[2] = self._yaw_rate
        return out


def course_intercept_rad(course: CourseLine, pose: PlanarPose, p: SteeringParams) -> float:
    """Heading that returns to the course line: aim ``lookahead_m`` ahead on it, at most
    ``max_intercept_deg`` off the course heading; no correction inside the ``deadband_m`` band."""
    err = course.lateral_error_m(pose)
    err = 0.0 if abs(err) <= p.deadband_m else err - math.copysign(p.deadband_m, err)
    intercept = min(math.atan2(abs(err), p.lookahead_m), math.radians(p.max_intercept_deg))
    return course.heading_rad - math.copysign(intercept, err)


class _SteeringOperator:
    """Common shell of the steering operators: ``aim(seen_pose)`` (the target heading) is theirs."""

    kind = "operator"
    Params = SteeringParams

    def __init__(self, params: SteeringParams | None = None) -> None:
        self.params = params or SteeringParams()
        self.reset(CourseLine(0.0, 0.0, 0.0))

    def reset(self, course: CourseLine) -> None:
        self.course = course
        self._steering = Steering(self.params)

    def aim(self, seen: PlanarPose) -> float:
        raise NotImplementedError

    def command(self, t_s: float, pose: PlanarPose, scripted: np.ndarray) -> np.ndarray:
        return self._steering.command(t_s, pose, scripted, self.aim)


class HeadingOperator(_SteeringOperator):
    """Holds the course heading: yaw-rate correction from the (delayed) observed heading error."""

    def aim(self, seen: PlanarPose) -> float:
        return self.course.heading_rad


class CourseOperator(_SteeringOperator):
    """Holds the heading and steers back to the course centre line (:func:`course_intercept_rad`)."""

    def aim(self, seen: PlanarPose) -> float:
        return course_intercept_rad(self.course, seen, self.params)
