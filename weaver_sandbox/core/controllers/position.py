"""``position`` leg plug-in: the paper's baseline. Foot reference -> IK -> joint goals.

The foot reference [x_r2, y_r2, z_r2] from the gait (and the posture) goes straight into the
inverse kinematics with the tarsus direction the posture asks for: with posture ``none`` that is
-z1, i.e. the tarsus fixed to the body; with ``inclination`` it is world down. No force feedback.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from weaver_sandbox.core.controllers.legik import LegIK, Tibia
from weaver_sandbox.core.controllers.protocol import LEG, LegCommand, LegContext
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.kinematics import TIBIA_UP
from weaver_sandbox.core.params import check_declared
from weaver_sandbox.core.robot import WeaverParams


@dataclass(frozen=True)
class PositionParams:
    """The position plug-in's one parameter: the IK branch."""

    tibia: Tibia = TIBIA_UP

    def __post_init__(self) -> None:
        check_declared(self)


class PositionLegController:
    """Stiff position control: q_goal = IK(foot reference, tarsus direction)."""

    kind = LEG
    Params = PositionParams

    def __init__(self, params: PositionParams, *, robot: WeaverParams, dt_s: float, rng: np.random.Generator):
        self.params = params
        self.ik = LegIK(robot, params.tibia)

    def reset(self, obs: Observation, ctx: LegContext) -> None:
        self.ik.reset(obs.q_rad)

    def step(self, obs: Observation, ctx: LegContext) -> LegCommand:
        q, _ = self.ik.solve(ctx.foot_coxa_m, ctx.tarsus_dir_coxa)
        return LegCommand(q)

    def telemetry(self) -> dict[str, float]:
        return {"ik_fallbacks": float(self.ik.n_fallback)}
