"""Weaver's mass model: where every servo and every leg link's structure sits, numpy only.

One source of the numbers for the URDF (:mod:`weaver_sandbox.sim.urdf_gen` writes these inertials) and
for the proprioceptive estimates (:mod:`weaver_sandbox.core.estimation` subtracts the torques the legs' own
weight causes before eq. 3). Frames: the URDF link frames L_1..L_5 of one leg and its foot frame F_e,
given in the leg's Coxa frame 2 by :func:`link_frames_in_coxa` (L_i = F_i Rot_z(q_i + theta_offset_i),
F_i the DH frames of :func:`weaver_sandbox.core.kinematics.joint_frames`).

Masses (sum = ``params.mass_kg`` = 7.03 kg, table III)
------------------------------------------------------
Each servo (18 MX-64 at 0.135 kg, 12 MX-106 at 0.153 kg) is a solid box centred on its joint axis,
fixed to the *proximal* link (its housing; the horn drives the distal link): the six coxa servos in
the body, the coxa_t servo on the coxa link, and so on. Each leg link also has its own structure
(brackets, tubes; :class:`MassModel`, an ASSUMPTION since the paper gives only the total) modelled as
a solid rod from its joint to the next, the foot a rubber sphere. Whatever remains of 7.03 kg
(2 x 4 Ah 4S LiPo, Intel NUC, frame plates, IMU, wiring) is a solid box in the body. One leg outside
the body weighs :func:`leg_mass_kg` = 0.771 kg (7.6 N), 75 % of it in the four servos it carries.

Leg weight as joint torques
---------------------------
:func:`leg_point_masses` reduces each leg link (with the servo it carries, and the foot) to its mass
and centre of mass in its link frame, the same numbers as the URDF's ``<inertial>`` (the armature
disks are massless). :func:`leg_holding_torques` gives the joint torques a leg's servos must apply to
hold the leg's own weight still in a given gravity direction, foot free: ``-sum_j J_cj^T m_j g``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from weaver_sandbox.core.kinematics import homogeneous, joint_frames
from weaver_sandbox.core.robot import GRAVITY_M_S2, N_JOINTS, SERVOS, WEAVER, WeaverParams

#: Servo housing dimensions in m: (across, along the horn axis, long side). ROBOTIS e-manual.
SERVO_BOX_M: dict[str, tuple[float, float, float]] = {
    "MX-64": (0.0402, 0.0410, 0.0611),
    "MX-106": (0.0402, 0.0460, 0.0651),
}


@dataclass(frozen=True)
class MassModel:
    """ASSUMPTION: how the 7.03 kg not in servos are distributed (the paper gives only the total).

    ``link_structure_kg`` and ``link_radius_m`` are per leg link (coxa .. tarsus): brackets and tubes
    modelled as solid rods from one joint to the next; ``link_radius_m`` is also the collision capsule
    radius. The body remainder is a solid box ``body_box_m`` centred on the body frame.
    """

    link_structure_kg: tuple[float, ...] = (0.030, 0.030, 0.050, 0.040, 0.030)
    link_radius_m: tuple[float, ...] = (0.022, 0.022, 0.015, 0.015, 0.008)
    foot_kg: float = 0.015
    foot_radius_m: float = 0.02
    #: Body box (length x1, width y1, thickness z1): L_B by the mean of W_A and W_B.
    body_box_m: tuple[float, float, float] = (0.35, 0.23, 0.08)
    foot_lateral_friction: float = 0.95
    foot_rolling_friction_m: float = 5e-4
    foot_spinning_friction_m: float = 2e-3
    link_lateral_friction: float = 0.5


MASS_MODEL = MassModel()


# --- rigid-body inertia parts -------------------------------------------------------------------


@dataclass(frozen=True)
class Inertial:
    """Mass, centre of mass and inertia tensor about the centre of mass, all in one link frame."""

    mass_kg: float
    com_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia_kg_m2: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))


def combine(parts: list[Inertial]) -> Inertial:
    """One rigid body from parts (parallel-axis theorem); massless parts add pure rotational inertia."""
    mass = sum(p.mass_kg for p in parts)
    com = sum((p.mass_kg * p.com_m for p in parts), start=np.zeros(3)) / mass
    inertia = np.zeros((3, 3))
    for p in parts:
        r = p.com_m - com
        inertia += p.inertia_kg_m2 + p.mass_kg * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    return Inertial(mass, com, inertia)


def solid_box(mass_kg: float, center_m, rotation, size_m) -> Inertial:
    """A solid box of edge lengths ``size_m`` along the columns of ``rotation``."""
    a, b, c = np.asarray(size_m, dtype=float) ** 2
    local = mass_kg / 12.0 * np.diag([b + c, a + c, a + b])
    r = np.asarray(rotation, dtype=float)
    return Inertial(mass_kg, np.asarray(center_m, dtype=float), r @ local @ r.T)


def solid_rod(mass_kg: float, p0_m, p1_m, radius_m: float) -> Inertial:
    """A solid cylinder from point ``p0_m`` to ``p1_m``."""
    p0, p1 = np.asarray(p0_m, dtype=float), np.asarray(p1_m, dtype=float)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    u = axis / length
    i_axial = 0.5 * mass_kg * radius_m**2
    i_perp = mass_kg * (3.0 * radius_m**2 + length**2) / 12.0
    inertia = i_perp * np.eye(3) + (i_axial - i_perp) * np.outer(u, u)
    return Inertial(mass_kg, 0.5 * (p0 + p1), inertia)


def solid_sphere(mass_kg: float, center_m, radius_m: float) -> Inertial:
    return Inertial(mass_kg, np.asarray(center_m, dtype=float), 0.4 * mass_kg * radius_m**2 * np.eye(3))


def armature_disk(armature_kg_m2: float) -> Inertial:
    """The reflected rotor inertia J as a massless thin disk about the link's z (joint) axis."""
    j = armature_kg_m2
    return Inertial(0.0, np.zeros(3), np.diag([0.5 * j, 0.5 * j, j]))


def is_physical(inertia_kg_m2, rtol: float = 1e-12) -> bool:
    """Symmetric, positive definite and satisfying the triangle inequality of principal moments."""
    i = np.asarray(inertia_kg_m2, dtype=float)
    if not np.allclose(i, i.T, rtol=0.0, atol=rtol * np.trace(i)):
        return False
    m = np.linalg.eigvalsh(i)
    return bool(m[0] > 0.0 and all(m[k] <= m[(k + 1) % 3] + m[(k + 2) % 3] * (1 + rtol) for k in range(3)))


# --- frames -------------------------------------------------------------------------------------


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def next_joint_in_link(params: WeaverParams, j: int) -> np.ndarray:
    """4x4 pose of joint j+1's frame (for j = 4: the foot tip F_e) in link j's URDF frame L_j."""
    dh = params.leg.dh_table()
    _, d, alpha, a = dh[j]
    offset = dh[j + 1, 0] if j + 1 < N_JOINTS else 0.0
    return homogeneous(rot_x(alpha) @ rot_z(offset), [a, 0.0, d])


def link_frames_in_coxa(q_rad, params: WeaverParams = WEAVER) -> np.ndarray:
    """URDF frames L_1..L_5 and the foot frame of one leg in its Coxa frame, (..., 6, 4, 4)."""
    q = np.asarray(q_rad, dtype=float)
    frames = joint_frames(q, params.leg).copy()
    theta = q + params.leg.dh_table()[:, 0]
    c, s = np.cos(theta), np.sin(theta)
    turn = np.zeros(q.shape + (4, 4))
    turn[..., 0, 0], turn[..., 0, 1], turn[..., 1, 0], turn[..., 1, 1] = c, -s, s, c
    turn[..., 2, 2] = turn[..., 3, 3] = 1.0
    frames[..., :5, :, :] = frames[..., :5, :, :] @ turn
    return frames


# --- the robot's links --------------------------------------------------------------------------


def _servo_part(model: str, pose) -> Inertial:
    """A servo housing centred on a joint axis; ``pose`` is the joint frame (z = axis)."""
    across, axial, long_side = SERVO_BOX_M[model]
    pose = np.asarray(pose)
    return solid_box(SERVOS[model].mass_kg, pose[:3, 3], pose[:3, :3], (long_side, across, axial))


def leg_link_inertial(params: WeaverParams, mass: MassModel, j: int, armature: bool) -> Inertial:
    """Inertial of leg link j (0 coxa .. 4 tarsus) in its URDF frame L_j."""
    tip = next_joint_in_link(params, j)
    parts = [solid_rod(mass.link_structure_kg[j], np.zeros(3), tip[:3, 3], mass.link_radius_m[j])]
    if j + 1 < N_JOINTS:
        parts.append(_servo_part(params.joint_servos[j + 1], tip))
    if armature:
        parts.append(armature_disk(params.servo(j).armature_kg_m2))
    return combine(parts)


def foot_inertial(mass: MassModel) -> Inertial:
    """The foot sphere in the foot frame F_e (x along the tarsus, origin at the tip)."""
    return solid_sphere(mass.foot_kg, [-mass.foot_radius_m, 0.0, 0.0], mass.foot_radius_m)


def leg_mass_kg(params: WeaverParams, mass: MassModel) -> float:
    """Everything of one leg outside the body: links, the servos they carry, the foot."""
    servos = sum(params.servo(j).mass_kg for j in range(1, N_JOINTS))
    return sum(mass.link_structure_kg) + servos + mass.foot_kg


def body_inertial(params: WeaverParams, mass: MassModel) -> Inertial:
    """The body: the six coxa servos at their joints plus the remainder box, in body frame 1."""
    coxa_model = params.joint_servos[0]
    servos = [_servo_part(coxa_model, homogeneous(m.rotation_body_from_coxa(), m.position_m)) for m in params.legs]
    rest = params.mass_kg - len(params.legs) * leg_mass_kg(params, mass) - sum(s.mass_kg for s in servos)
    if rest <= 0.0:
        raise ValueError(f"mass model leaves {rest:.3f} kg for the body; total {params.mass_kg} kg is too small")
    return combine(servos + [solid_box(rest, np.zeros(3), np.eye(3), mass.body_box_m)])


def composite_inertia(q_rad, params: WeaverParams = WEAVER, mass: MassModel = MASS_MODEL,
                      armature: bool = True) -> Inertial:
    """The whole robot as one rigid body at joint angles ``q_rad`` (6, 5), in body frame 1.

    Used to quantify the armature modelling's side effect on the robot's rotational inertia.
    """
    h_body_coxa = np.stack([homogeneous(m.rotation_body_from_coxa(), m.position_m) for m in params.legs])
    frames = h_body_coxa[:, None] @ link_frames_in_coxa(np.asarray(q_rad, dtype=float), params)
    parts = [body_inertial(params, mass)]
    for leg in range(len(params.legs)):
        local = [leg_link_inertial(params, mass, j, armature) for j in range(N_JOINTS)] + [foot_inertial(mass)]
        for k, part in enumerate(local):
            r, t = frames[leg, k, :3, :3], frames[leg, k, :3, 3]
            parts.append(Inertial(part.mass_kg, r @ part.com_m + t, r @ part.inertia_kg_m2 @ r.T))
    return combine(parts)


# --- the legs' own weight -----------------------------------------------------------------------


@dataclass(frozen=True)
class LegPointMasses:
    """One leg as six point masses: the links L_1..L_5 (coxa .. tarsus, each with the servo it carries)
    and the foot, in the order of :func:`link_frames_in_coxa`. ``mass_kg`` (6,), ``com_link_m`` (6, 3)
    each centre of mass in its own link frame (the foot's in F_e)."""

    mass_kg: np.ndarray
    com_link_m: np.ndarray

    @property
    def total_kg(self) -> float:
        return float(self.mass_kg.sum())


@lru_cache(maxsize=32)
def leg_point_masses(params: WeaverParams = WEAVER, mass: MassModel = MASS_MODEL) -> LegPointMasses:
    """The URDF's leg inertials (:func:`leg_link_inertial`, :func:`foot_inertial`) as point masses
    (cached per params and mass model; the arrays are read-only)."""
    parts = [leg_link_inertial(params, mass, j, armature=False) for j in range(N_JOINTS)] + [foot_inertial(mass)]
    m = np.array([p.mass_kg for p in parts])
    c = np.array([p.com_m for p in parts])
    m.flags.writeable = False
    c.flags.writeable = False
    return LegPointMasses(m, c)


def leg_coms_coxa(q_rad, params: WeaverParams = WEAVER, mass: MassModel = MASS_MODEL, *,
                  frames=None) -> np.ndarray:
    """Centres of mass of the six leg parts (links L_1..L_5, foot) in the Coxa frame, (..., 6, 3).

    ``frames``: ``joint_frames(q_rad, params.leg)`` if the caller has them already (saves ~30 us)."""
    q = np.asarray(q_rad, dtype=float)
    pm = leg_point_masses(params, mass)
    f = joint_frames(q, params.leg) if frames is None else frames
    theta = q + params.leg.dh_table()[:, 0]  # L_j = F_j Rot_z(theta_j)
    c, s = np.cos(theta), np.sin(theta)
    local = pm.com_link_m[:N_JOINTS]
    turned = np.stack([c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1],
                       np.broadcast_to(local[:, 2], theta.shape)], axis=-1)  # (..., 5, 3) in F_j
    out = np.empty(q.shape[:-1] + (N_JOINTS + 1, 3))
    out[..., :N_JOINTS, :] = np.einsum("...kij,...kj->...ki", f[..., :N_JOINTS, :3, :3], turned)
    out[..., :N_JOINTS, :] += f[..., :N_JOINTS, :3, 3]
    out[..., N_JOINTS, :] = f[..., N_JOINTS, :3, :3] @ pm.com_link_m[N_JOINTS] + f[..., N_JOINTS, :3, 3]
    return out


def leg_holding_torques(q_rad, gravity_dir_coxa, params: WeaverParams = WEAVER, mass: MassModel = MASS_MODEL,
                        gravity_m_s2: float = GRAVITY_M_S2, *, frames=None) -> np.ndarray:
    """Joint torques (..., 5) the servos apply to hold a leg's own weight still, foot free (Nm).

    ``q_rad`` (..., 5) joint angles; ``gravity_dir_coxa`` (..., 3) the unit direction of gravity in the
    leg's Coxa frame (e.g. :func:`weaver_sandbox.core.kinematics.gravity_direction_coxa`; (0, 0, 1) on
    level ground since z2 points down); they broadcast, so (6, 5) with (6, 3) does six legs. Joint k
    (axis z_k through o_k of the DH frame F_k) carries the parts distal to it:
    ``tau_k = -z_k . sum_{j >= k} (c_j - o_k) x m_j g u`` = ``-z_k . ((S_k - M_k o_k) x g u)`` with
    ``S_k = sum_{j >= k} m_j c_j``, ``M_k = sum_{j >= k} m_j``. Same sign as the servo torques in an
    Observation (positive along +q); the static balance of a leg is ``tau = J_v^T F + tau_hold``.
    ``frames``: ``joint_frames(q_rad, params.leg)`` if the caller has them already.
    """
    q = np.asarray(q_rad, dtype=float)
    pm = leg_point_masses(params, mass)
    f = joint_frames(q, params.leg) if frames is None else frames
    com = leg_coms_coxa(q, params, mass, frames=f)  # (..., 6, 3)
    moment = pm.mass_kg[:, None] * com
    s = np.cumsum(moment[..., ::-1, :], axis=-2)[..., ::-1, :][..., :N_JOINTS, :]  # S_k, k = 0..4
    m_k = np.cumsum(pm.mass_kg[::-1])[::-1][:N_JOINTS]  # M_k
    z, o = f[..., :N_JOINTS, :3, 2], f[..., :N_JOINTS, :3, 3]
    r = s - m_k[:, None] * o  # (..., 5, 3)
    w = gravity_m_s2 * np.asarray(gravity_dir_coxa, dtype=float)[..., None, :]  # (..., 1, 3)
    # z . (r x w) as a scalar triple product, written out (np.cross is slow on small arrays)
    triple = (z[..., 0] * (r[..., 1] * w[..., 2] - r[..., 2] * w[..., 1])
              + z[..., 1] * (r[..., 2] * w[..., 0] - r[..., 0] * w[..., 2])
              + z[..., 2] * (r[..., 0] * w[..., 1] - r[..., 1] * w[..., 0]))
    return -triple
