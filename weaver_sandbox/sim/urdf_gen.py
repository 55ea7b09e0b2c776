"""Generate Weaver's URDF from :class:`weaver_sandbox.core.robot.WeaverParams` (never edit the file by hand).

The base link ``body`` is the body frame 1; each leg is five revolute joints ``<leg>_<joint>_joint``
following table I (every axis z; link i is the DH frame F_i of eq. 1 turned by q_i + theta_offset_i)
and a fixed ``<leg>_foot`` link at the foot tip F_e, so PyBullet's link frames match
:func:`weaver_sandbox.core.kinematics.joint_frames`. Masses and inertias come from
:mod:`weaver_sandbox.core.mass_model` (sum 7.03 kg, principal axes), each joint's reflected rotor
inertia (armature) is added to its child link, and feet are contact spheres through the foot tip.
Load with ``flags=URDF_USE_INERTIA_FROM_FILE``. Units: m, kg, kg m^2, rad, Nm, rad/s.
"""

from __future__ import annotations

import numpy as np

from weaver_sandbox.core.kinematics import homogeneous
from weaver_sandbox.core.mass_model import (
    MASS_MODEL,
    Inertial,
    MassModel,
    body_inertial,
    foot_inertial,
    leg_link_inertial,
    next_joint_in_link,
    rot_z,
)
from weaver_sandbox.core.robot import JOINT_NAMES, N_JOINTS, WEAVER, WeaverParams

# --- frames -------------------------------------------------------------------------------------


def rpy_from_matrix(r) -> tuple[float, float, float]:
    """URDF (roll, pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll); yaw = 0 at gimbal lock."""
    r = np.asarray(r, dtype=float)
    pitch = float(np.arctan2(-r[2, 0], np.hypot(r[0, 0], r[1, 0])))
    if np.hypot(r[0, 0], r[1, 0]) < 1e-9:
        return float(np.arctan2(-r[2, 0] * r[0, 1], r[1, 1])), pitch, 0.0
    return float(np.arctan2(r[2, 1], r[2, 2])), pitch, float(np.arctan2(r[1, 0], r[0, 0]))


# --- URDF text ----------------------------------------------------------------------------------


def _num(v: float | np.floating) -> str:
    v = float(v)
    return "0" if abs(v) < 1e-12 else f"{v:.12g}"


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def _origin(pose) -> str:
    pose = np.asarray(pose)
    return f'<origin xyz="{_vec(pose[:3, 3])}" rpy="{_vec(rpy_from_matrix(pose[:3, :3]))}"/>'


def _principal_axes(inertia) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments and a right-handed rotation whose columns are the principal axes."""
    i = np.asarray(inertia, dtype=float)
    if np.max(np.abs(i - np.diag(np.diag(i)))) <= 1e-12 * np.trace(i):
        return np.diag(i).copy(), np.eye(3)
    moments, axes = np.linalg.eigh(i)
    for k in range(3):  # deterministic signs: largest component of each axis positive
        if axes[np.argmax(np.abs(axes[:, k])), k] < 0.0:
            axes[:, k] *= -1.0
    if np.linalg.det(axes) < 0.0:
        axes[:, 2] *= -1.0
    return moments, axes


def _inertial_xml(inertial: Inertial) -> str:
    moments, axes = _principal_axes(inertial.inertia_kg_m2)
    ixx, iyy, izz = (_num(m) for m in moments)
    return (
        "    <inertial>\n"
        f"      {_origin(homogeneous(axes, inertial.com_m))}\n"
        f'      <mass value="{_num(inertial.mass_kg)}"/>\n'
        f'      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>\n'
        "    </inertial>\n"
    )


def _shape_xml(tag: str, pose, geometry: str, material: str | None) -> str:
    mat = f'\n      <material name="{material}"/>' if material else ""
    return f"    <{tag}>\n      {_origin(pose)}\n      <geometry>{geometry}</geometry>{mat}\n    </{tag}>\n"


def _capsule_between(p0, p1, radius_m: float) -> tuple[np.ndarray, str]:
    """Pose (capsule axis = z) and geometry of a capsule whose segment runs from p0 to p1."""
    p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    u = (p1 - p0) / np.linalg.norm(p1 - p0)
    rot = np.eye(3) if np.allclose(u, [0, 0, 1]) else rot_z(np.arctan2(u[1], u[0])) @ np.array(
        [[u[2], 0.0, np.hypot(u[0], u[1])], [0.0, 1.0, 0.0], [-np.hypot(u[0], u[1]), 0.0, u[2]]])
    geometry = f'<capsule radius="{_num(radius_m)}" length="{_num(np.linalg.norm(p1 - p0))}"/>'
    return homogeneous(rot, 0.5 * (p0 + p1)), geometry


def _link_xml(name: str, inertial: Inertial, shapes: list[tuple[np.ndarray, str]], material: str,
              contact: str = "") -> str:
    body = "".join(_shape_xml("visual", p, g, material) + _shape_xml("collision", p, g, None) for p, g in shapes)
    return f'  <link name="{name}">\n{contact}{_inertial_xml(inertial)}{body}  </link>\n'


def _contact_xml(lateral: float, rolling: float | None = None, spinning: float | None = None) -> str:
    rows = [f'      <lateral_friction value="{_num(lateral)}"/>\n']
    if rolling is not None:
        rows.append(f'      <rolling_friction value="{_num(rolling)}"/>\n')
    if spinning is not None:
        rows.append(f'      <spinning_friction value="{_num(spinning)}"/>\n')
    return "    <contact>\n" + "".join(rows) + "    </contact>\n"


def _joint_xml(name: str, kind: str, parent: str, child: str, pose, limits: str = "") -> str:
    axis = '\n    <axis xyz="0 0 1"/>' if kind == "revolute" else ""
    return (f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
            f"    {_origin(pose)}{axis}{limits}\n  </joint>\n")


def _limits_xml(params: WeaverParams, j: int) -> str:
    s = params.servo(j)
    return (f'\n    <limit lower="{_num(params.joint_lower_rad[j])}" upper="{_num(params.joint_upper_rad[j])}" '
            f'effort="{_num(s.stall_torque_nm)}" velocity="{_num(s.no_load_speed_rad_s)}"/>'
            '\n    <dynamics damping="0" friction="0"/>')


def _leg_xml(params: WeaverParams, mass: MassModel, leg_index: int, armature: bool) -> str:
    mount = params.legs[leg_index]
    dh = params.leg.dh_table()
    out = []
    parent = "body"
    pose = homogeneous(mount.rotation_body_from_coxa() @ rot_z(dh[0, 0]), mount.position_m)
    contact = _contact_xml(mass.link_lateral_friction)
    for j, joint in enumerate(JOINT_NAMES):
        link = f"{mount.name}_{joint}"
        out.append(_joint_xml(f"{link}_joint", "revolute", parent, link, pose, _limits_xml(params, j)))
        tip = next_joint_in_link(params, j)
        end = tip[:3, 3] + (tip[:3, 0] * -mass.foot_radius_m if j == N_JOINTS - 1 else 0.0)
        shapes = [_capsule_between(np.zeros(3), end, mass.link_radius_m[j])]
        out.append(_link_xml(link, leg_link_inertial(params, mass, j, armature), shapes, "leg", contact))
        parent, pose = link, tip
    foot = f"{mount.name}_foot"
    out.append(_joint_xml(f"{foot}_joint", "fixed", parent, foot, pose))
    sphere = (homogeneous(np.eye(3), [-mass.foot_radius_m, 0.0, 0.0]), f'<sphere radius="{_num(mass.foot_radius_m)}"/>')
    foot_contact = _contact_xml(mass.foot_lateral_friction, mass.foot_rolling_friction_m, mass.foot_spinning_friction_m)
    out.append(_link_xml(foot, foot_inertial(mass), [sphere], "foot", foot_contact))
    return "".join(out)


def generate_urdf(params: WeaverParams = WEAVER, mass: MassModel = MASS_MODEL, armature: bool = True) -> str:
    """The URDF text of Weaver (deterministic: the same parameters give the same bytes)."""
    body_shape = (np.eye(4), f'<box size="{_vec(mass.body_box_m)}"/>')
    header = (
        '<?xml version="1.0"?>\n'
        "<!-- Generated by `weaver urdf` from core.robot.WeaverParams (weaver_sandbox/sim/urdf_gen.py).\n"
        "     Do not edit by hand. Load with URDF_USE_INERTIA_FROM_FILE; armature "
        f"{'included in link inertias' if armature else 'not included'}. -->\n"
        '<robot name="weaver">\n'
        '  <material name="body"><color rgba="0.25 0.25 0.3 1"/></material>\n'
        '  <material name="leg"><color rgba="0.75 0.75 0.78 1"/></material>\n'
        '  <material name="foot"><color rgba="0.1 0.1 0.1 1"/></material>\n'
    )
    body = _link_xml("body", body_inertial(params, mass), [body_shape], "body",
                     _contact_xml(mass.link_lateral_friction))
    legs = "".join(_leg_xml(params, mass, i, armature) for i in range(len(params.legs)))
    return header + body + legs + "</robot>\n"
