"""How a run ends: ``completed``, ``goal_reached``, ``fell``, ``stuck``, ``left_terrain`` or ``diverged``.

Pure numpy, judged from ground truth once per control tick, so the same rules apply to every
controller and every terrain (no special cases per scenario).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from weaver_sandbox.core.enums import WordEnum


class Status(WordEnum):
    """How a run ended; ``str()``, format and JSON are the bare value (``"completed"``), so metrics.json,
    CSV tables and reports read the same as plain strings (:class:`~weaver_sandbox.core.enums.WordEnum`)."""

    COMPLETED = "completed"
    GOAL_REACHED = "goal_reached"
    FELL = "fell"
    STUCK = "stuck"
    DIVERGED = "diverged"
    #: The body walked off the side of the terrain's surface (a traversal that failed: it is not on it).
    LEFT_TERRAIN = "left_terrain"


COMPLETED = Status.COMPLETED
GOAL_REACHED = Status.GOAL_REACHED
FELL = Status.FELL
STUCK = Status.STUCK
DIVERGED = Status.DIVERGED
LEFT_TERRAIN = Status.LEFT_TERRAIN
STATUSES: tuple[Status, ...] = tuple(Status)


@dataclass(frozen=True)
class TerminationRules:
    """Thresholds of the end conditions.

    * ``max_tilt_rad``: body roll or pitch beyond this relative to gravity means it fell.
    * ``stuck_time_s`` / ``stuck_distance_m``: less progress than this along the commanded
      direction within the time window means stuck (only while a non-zero command is given).
    * ``goal_distance_m``: progress along the start heading that counts as the goal (None: none).
    * ``max_speed_mps``: a body faster than this is a numerical explosion (diverged).
    * ``body_contact_time_s``: the body resting on the ground this long without a break means it
      fell (a brief scrape over a rock does not).
    """

    max_tilt_rad: float = np.radians(60.0)
    stuck_time_s: float = 8.0
    stuck_distance_m: float = 0.02
    goal_distance_m: float | None = None
    max_speed_mps: float = 20.0
    body_contact_time_s: float = 1.0


class TerminationMonitor:
    """Feeds on one tick of ground truth at a time and says when and why the run ends."""

    def __init__(self, rules: TerminationRules, dt_s: float, start_xy_m, heading_rad: float, moving: bool):
        self.rules = rules
        self.dt_s = dt_s
        self._start = np.asarray(start_xy_m, dtype=float)[:2]
        self._dir = np.array([np.cos(heading_rad), np.sin(heading_rad)])
        self._moving = moving
        n = max(1, int(round(rules.stuck_time_s / dt_s)))
        self._window: deque[float] = deque(maxlen=n + 1)
        self._contact_ticks_limit = max(1, int(round(rules.body_contact_time_s / dt_s)))
        self._contact_ticks = 0

    def progress_m(self, body_pos_m) -> float:
        """Distance travelled along the start heading (m)."""
        return float(np.dot(np.asarray(body_pos_m)[:2] - self._start, self._dir))

    def update(self, body_pos_m, body_rpy_rad, body_vel_mps, body_touches_ground: bool,
               beside_terrain: bool = False) -> Status | None:
        """Status if the run must end at this tick, else None. Order: diverged, fell, left_terrain, goal,
        stuck. ``beside_terrain``: the body is level with the terrain's surface but off its side (the
        backend's terrain extent says so); checked before the goal, so no run counts as traversed
        while off the surface."""
        state = np.concatenate([np.ravel(body_pos_m), np.ravel(body_rpy_rad), np.ravel(body_vel_mps)])
        if not np.all(np.isfinite(state)) or np.linalg.norm(body_vel_mps) > self.rules.max_speed_mps:
            return DIVERGED
        roll, pitch = float(body_rpy_rad[0]), float(body_rpy_rad[1])
        tilt = np.arccos(np.clip(np.cos(roll) * np.cos(pitch), -1.0, 1.0))
        self._contact_ticks = self._contact_ticks + 1 if body_touches_ground else 0
        if tilt > self.rules.max_tilt_rad or self._contact_ticks >= self._contact_ticks_limit:
            return FELL
        if beside_terrain:
            return LEFT_TERRAIN
        progress = self.progress_m(body_pos_m)
        if self.rules.goal_distance_m is not None and progress >= self.rules.goal_distance_m:
            return GOAL_REACHED
        self._window.append(progress)
        if self._moving and len(self._window) == self._window.maxlen:
            if self._window[-1] - self._window[0] < self.rules.stuck_distance_m:
                return STUCK
        return None
