"""Weaver's robot model: every number of the paper's tables I and III, with units.

Pure data, numpy only. Everything else (kinematics, URDF, servo models, controllers) reads its
numbers from here, so a changed dimension propagates everywhere.

Frames (as in the paper, Fig. 2):

* world frame 0: x0 forward at start, y0 left, z0 up (against gravity).
* body frame 1: origin at the body centre, x1 forward, y1 left, z1 up.
* Coxa frame 2 of each leg: origin at the coxa (yaw) joint, **z2 points down** toward the ground
  (table I puts a standing foot at z2 > 0), y2 points outward along the stretched leg and
  x2 = y2 x z2. For the middle-left leg y2 = y1, z2 = -z1, x2 = -x1. The front and rear coxa frames
  are turned by 45 deg about z1 relative to the middle ones (the paper's Fig. 2).

Assumptions the paper leaves open are marked ``ASSUMPTION`` in the docstrings below.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from weaver_sandbox.core import paper
from weaver_sandbox.core.dynamixel.datasheet import SERVOS, ServoSpec

#: Joint names of one leg, proximal to distal (yaw-roll-pitch-pitch-pitch).
JOINT_NAMES: tuple[str, ...] = ("coxa", "coxa_t", "femur", "tibia", "tarsus")
N_LEGS = 6
N_JOINTS = 5
GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class LegGeometry:
    """Link lengths of one leg (table III, used in table I), metres."""

    coxa_m: float = 0.0665  #: L_C, offset along z2 from the yaw to the roll joint
    coxa_t_m: float = 0.062  #: L_CT
    femur_m: float = 0.1065  #: L_F
    tibia_m: float = 0.088  #: L_TI
    tarsus_m: float = 0.135  #: L_TA

    @cached_property
    def memo(self) -> dict:
        """Values derived from this frozen object, built once by their users (the kinematics): key -> value.

        Not a dataclass field, so not compared, hashed or copied by ``dataclasses.replace``."""
        return {}

    def dh_table(self) -> np.ndarray:
        """Table I as a (5, 4) array of rows (theta_offset_rad, d_m, alpha_rad, a_m).

        theta_i = q_i + theta_offset_i.
        """
        h = np.pi / 2.0
        return np.array(
            [
                [0.0, self.coxa_m, -h, 0.0],
                [h, self.coxa_t_m, -h, 0.0],
                [-h, 0.0, 0.0, self.femur_m],
                [0.0, 0.0, 0.0, self.tibia_m],
                [0.0, 0.0, 0.0, self.tarsus_m],
            ]
        )


@dataclass(frozen=True)
class LegMount:
    """Where one leg's Coxa frame sits on the body.

    ``yaw_rad`` is the direction of the leg's outward axis y2 in the body x1-y1 plane, measured
    from x1 about z1: +90 deg for the middle-left leg, +45 deg front-left, +135 deg rear-left.
    """

    index: int  #: paper's leg number, 1..6
    name: str
    side: str  #: "left" or "right"
    leg_type: str  #: "front", "middle" or "rear" (the b1, b2 of eqs. 8-10)
    position_m: tuple[float, float, float]  #: origin o2 in body frame 1
    yaw_rad: float

    @property
    def b1(self) -> float:
        """The paper's b1 of eqs. (8)-(10): +1 front, 0 middle, -1 rear."""
        return {"front": 1.0, "middle": 0.0, "rear": -1.0}[self.leg_type]

    @property
    def b2(self) -> float:
        """The paper's b2 of eqs. (8)-(10): sqrt(2)/2 for front and rear, 1 for middle legs."""
        return 1.0 if self.leg_type == "middle" else float(np.sqrt(0.5))

    def rotation_body_from_coxa(self) -> np.ndarray:
        """3x3 rotation R_1^2: columns are x2, y2, z2 expressed in the body frame 1."""
        c, s = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        y2 = np.array([c, s, 0.0])
        z2 = np.array([0.0, 0.0, -1.0])
        x2 = np.cross(y2, z2)
        return np.column_stack([x2, y2, z2])


def _make_legs(length_m: float, width_front_m: float, width_middle_m: float) -> tuple[LegMount, ...]:
    """The six mounts. ASSUMPTION: L_B is the distance between front and rear coxa joints,
    W_A the lateral distance between the front (and rear) coxa joints, W_B between the middle
    ones (Weaver's body is widest in the middle, Fig. 2). Coxa joints lie in the x1-y1 plane.

    ASSUMPTION on numbering (the paper only names leg 2 as middle-left): legs 1-3 are
    front/middle/rear on the left, legs 4-6 front/middle/rear on the right.
    """
    x, ya, yb = length_m / 2.0, width_front_m / 2.0, width_middle_m / 2.0
    q = np.pi / 4.0
    rows = [
        (1, "front_left", "left", "front", (x, ya, 0.0), q),
        (2, "middle_left", "left", "middle", (0.0, yb, 0.0), 2 * q),
        (3, "rear_left", "left", "rear", (-x, ya, 0.0), 3 * q),
        (4, "front_right", "right", "front", (x, -ya, 0.0), -q),
        (5, "middle_right", "right", "middle", (0.0, -yb, 0.0), -2 * q),
        (6, "rear_right", "right", "rear", (-x, -ya, 0.0), -3 * q),
    ]
    return tuple(LegMount(*r) for r in rows)


@dataclass(frozen=True)
class WeaverParams:
    """The whole robot: table III plus the joint limits and nominal pose the sandbox uses."""

    mass_kg: float = paper.MASS_KG
    body_length_m: float = 0.35  #: L_B
    body_width_front_m: float = 0.18  #: W_A
    body_width_middle_m: float = 0.28  #: W_B
    #: ASSUMPTION: thickness of the body box (not in the paper); used by the URDF only.
    body_thickness_m: float = 0.08
    leg: LegGeometry = field(default_factory=LegGeometry)
    supply_voltage_v: float = paper.SUPPLY_VOLTAGE_V
    servo_bus_rate_hz: float = paper.SERVO_BUS_RATE_HZ
    imu_rate_hz: float = paper.IMU_RATE_HZ
    #: Servo type per joint (table III).
    joint_servos: tuple[str, ...] = ("MX-64", "MX-106", "MX-106", "MX-64", "MX-64")
    #: ASSUMPTION: mechanical joint limits (rad), lower/upper per joint; the paper gives none
    #: (tarsus +-2.4 rad; why: D-005).
    joint_lower_rad: tuple[float, ...] = (-1.3, -1.5708, -1.9, -2.6, -2.4)
    joint_upper_rad: tuple[float, ...] = (1.3, 1.5708, 1.9, 1.2, 2.4)
    #: ASSUMPTION: nominal standing foot position in each Coxa frame (x2, y2, z2), m: the body centre
    #: 0.15 m above flat ground; y2 = 0.175 m from a workspace scan (D-006).
    nominal_foot_coxa_m: tuple[float, float, float] = (0.0, 0.175, 0.15)

    @cached_property
    def memo(self) -> dict:
        """Values derived from this frozen object, built once by their users (the kinematics): key -> value.

        Not a dataclass field, so not compared, hashed or copied by ``dataclasses.replace``."""
        return {}

    @property
    def legs(self) -> tuple[LegMount, ...]:
        return _make_legs(self.body_length_m, self.body_width_front_m, self.body_width_middle_m)

    @property
    def nominal_body_height_m(self) -> float:
        """Height of the body frame origin over flat ground in the nominal stance (m)."""
        return self.nominal_foot_coxa_m[2]

    def servo(self, joint: int) -> ServoSpec:
        """Servo spec of joint index 0..4."""
        return SERVOS[self.joint_servos[joint]]

    def joint_array(self, attr: str) -> np.ndarray:
        """A (5,) array of one ServoSpec attribute per joint, e.g. ``"stall_torque_nm"``."""
        return np.array([getattr(self.servo(j), attr) for j in range(N_JOINTS)], dtype=float)

    @property
    def k_c_nm_per_a(self) -> np.ndarray:
        """(5,) torque calibration gains for M = k_C I, Nm/A."""
        return self.joint_array("k_c_nm_per_a")

    @property
    def weight_n(self) -> float:
        return self.mass_kg * GRAVITY_M_S2


WEAVER = WeaverParams()
