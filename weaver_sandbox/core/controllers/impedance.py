"""``impedance`` leg plug-in: eqs. (20)-(21), a virtual mass-damper-spring per leg along z2.

Per leg, F = foot force along z2 of the Coxa frame from the joint torques (eq. 3, N; a loaded foot
has F_z2 > 0, z2 points down), S = the pre-stress the gravity compensation cancels (N,
``gravity_compensation``: ``constant_prestress`` = weight / 6 along z2, the paper's reading;
``static_share`` = each stance leg's exact static share; ``none``)::

    m dz'' + b dz' + c dz = F_z2 - S              (eq. 20, stance legs; input 0 in swing)
    z_d2 = z_r2 - dz,  x_d2 = x_r2,  y_d2 = y_r2   (eq. 21, dz in m, clamped)

integrated with one RK4 step per control tick on the virtual clock of
:class:`weaver_sandbox.core.impedance_model.ImpedanceModel` (``time_scale`` virtual s per real s).
Parameters: ``c_virt_n_per_m`` with either (``omega0_rad_s``, ``damping_ratio``, on the virtual
clock; default the paper's) or (``m_virt_kg``, ``b_virt_n_s_per_m``); given m and b, omega0 and D
show the values they imply. A swing leg whose tangential
force exceeds ``obstacle_force_threshold_n`` once its foot has left the ground asks the gait for
``obstacle_extra_height_m`` more step height. Why each choice: docs/design/impedance.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Final, Literal

import numpy as np
from annotated_types import Ge, Gt, Interval

from weaver_sandbox.core.controllers.legik import LegIK, Tibia
from weaver_sandbox.core.controllers.protocol import LEG, LegCommand, LegContext
from weaver_sandbox.core.estimation import LowPass, foot_forces_coxa, static_load_shares
from weaver_sandbox.core.impedance_model import DEFAULT_TIME_SCALE, ImpedanceModel, clamped_rk4_step
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.kinematics import TIBIA_UP
from weaver_sandbox.core.paper import IMPEDANCE_DAMPING_RATIO, IMPEDANCE_OMEGA0_RAD_S, IMPEDANCE_STIFFNESS_N_PER_M
from weaver_sandbox.core.params import Param, check_declared
from weaver_sandbox.core.robot import N_LEGS, WeaverParams

#: Named gravity compensations (why the default: D-020).
CONSTANT_PRESTRESS: Final = "constant_prestress"
STATIC_SHARE: Final = "static_share"
NO_COMPENSATION: Final = "none"
GRAVITY_COMPENSATIONS = (CONSTANT_PRESTRESS, STATIC_SHARE, NO_COMPENSATION)
GravityCompensation = Literal["constant_prestress", "static_share", "none"]
#: Relative tolerance within which given omega0/D count as the ones m and b imply.
_MB_RTOL = 1e-9


@dataclass(frozen=True)
class ImpedanceParams:
    """Impedance plug-in parameters (SI units; omega0 and m, b on the virtual clock), see the module docstring."""

    c_virt_n_per_m: Annotated[float, Gt(0), Param("N/m", "virtual stiffness c along z2")] = \
        IMPEDANCE_STIFFNESS_N_PER_M
    omega0_rad_s: Annotated[float, Gt(0), Param("rad/s", "natural frequency on the virtual clock")] = \
        IMPEDANCE_OMEGA0_RAD_S
    damping_ratio: Annotated[float, Ge(0), Param("-", "damping ratio D")] = IMPEDANCE_DAMPING_RATIO
    m_virt_kg: Annotated[float | None, Gt(0), Param("kg", "virtual mass m (with b, instead of omega0, D)")] = None
    b_virt_n_s_per_m: Annotated[float | None, Ge(0),
                                Param("N s/m", "virtual damping b (with m, instead of omega0, D)")] = None
    time_scale: Annotated[float, Gt(0), Param("-", "virtual s per real s")] = DEFAULT_TIME_SCALE
    gravity_compensation: Annotated[GravityCompensation, Param("-", "pre-stress S cancelled")] = CONSTANT_PRESTRESS
    load_transfer_tau_s: Annotated[float, Ge(0), Param("s", "time constant of the static-share pre-stress")] = 0.05
    force_filter_tau_s: Annotated[float, Ge(0), Param("s", "low-pass of the foot force (0: none)")] = 0.0
    force_damping_m: Annotated[float, Ge(0), Param("m", "force-rate damping length")] = 0.0
    max_retraction_m: Annotated[float, Ge(0), Param("m", "largest dz upward (clamp)")] = 0.06
    max_extension_m: Annotated[float, Ge(0), Param("m", "largest dz downward (clamp)")] = 0.04
    obstacle_force_threshold_n: Annotated[float, Ge(0), Param("N", "swing tangential force that means obstacle")] = 10.0
    obstacle_extra_height_m: Annotated[float, Ge(0), Param("m", "extra step height asked on an obstacle")] = 0.02
    obstacle_detect_max_progress: Annotated[float, Interval(ge=0, le=1),
                                            Param("-", "swing progress after which no obstacle is detected")] = 0.8
    obstacle_liftoff_fraction: Annotated[float, Interval(ge=0, le=1),
                                         Param("-", "swing progress before which a foot counts as grounded")] = 0.25
    leg_weight_compensation: Annotated[bool, Param("-", "subtract the leg's own weight from the force estimate")] = True
    tibia: Tibia = TIBIA_UP

    def __post_init__(self) -> None:
        check_declared(self)
        self._resolve_mass_damping()

    def _resolve_mass_damping(self) -> None:
        """Check that m and b come together and instead of omega0 and D; then show the omega0 and D they imply.

        Given m and b, omega0 and D must be left at their defaults (the paper's) or equal what m and b
        imply (as in a Params rebuilt from its own fields)."""
        m, b = self.m_virt_kg, self.b_virt_n_s_per_m
        if m is None and b is None:
            return
        if m is None or b is None:
            raise ValueError("give both m_virt_kg and b_virt_n_s_per_m (or neither)")
        implied = ImpedanceModel.from_mbc(m, b, self.c_virt_n_per_m)
        pairs = ((self.omega0_rad_s, IMPEDANCE_OMEGA0_RAD_S, implied.omega0_virtual_rad_s),
                 (self.damping_ratio, IMPEDANCE_DAMPING_RATIO, implied.damping_ratio))
        if not all(given == default or math.isclose(given, value, rel_tol=_MB_RTOL, abs_tol=1e-12)
                   for given, default, value in pairs):
            raise ValueError("give either (m_virt_kg, b_virt_n_s_per_m) or (omega0_rad_s, damping_ratio), not both")
        object.__setattr__(self, "omega0_rad_s", implied.omega0_virtual_rad_s)
        object.__setattr__(self, "damping_ratio", implied.damping_ratio)

    def model(self) -> ImpedanceModel:
        """The impedance these parameters describe."""
        if self.m_virt_kg is not None and self.b_virt_n_s_per_m is not None:  # both or neither (__post_init__)
            return ImpedanceModel.from_mbc(self.m_virt_kg, self.b_virt_n_s_per_m, self.c_virt_n_per_m, self.time_scale)
        return ImpedanceModel.from_natural(self.c_virt_n_per_m, self.omega0_rad_s, self.damping_ratio, self.time_scale)


class ImpedanceLegController:
    """Eq. (20)/(21) on every leg, then the same IK as the position plug-in."""

    kind = LEG
    Params = ImpedanceParams

    def __init__(self, params: ImpedanceParams, *, robot: WeaverParams, dt_s: float, rng: np.random.Generator):
        self.params = params
        self.robot = robot
        self.ik = LegIK(robot, params.tibia)
        self.model = params.model()
        self.force_filter = LowPass(params.force_filter_tau_s)
        self.static_filter = LowPass(params.load_transfer_tau_s)
        self.dz = np.zeros(N_LEGS)
        self.dz_rate = np.zeros(N_LEGS)
        self.reflex = np.zeros(N_LEGS, dtype=bool)
        self.armed = np.zeros(N_LEGS, dtype=bool)  # swing foot has left the ground: the reflex may fire
        self.liftoff_ref_n = np.zeros(N_LEGS)  # static F_z2 share of each leg at its last stance tick
        self.n_reflex = 0
        self._force = np.zeros((N_LEGS, 3))
        self._static = np.zeros(N_LEGS)
        self._input = np.zeros(N_LEGS)

    def reset(self, obs: Observation, ctx: LegContext) -> None:
        self.ik.reset(obs.q_rad)
        self.dz[:] = 0.0
        self.dz_rate[:] = 0.0
        self.reflex[:] = False
        self.armed[:] = False
        self.liftoff_ref_n[:] = 0.0
        self.n_reflex = 0
        self.force_filter.reset()
        self.static_filter.reset()

    def static_share_z2(self, ctx: LegContext) -> np.ndarray:
        """(6,) static F_z2 each stance leg carries (N): its share of the weight, along z2."""
        share = static_load_shares(ctx.feet_body_m, ctx.stance, ctx.up_body, self.robot.weight_n)
        return share * ctx.up_body[2]  # component of (-share * up) along z2 = -z1

    def expected_static_force(self, ctx: LegContext, share: np.ndarray | None = None) -> np.ndarray:
        """(6,) pre-stress F_z2 (N) the chosen gravity compensation cancels on each leg
        (``share``: :meth:`static_share_z2` of this tick, if already computed).

        ``constant_prestress``: the weight / 6 along z2 on every leg, whatever the gait phase and the
        foot positions (the paper: "Weaver's mass causes pre-stressing of the virtual dynamic elements
        in (20)"); ``static_share``: each stance leg's exact static share; ``none``: 0.
        """
        comp = self.params.gravity_compensation
        if comp == NO_COMPENSATION:
            return np.zeros(N_LEGS)
        if comp == CONSTANT_PRESTRESS:
            return np.full(N_LEGS, self.robot.weight_n / N_LEGS * ctx.up_body[2])
        return self.static_share_z2(ctx) if share is None else share

    def step(self, obs: Observation, ctx: LegContext) -> LegCommand:
        p = self.params
        dt = ctx.dt_s
        up = ctx.up_body if p.leg_weight_compensation else None
        raw = foot_forces_coxa(obs.q_rad, obs.torque_nm, self.robot, p.force_damping_m, up_body=up)
        force = self.force_filter.update(raw, dt)
        share = self.static_share_z2(ctx)  # also the lift-off reference of the obstacle reflex
        static = self.static_filter.update(self.expected_static_force(ctx, share), dt)
        u = np.where(ctx.stance, force[:, 2] - static, 0.0)
        if dt > 0:
            self.dz, self.dz_rate = clamped_rk4_step(self.model, self.dz, self.dz_rate, u, dt,
                                                     -p.max_extension_m, p.max_retraction_m)
        target = ctx.foot_coxa_m.copy()
        target[:, 2] -= self.dz  # eq. (21)
        q, _ = self.ik.solve(target, ctx.tarsus_dir_coxa)
        # obstacle reflex, armed once the swinging foot has shed its stance load (left the ground)
        swing = ~ctx.stance
        self.liftoff_ref_n = np.where(ctx.stance, share, self.liftoff_ref_n)
        self.reflex &= swing
        self.armed &= swing
        self.armed |= swing & (force[:, 2] < p.obstacle_liftoff_fraction * np.maximum(self.liftoff_ref_n, 0.0))
        f_t = np.hypot(force[:, 0], force[:, 1])
        hit = (self.armed & (ctx.swing_progress <= p.obstacle_detect_max_progress)
               & (f_t > p.obstacle_force_threshold_n))
        self.n_reflex += int((hit & ~self.reflex).sum())
        self.reflex |= hit
        heights = np.where(self.reflex, ctx.base_step_height_m + p.obstacle_extra_height_m, np.nan)
        self._force, self._static, self._input = force.copy(), static.copy(), u
        return LegCommand(q, heights)

    def telemetry(self) -> dict[str, np.ndarray]:
        return {"dz_m": self.dz.copy(), "foot_force_coxa_n": self._force, "static_force_n": self._static,
                "impedance_input_n": self._input, "reflex": self.reflex.copy(), "reflex_armed": self.armed.copy(),
                "ik_fallbacks": float(self.ik.n_fallback), "reflex_events": float(self.n_reflex)}
