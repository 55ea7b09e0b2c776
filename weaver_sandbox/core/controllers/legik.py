"""Shared by the leg plug-ins: foot targets -> joint goals with a safe fallback (numpy only).

:class:`LegIK` calls the closed-form IK (:func:`weaver_sandbox.core.kinematics.inverse_kinematics_direction`)
for all six legs at once. A target that is unreachable or breaks a joint limit is pulled back along
the straight line toward the nominal stance foot (which is reachable) by bisection, so the leg goes
as far as it can in the wanted direction instead of jumping; if even that fails the leg keeps its
previous goal. Goals are finally clipped to the joint limits.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np

from weaver_sandbox.core.kinematics import TIBIA_DOWN, TIBIA_UP, inverse_kinematics_direction
from weaver_sandbox.core.params import Param
from weaver_sandbox.core.robot import N_LEGS, WeaverParams

TIBIA_CHOICES = (TIBIA_UP, TIBIA_DOWN)
#: The IK branch parameter of every leg plug-in (declared once): "up" (knee above the femur-tarsus
#: line, the standing pose) or "down".
Tibia = Annotated[Literal["up", "down"], Param("-", 'IK branch: "up" (knee above the femur-tarsus line) or "down"')]


class LegIK:
    """Vectorised IK with fallback. ``solve(p2, dir2)`` -> (q (6, 5) rad, ok (6,) bool)."""

    def __init__(self, robot: WeaverParams, tibia: str = TIBIA_UP, bisection_steps: int = 8):
        self.robot = robot
        self.tibia = tibia
        self.steps = int(bisection_steps)
        self.lower = np.asarray(robot.joint_lower_rad, dtype=float)
        self.upper = np.asarray(robot.joint_upper_rad, dtype=float)
        self.anchor = np.broadcast_to(np.asarray(robot.nominal_foot_coxa_m, dtype=float), (N_LEGS, 3)).copy()
        self.last_q = np.zeros((N_LEGS, 5))
        self.n_fallback = 0  #: ticks x legs that needed the fallback (diagnostics)

    def reset(self, q_rad: np.ndarray) -> None:
        self.last_q = np.clip(np.asarray(q_rad, dtype=float), self.lower, self.upper).copy()
        self.n_fallback = 0

    def _ik(self, p2, dir2):
        return inverse_kinematics_direction(p2, dir2, self.tibia, self.robot)

    def solve(self, p2: np.ndarray, dir2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        res = self._ik(p2, dir2)
        q = res.q_rad.copy()
        ok = res.ok.copy()
        if not ok.all():
            bad = ~ok
            self.n_fallback += int(bad.sum())
            target, d, anchor = p2[bad], dir2[bad], self.anchor[bad]
            lo = np.zeros(target.shape[0])  # fraction known to be good (anchor)
            hi = np.ones(target.shape[0])
            q_good = np.full((target.shape[0], 5), np.nan)
            r0 = self._ik(anchor, d)
            q_good[r0.ok] = r0.q_rad[r0.ok]
            for _ in range(self.steps):
                mid = 0.5 * (lo + hi)
                r = self._ik(anchor + mid[:, None] * (target - anchor), d)
                lo = np.where(r.ok, mid, lo)
                hi = np.where(r.ok, hi, mid)
                q_good[r.ok] = r.q_rad[r.ok]
            keep = np.isnan(q_good[:, 0])
            q_good[keep] = self.last_q[bad][keep]
            q[bad] = q_good
        q = q.clip(self.lower, self.upper)  # np.clip without its dispatch wrapper (same ufunc, zeros too)
        self.last_q = q
        return q, ok
