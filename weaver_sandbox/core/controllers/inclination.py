"""``inclination`` posture plug-in: eqs. (15)-(19), body pose and gravity-aligned tarsi on slopes.

Frames: B the measured body frame, G the gait frame (the gait's foot references live there; its z
axis is the ground normal, reached from B by the smallest rotation), D the desired body frame this
plug-in returns relative to G. The feet stay where the gait puts them in G (fixed in the world during
stance) while the body moves to D, so a body pose change is realised by moving the foot references.

Eq. (15), estimation (:func:`weaver_sandbox.core.estimation.ground_inclination`): a least-squares plane
through the *stance* feet (forward kinematics of the measured joints, body frame) gives the ground
normal relative to the body; the IMU roll and pitch give world up relative to the body; the rotation
tilting world up onto the ground normal, written in G, is the rotation vector
theta = (q_inc,r, q_inc,p, 0) -- the parts of the slope in the body's roll and pitch directions,
for a slope of any heading. It is a world quantity: it does not depend on how the body is posed,
which is why posing the body from it does not feed back on the estimate (in a perfect world).

Eqs. (16)/(18), body pose: q_pitch,d = k_p1 q_inc,p and q_roll,d = k_r1 q_inc,r are applied as the
body's rotation *back toward level* relative to the ground (k = 0 leaves the body parallel to the
ground, k = 1 levels it), and eq. (17) shifts the body centre uphill, toward the vertical through
the footprint centre (for k_2 = 1 exactly above it), h = ``body_height_m`` (default: nominal height)::

    R_GD      = Exp(-(k_r1 q_inc,r, k_p1 q_inc,p, 0))
    Delta o_1 = Exp(-(k_r2 q_inc,r, k_p2 q_inc,p, 0)) [0, 0, h] - [0, 0, h]

Exp is the rotation about the vector's axis by its length. The paper writes the product
Rot_y(q_rot,p) Rot_x(q_rot,r); for a pure pitch or pure roll slope the two are identical, for a
diagonal slope they differ at second order (0.1 deg at 30 deg across the diagonal). We use the single
rotation about the slope's horizontal axis because the product contains a small twist about the
ground normal: the body's heading on its footprint would turn with it and the estimate (which is
expressed along the body's heading) would converge to a slightly rotated slope; with Exp the
estimate/pose loop has the true slope as its exact fixed point. (The paper writes the rotations about
the Coxa axes x2, y2; for the middle-left leg x2 = -x1, so its printed signs depend on the leg frame;
ours are chosen by the physics: level toward the horizontal, shift uphill.)

Eq. (19), tarsus direction: the tarsus is aligned with gravity expressed in D, computed exactly from
the estimate (``-R_GD^T u_G``, u_G = world up in G). For a pure pitch or roll slope its control angles
are exactly (1 - k_1) q_inc as in eq. (19); for a combined slope this is the exact generalisation. The
leg plug-in's IK turns it into each leg's delta_d, beta_d.

Filtering (against feedback oscillation): the estimate is affected by body sway, IMU noise, leg
compliance (impedance) and the tripod switches, and the posed body changes the measured feet. The
rotation vector is low-passed with ``filter_tau_s`` (default 0.5 s, i.e. slower than one 1 Hz stride
so the stance-set switches average out), then rate limited to ``max_rate_rad_s`` and clipped to
``max_inclination_rad`` (a guard against absurd plane fits, not part of the paper's method; its default
75 deg lies above any slope a rubber foot of the material table can stand on, 57 deg at mu_s 1.56, so it
never cuts a standable slope: D-097). With fewer than three stance feet the last
estimate is held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from annotated_types import Ge, Gt, Interval

from weaver_sandbox.core.controllers.protocol import POSTURE, BodyPose
from weaver_sandbox.core.estimation import LowPass, ground_inclination, rotvec_to_matrix, vector_norm
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.paper import INCLINATION_K_1, INCLINATION_K_2
from weaver_sandbox.core.params import Param, check_declared
from weaver_sandbox.core.robot import WeaverParams


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


#: A gain of eqs. (16)-(18): a share of the estimated inclination, in [0, 1].
Gain = Annotated[float, Interval(ge=0, le=1)]


@dataclass(frozen=True)
class InclinationParams:
    """Gains k_p1, k_r1 (eq. 16, paper 0.35) and k_p2, k_r2 (eq. 18, paper 0.75), all in [0, 1]."""

    k_p1: Annotated[Gain, Param("-", "share of the pitch the body follows (eq. 16)")] = INCLINATION_K_1
    k_r1: Annotated[Gain, Param("-", "share of the roll the body follows (eq. 16)")] = INCLINATION_K_1
    k_p2: Annotated[Gain, Param("-", "share of the pitch the body shifts for (eq. 18)")] = INCLINATION_K_2
    k_r2: Annotated[Gain, Param("-", "share of the roll the body shifts for (eq. 18)")] = INCLINATION_K_2
    body_height_m: Annotated[float | None, Gt(0), Param("m", "body height h of eq. 17 (null: the robot's)")] = None
    filter_tau_s: Annotated[float, Ge(0), Param("s", "low-pass time constant of the IMU inclination")] = 0.5
    max_rate_rad_s: Annotated[float, Gt(0), Param("rad/s", "largest rate of the commanded inclination")] = 0.5
    max_inclination_rad: Annotated[float, Interval(gt=0, lt=math.pi / 2),
                                   Param("rad", "largest inclination followed")] = 1.3090  # 75 deg

    def __post_init__(self) -> None:
        check_declared(self)


def desired_pose(q_inc_r: float, q_inc_p: float, params: InclinationParams, body_height_m: float) -> BodyPose:
    """Eqs. (16)-(19) for a given inclination (rad): R_GD, Delta o_1 (in G) and the tarsus direction in D."""
    # the rotations of eqs. (16), (17) and (19) in one vectorised call (it runs every control tick)
    r_gd, r_shift, r_up = rotvec_to_matrix(np.array([[-params.k_r1 * q_inc_r, -params.k_p1 * q_inc_p, 0.0],
                                                     [-params.k_r2 * q_inc_r, -params.k_p2 * q_inc_p, 0.0],
                                                     [-q_inc_r, -q_inc_p, 0.0]]))
    h = np.array([0.0, 0.0, body_height_m])
    shift = r_shift @ h - h
    up_g = r_up @ np.array([0.0, 0.0, 1.0])
    tarsus = -(r_gd.T @ up_g)
    info = {"inclination_roll_rad": float(q_inc_r), "inclination_pitch_rad": float(q_inc_p)}
    return BodyPose(rotation=r_gd, translation_m=shift, tarsus_dir_body=tarsus / vector_norm(tarsus), info=info)


class InclinationPosture:
    """Estimate the slope (eq. 15), pose the body (16-18), align the tarsi with gravity (19)."""

    kind = POSTURE
    Params = InclinationParams

    def __init__(self, params: InclinationParams, *, robot: WeaverParams, dt_s: float, rng: np.random.Generator):
        self.params = params
        self.h = params.body_height_m if params.body_height_m is not None else robot.nominal_body_height_m
        self.filter = LowPass(params.filter_tau_s, initial=np.zeros(2))
        self.theta = np.zeros(2)  # (q_inc_r, q_inc_p) in use, rad
        self.measured = np.zeros(2)

    def reset(self, obs: Observation, feet_body_m: np.ndarray, stance: np.ndarray) -> None:
        """Start from the neutral pose (body on the gait frame); the estimate then converges."""
        self.filter.reset(np.zeros(2))
        self.theta = np.zeros(2)
        self.measured = np.zeros(2)

    def step(self, obs: Observation, feet_body_m: np.ndarray, stance: np.ndarray, dt_s: float) -> BodyPose:
        p = self.params
        if int(np.count_nonzero(stance)) >= 3:
            try:
                rv = ground_inclination(obs.imu_roll_rad, obs.imu_pitch_rad, feet_body_m, stance).rotvec_g
                self.measured = rv[:2].copy()
            except ValueError:
                pass  # collinear stance feet: hold the last estimate
        m = self.measured
        n = float(np.hypot(*m))
        if n > p.max_inclination_rad:
            m = m * (p.max_inclination_rad / n)
        f = self.filter.update(m, dt_s)
        step = f - self.theta
        sn = float(np.hypot(*step))
        lim = p.max_rate_rad_s * dt_s
        if sn > lim:
            step = step * (lim / sn)
        self.theta = self.theta + step
        pose = desired_pose(self.theta[0], self.theta[1], p, self.h)
        info = dict(pose.info)
        info.update({"measured_roll_rad": float(self.measured[0]), "measured_pitch_rad": float(self.measured[1])})
        return BodyPose(pose.rotation, pose.translation_m, pose.tarsus_dir_body, info)

    def telemetry(self) -> dict[str, float]:
        return {"inclination_roll_rad": float(self.theta[0]), "inclination_pitch_rad": float(self.theta[1])}
