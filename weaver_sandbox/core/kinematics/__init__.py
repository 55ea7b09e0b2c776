"""Kinematics of Weaver's 5-DoF legs (paper section II), numpy only.

Functions broadcast over leading axes: ``q`` (..., 5) gives (..., 3) or (..., 4, 4), so one call
handles one leg, six legs (6, 5) or a batch (N, 6, 5). Angles in rad, lengths in m; leg positions
are in the leg's Coxa frame 2 (z2 toward the ground, :mod:`weaver_sandbox.core.robot`). Forces are
what the foot exerts ON the ground (F_z2 > 0 standing). Topics: :mod:`.fk` (eqs. 1-2),
:mod:`.frames` (world/body/Coxa transforms), :mod:`.jacobian` (eq. 3), :mod:`.control_angles`
(eq. 10), :mod:`.ik` (eqs. 4-14). Conventions and the paper's misprints: D-003.
"""

from weaver_sandbox.core.kinematics.control_angles import (
    PAPER_B1_B2,
    LegSpec,
    control_angles_to_direction,
    control_frame_yaw,
    direction_to_control_angles,
    effective_b1_b2,
    tarsus_offset_ratios,
    unit_vectors,
)
from weaver_sandbox.core.kinematics.fk import (
    dh_transform,
    forward_kinematics,
    joint_frames,
    joint_positions,
    tarsus_direction,
)
from weaver_sandbox.core.kinematics.frames import (
    body_from_coxa,
    coxa_from_body_points,
    coxa_from_body_vectors,
    feet_in_body,
    gravity_direction_coxa,
    homogeneous,
    rotation_rpy,
    transform_points,
    world_from_body,
)
from weaver_sandbox.core.kinematics.ik import (
    TIBIA_DOWN,
    TIBIA_UP,
    IKResult,
    inverse_kinematics,
    inverse_kinematics_direction,
    nominal_stance_q,
    planar_angles,
    plane_angles,
    within_joint_limits,
)
from weaver_sandbox.core.kinematics.jacobian import foot_force, foot_wrench, jacobian

__all__ = [
    "PAPER_B1_B2",
    "TIBIA_DOWN",
    "TIBIA_UP",
    "IKResult",
    "LegSpec",
    "body_from_coxa",
    "control_angles_to_direction",
    "control_frame_yaw",
    "coxa_from_body_points",
    "coxa_from_body_vectors",
    "dh_transform",
    "direction_to_control_angles",
    "effective_b1_b2",
    "feet_in_body",
    "foot_force",
    "foot_wrench",
    "forward_kinematics",
    "gravity_direction_coxa",
    "homogeneous",
    "inverse_kinematics",
    "inverse_kinematics_direction",
    "jacobian",
    "joint_frames",
    "joint_positions",
    "nominal_stance_q",
    "planar_angles",
    "plane_angles",
    "rotation_rpy",
    "tarsus_direction",
    "tarsus_offset_ratios",
    "transform_points",
    "unit_vectors",
    "within_joint_limits",
    "world_from_body",
]
