"""Closed-form inverse kinematics of one 5-DoF leg, eqs. (4)-(14), broadcast over legs and batches.

Foot targets (..., 3) in m in the Coxa frame 2, tarsus directions (..., 3) unit vectors from the tarsus
joint to the foot, angles in rad. :data:`TIBIA_UP` (knee above the femur-tarsus line, q4 <= 0) is the
standing branch; unreachable targets are flagged in :class:`IKResult`, never NaN.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np

from weaver_sandbox.core.kinematics.control_angles import LegSpec, control_angles_to_direction, unit_vectors
from weaver_sandbox.core.kinematics.fk import fill_dh
from weaver_sandbox.core.robot import N_LEGS, WEAVER, LegGeometry, WeaverParams

#: Knee (tibia joint o5) above the line femur joint -> tarsus joint: q4 <= 0. The standing pose
#: ``nominal_stance_q`` uses it and the joint limits (q4 in [-2.6, 1.2] rad) favour it.
TIBIA_UP: Final = "up"
#: Knee below that line: q4 >= 0 (mostly outside the q4 limits when standing).
TIBIA_DOWN: Final = "down"
_REACH_TOL = 1e-12


@dataclass(frozen=True)
class IKResult:
    """Result of the inverse kinematics, broadcast over the leading axes of the target.

    ``q_rad`` (..., 5): joint angles q1..q5, always finite; for unreachable targets the femur-tibia
    pair is clamped to stretched (or fully folded) toward the tarsus joint target. ``reachable``
    (...): the target and tarsus direction are geometrically reachable (ignoring joint limits).
    ``within_limits`` (...): ``q_rad`` lies inside the joint limits of the params used.
    """

    q_rad: np.ndarray
    reachable: np.ndarray
    within_limits: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        """Reachable and within the joint limits."""
        return self.reachable & self.within_limits


def within_joint_limits(q, params: WeaverParams = WEAVER, tol_rad: float = 1e-9) -> np.ndarray:
    """True where all five angles of q (..., 5) lie inside the joint limits (plus tol_rad)."""
    q = np.asarray(q, dtype=float)
    lo, hi = _limits_with_tol(params, tol_rad)
    return np.all((q >= lo) & (q <= hi), axis=-1)


def _limits_with_tol(params: WeaverParams, tol_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """(lower - tol, upper + tol) of the joint limits, built once per (frozen) params and tolerance."""
    key = ("joint_limits", tol_rad)
    hit = params.memo.get(key)
    if hit is None:
        lo, hi = np.asarray(params.joint_lower_rad), np.asarray(params.joint_upper_rad)
        hit = params.memo[key] = (lo - tol_rad, hi + tol_rad)
    return hit


def _wrap(angle) -> np.ndarray:
    """Angle(s) wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)


def plane_angles(p2, tarsus_dir2, geometry: LegGeometry = WEAVER.leg) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. (6)-(7): q1, q2 that put the foot and the tarsus joint in the leg plane (rad, (...)).

    With v = (x, y, z - L_C) (foot relative to o3) and u the tarsus offset, eq. (6) multiplied by u_z is
    ``tan q1 = (u_x v_z - x u_z) / (y u_z - u_y v_z)``. Of the two roots q1 and q1 + pi the one with
    cos q1 > 0 is taken (the coxa_t link points outward, y2 > 0); eq. (7) then takes the principal
    value q2 in [-pi/2, pi/2] (cos q2 >= 0, the coxa_t joint limits). Uses atan2 throughout, so u_z = 0
    (horizontal tarsus) is fine. If the tarsus line passes through o3 the plane is free; q1 = 0 then.
    """
    p = np.asarray(p2, dtype=float)
    u = -unit_vectors(tarsus_dir2)
    x, y, vz = p[..., 0], p[..., 1], p[..., 2] - geometry.coxa_m
    num = u[..., 0] * vz - x * u[..., 2]
    den = y * u[..., 2] - u[..., 1] * vz
    q1 = np.arctan2(np.where(den < 0.0, -num, num), np.abs(den))  # arctan(num / den), cos q1 >= 0
    t = np.cos(q1) * u[..., 0] + np.sin(q1) * u[..., 1]
    q2 = np.arctan2(np.where(u[..., 2] < 0.0, -t, t), np.abs(u[..., 2]))  # arctan(t / u_z), cos q2 >= 0
    return q1, q2


def _frame4(q1, q2, geometry: LegGeometry) -> np.ndarray:
    """H_4^2(q1, q2), shape (..., 4, 4): the femur frame whose x-y plane is the leg plane."""
    r3, r4 = _frame4_rows(geometry)
    h3 = _dh_rows(q1, r3)
    h4 = _dh_rows(q2, r4)
    return h3 @ h4


def _frame4_rows(geometry: LegGeometry) -> tuple:
    """The first two Table I rows as (theta offset, d, cos alpha, sin alpha, a), 0-d values computed
    exactly as dh_transform computes them from the scalars; built once per (frozen) geometry."""
    hit = geometry.memo.get("frame4_rows")
    if hit is None:
        dh = geometry.dh_table()
        rows = []
        for k in (0, 1):
            alpha = np.asarray(dh[k, 2], dtype=float)
            rows.append((dh[k, 0], np.asarray(dh[k, 1], dtype=float), np.cos(alpha), np.sin(alpha),
                         np.asarray(dh[k, 3], dtype=float)))
        hit = geometry.memo["frame4_rows"] = tuple(rows)
    return hit


def _dh_rows(q, row) -> np.ndarray:
    """dh_transform(q + theta0, d, alpha, a) for one Table I row with cos/sin(alpha) precomputed."""
    theta0, d, ca, sa, a = row
    theta = np.asarray(q + theta0, dtype=float)
    ct, st = np.cos(theta), np.sin(theta)
    h = np.zeros(theta.shape + (4, 4))
    fill_dh(h, ct, st, ca, sa, a, d)
    return h


def planar_angles(foot4, tarsus4, tibia: str, geometry: LegGeometry = WEAVER.leg):
    """Eqs. (11)-(14): q3, q4, q5 (rad) from foot and tarsus joint (x, y) in frame 4, plus reachability.

    In frame 4 the femur points along (sin q3, -cos q3), so eq. (14) is
    ``q3 = atan2(x_TA, -y_TA) - atan2(L_TI s4, L_F + L_TI c4)``, eq. (12) ``q4 = atan2(-+sqrt(1 - D^2), D)``
    (minus for :data:`TIBIA_UP`) with D of eq. (13) clipped to [-1, 1], and eq. (11)
    ``q5 = atan2(x_e - x_TA, y_TA - y_e) - q3 - q4``. Returns (q3, q4, q5, reachable) where reachable
    is |D| <= 1; the clipped D gives finite, stretched or folded angles otherwise.
    """
    if tibia not in (TIBIA_UP, TIBIA_DOWN):
        raise ValueError(f"tibia must be {TIBIA_UP!r} or {TIBIA_DOWN!r}, got {tibia!r}")
    lf, lt = geometry.femur_m, geometry.tibia_m
    xt, yt = tarsus4[..., 0], tarsus4[..., 1]
    d = (xt**2 + yt**2 - lf**2 - lt**2) / (2.0 * lf * lt)
    reachable = np.abs(d) <= 1.0 + _REACH_TOL
    d = np.clip(d, -1.0, 1.0)
    sign = -1.0 if tibia == TIBIA_UP else 1.0
    q4 = np.arctan2(sign * np.sqrt(1.0 - d**2), d)
    q3 = _wrap(np.arctan2(xt, -yt) - np.arctan2(lt * np.sin(q4), lf + lt * np.cos(q4)))
    q5 = _wrap(np.arctan2(foot4[..., 0] - xt, yt - foot4[..., 1]) - q3 - q4)
    return q3, q4, q5, reachable


def inverse_kinematics_direction(p2, tarsus_dir2, tibia: str = TIBIA_UP, params: WeaverParams = WEAVER) -> IKResult:
    """Closed-form IK: foot tip at p2 and the tarsus along tarsus_dir2, both in the Coxa frame.

    ``p2`` (..., 3) in m; ``tarsus_dir2`` (..., 3) the wanted direction from the tarsus joint to the foot
    (normalised here; e.g. :func:`gravity_direction_coxa` to align the tarsus with gravity). They
    broadcast, so (6, 3) targets solve six legs at once. ``tibia``: :data:`TIBIA_UP` or
    :data:`TIBIA_DOWN`. Steps: tarsus joint p_TA = p2 - L_TA dir (eq. 10), q1, q2 from
    :func:`plane_angles` (eqs. 6-7), both points into frame 4, then :func:`planar_angles` (eqs. 11-14).
    """
    p = np.asarray(p2, dtype=float)
    if not np.all(np.isfinite(p)):
        raise ValueError("foot targets p2 must be finite")
    geometry = params.leg
    direction = unit_vectors(tarsus_dir2)
    p, direction = np.broadcast_arrays(p, direction)
    tarsus = p - geometry.tarsus_m * direction
    q1, q2 = plane_angles(p, direction, geometry)
    h4 = _frame4(q1, q2, geometry)
    rot, org = h4[..., :3, :3], h4[..., :3, 3]
    foot4 = np.einsum("...ji,...j->...i", rot, p - org)
    tarsus4 = np.einsum("...ji,...j->...i", rot, tarsus - org)
    q3, q4, q5, reachable = planar_angles(foot4, tarsus4, tibia, geometry)
    q = np.stack([q1, q2, q3, q4, q5], axis=-1)
    return IKResult(q_rad=q, reachable=reachable, within_limits=within_joint_limits(q, params))


def inverse_kinematics(p2, delta_rad, beta_rad, leg: LegSpec | Sequence[LegSpec], tibia: str = TIBIA_UP,
                       params: WeaverParams = WEAVER) -> IKResult:
    """Eqs. (4)-(14): foot tip at p2 (Coxa frame, m) with the tarsus set by the control angles (rad).

    The control angles are leg-local (see :func:`control_angles_to_direction` and
    :func:`control_frame_yaw` for the per-leg convention and the paper's b1 sign). ``leg``: a LegMount,
    a leg name, a number 1..6, a bare leg type (the paper's literal b1), or a sequence of these
    broadcast against the leg axis -2 of p2, e.g. ``WEAVER.legs`` with p2 of shape (..., 6, 3).
    """
    direction = control_angles_to_direction(delta_rad, beta_rad, leg, params)
    return inverse_kinematics_direction(p2, direction, tibia, params)


def nominal_stance_q(params: WeaverParams = WEAVER) -> np.ndarray:
    """(6, 5) joint angles of the standing pose: every foot at ``params.nominal_foot_coxa_m``, tarsus
    vertical (along +z2), :data:`TIBIA_UP`. Raises if that pose is unreachable or outside the limits."""
    p = np.broadcast_to(np.asarray(params.nominal_foot_coxa_m, dtype=float), (N_LEGS, 3))
    res = inverse_kinematics_direction(p, np.array([0.0, 0.0, 1.0]), TIBIA_UP, params)
    if not np.all(res.ok):
        raise ValueError(f"nominal stance {params.nominal_foot_coxa_m} is unreachable or outside the joint limits")
    return res.q_rad
