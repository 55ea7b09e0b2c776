"""The lumped model of the bench: the body on six servo-compliant legs running the impedance controller.

Per leg the servo position loops' spring and back-EMF damping (mapped to the foot through the leg
Jacobian, foot held) in series with the commanded retraction; rotor inertia moves with the body; the
servo model's own gearbox friction (load-dependent budget, sticking presliding state) acts on the
motion but not on the currents. SI units, z along
the body's vertical; the attribution of the simulator's differences: D-082 (docs/design/impedance.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from weaver_sandbox.core.controllers.impedance import ImpedanceParams
from weaver_sandbox.core.estimation import LowPass
from weaver_sandbox.core.impedance_model import clamped_rk4_step
from weaver_sandbox.core.kinematics import jacobian
from weaver_sandbox.core.robot import N_LEGS, WEAVER, WeaverParams
from weaver_sandbox.sim.servo_friction import FrictionBudget, PreslidingFriction
from weaver_sandbox.studies.bridge.bench import BenchRecord, GearboxState

#: Lumped-model variants: (friction, armature) switched on or off, to attribute the differences.
MODEL_VARIANTS = {"full": (True, True), "no_friction": (False, True), "no_armature": (True, False),
                  "massless_frictionless": (False, False)}


def leg_z_motion(q_rad: np.ndarray, joint_stiffness: np.ndarray, params: WeaverParams = WEAVER) -> np.ndarray:
    """(6, 5) joint motion per metre of foot motion along z2 (rad/m) with the foot held on the ground.

    The leg has two joints more than the foot has coordinates; the servo springs decide the internal
    motion: the least-stiffness-energy solution dq = K^-1 J^T (J K^-1 J^T)^-1 e_z, whose stiffness
    sum_j K_j g_j^2 is the leg's z stiffness [(J K^-1 J^T)^-1]_zz.
    """
    j = jacobian(q_rad, params.leg)[..., :3, :]
    inv_k = 1.0 / joint_stiffness
    compliance = np.einsum("lij,lj,lkj->lik", j, inv_k, j)
    return np.einsum("lj,lkj,lk->lj", inv_k, j, np.linalg.inv(compliance)[:, :, 2])


@dataclass(frozen=True)
class LumpedModel:
    """The body on six servo-compliant legs with the impedance controller (see the module docstring).

    Per leg, with g = :func:`leg_z_motion` (rad/m) and the body drop y shared by all legs (flat ground,
    symmetric stance, feet held), joint j moves by -g_j y (the foot rises toward the body, against z2) and
    the leg supports the body with sum_j g_j tau_j (virtual work; tau_j the joint's output torque). The
    motor torque is the pre-step one plus K_j g_j (y - d) + c_emf,j g_j y' (position loop and back-EMF,
    d: commanded retraction); the foot force the currents report rises by sum_j g_j (tau_m - tau_m0)
    k_C / k_t (eq. 3 reads k_C I, the motor makes k_t I).
    The gearbox friction is the servo model's own (:class:`~weaver_sandbox.sim.servo_friction.FrictionBudget`
    and :class:`~weaver_sandbox.sim.servo_friction.PreslidingFriction` with the bank's parameters), started
    in the bank's state at the load tick; it acts on the body but not on the currents. The rotor inertia
    reflected to the foot, m_a = sum J_a g^2, moves with the body: (M + sum m_a) y'' = F - sum support
    increments. Integrated semi-implicitly at the physics step; the controller part is
    :mod:`weaver_sandbox.core.controllers.impedance`'s own code (force low-pass, RK4 per tick, clamps).
    ``friction`` / ``armature`` switch those parts off to attribute the differences.
    """

    mass_kg: float  #: robot + payload
    leg_motion_rad_m: np.ndarray  #: (6, 5)
    joints: dict  #: (6, 5) per joint: stiffness, emf_damping, viscous, armature, kt (bench._servo_joints)
    gearbox: GearboxState
    estimate_per_motor: np.ndarray  #: (6, 5) k_C / k_t: the estimate's reading of a motor torque
    params: ImpedanceParams
    dt_s: float
    substeps: int
    friction: bool = True
    armature: bool = True

    def _per_leg(self, name: str) -> np.ndarray:
        return (self.joints[name] * self.leg_motion_rad_m**2).sum(axis=1)

    @property
    def leg_stiffness_n_m(self) -> np.ndarray:
        return self._per_leg("stiffness")

    @property
    def leg_damping_n_s_m(self) -> np.ndarray:
        return self._per_leg("emf_damping")

    @property
    def leg_armature_kg(self) -> np.ndarray:
        return self._per_leg("armature")

    def _budget(self) -> FrictionBudget:
        return FrictionBudget(self.gearbox.friction)

    @property
    def leg_friction_band_n(self) -> np.ndarray:
        """Friction the gearboxes can hold at the foot at the load tick, sum |g| budget (N) per leg: a load
        change below it (less the friction already engaged) does not reach the currents."""
        gb = self.gearbox
        budget = self._budget().budget_nm(gb.motor_torque_nm, -gb.output_torque_nm, np.zeros(gb.motor_torque_nm.shape))
        return (budget.reshape(N_LEGS, -1) * np.abs(self.leg_motion_rad_m)).sum(axis=1)

    @property
    def leg_friction_engaged_n(self) -> np.ndarray:
        """Friction force at the foot at the load tick, supporting the body if > 0 (N) per leg."""
        gb = self.gearbox
        tau_f = (gb.output_torque_nm - gb.motor_torque_nm).reshape(N_LEGS, -1)
        return (self.leg_motion_rad_m * tau_f).sum(axis=1)

    @property
    def moving_mass_kg(self) -> float:
        return self.mass_kg + (float(self.leg_armature_kg.sum()) if self.armature else 0.0)

    def _joint_torques(self, budget: FrictionBudget, presliding: PreslidingFriction, y: float, v: float,
                       d: np.ndarray, tau_prev: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(motor torque, output torque) per joint (30,) for body drop y, speed v and retraction d."""
        g = self.leg_motion_rad_m
        tau_m = self.gearbox.motor_torque_nm + (self.joints["stiffness"] * g * (y - d[:, None])
                                                + self.joints["emf_damping"] * g * v).ravel()
        if not self.friction:
            return tau_m, tau_m
        qd = (-g * v).ravel()
        tau_f = presliding.torque_nm(qd, budget.budget_nm(tau_m, -tau_prev, qd), h) - budget.viscous * qd
        return tau_m, tau_m + tau_f

    def simulate(self, force_n: float, n_ticks: int) -> dict[str, np.ndarray]:
        """Load step at tick 0: ``commanded`` (mean dz, for t_k + dt), ``body`` (drop at t_k), ``force`` (mean
        estimated force increment at t_k), all (n_ticks,)."""
        g, gb = self.leg_motion_rad_m, self.gearbox
        m, h, p = self.moving_mass_kg, self.dt_s / self.substeps, self.params
        budget = self._budget()
        presliding = PreslidingFriction(self.joints["armature"].ravel())
        presliding.z_rad[:] = gb.presliding_rad
        tau_prev = gb.output_torque_nm.copy()
        tau_m = gb.motor_torque_nm
        # the weight is carried at the load tick: by motor and friction, or by the motors alone without friction
        tau_ref = gb.output_torque_nm if self.friction else gb.motor_torque_nm
        imp = p.model()
        lp = LowPass(p.force_filter_tau_s, initial=np.zeros(N_LEGS))
        z, zd, d = np.zeros(N_LEGS), np.zeros(N_LEGS), np.zeros(N_LEGS)
        y = v = 0.0
        out = {name: np.zeros(n_ticks) for name in ("commanded", "body", "force")}
        for i in range(n_ticks):
            est = ((g * self.estimate_per_motor) * (tau_m - gb.motor_torque_nm).reshape(N_LEGS, -1)).sum(axis=1)
            out["body"][i], out["force"][i] = y, est.mean()
            z, zd = clamped_rk4_step(imp, z, zd, lp.update(est, self.dt_s), self.dt_s, -p.max_extension_m,
                                     p.max_retraction_m)
            d = z.copy()
            out["commanded"][i] = d.mean()
            for _ in range(self.substeps):
                tau_m, tau_prev = self._joint_torques(budget, presliding, y, v, d, tau_prev, h)
                support = float((g.ravel() * (tau_prev - tau_ref)).sum())
                v += (force_n - support) / m * h
                y += v * h
        return out


def lumped_model_of(rec: BenchRecord, params: ImpedanceParams, wp: WeaverParams = WEAVER, **switches) -> LumpedModel:
    """The lumped model of a bench run: legs at the measured pre-step posture; the whole robot + payload
    moves (ASSUMPTION: the distal links move little, so this slightly overstates the mass)."""
    return LumpedModel(
        mass_kg=rec.robot_mass_kg + rec.payload_kg,
        leg_motion_rad_m=leg_z_motion(rec.q_pre_rad, rec.joints["stiffness"], wp),
        joints=rec.joints, gearbox=rec.gearbox,
        estimate_per_motor=np.tile(wp.k_c_nm_per_a, (N_LEGS, 1)) / rec.joints["kt"], params=params,
        dt_s=rec.dt_s, substeps=rec.substeps, **switches,
    )
