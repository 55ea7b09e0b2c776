"""Proprioceptive estimates for the controllers: foot forces, static load shares, ground inclination.

Pure numpy. Frames as in :mod:`weaver_sandbox.core.robot`: body frame 1 (z1 up), Coxa frames 2 (z2 down).
Everything here is computed from what the robot itself measures (joint positions, joint torques
estimated from current, IMU roll and pitch); nothing uses ground truth.

Foot forces (eq. 3) can have the legs' own weight compensated first (paper, sec. III-B: "the induced
torques at each link are canceled by the gravity compensation"): :func:`foot_forces_coxa` with ``up_body``
subtracts :func:`weaver_sandbox.core.mass_model.leg_holding_torques` (measured offsets with and without
it: D-012).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from weaver_sandbox.core.kinematics import (
    body_from_coxa,
    forward_kinematics,
    joint_frames,
    rotation_rpy,
    transform_points,
)
from weaver_sandbox.core.mass_model import MASS_MODEL, MassModel, leg_holding_torques
from weaver_sandbox.core.robot import N_LEGS, WEAVER, WeaverParams

#: Below this smallest singular value of a leg's J_v (m) :func:`foot_forces_coxa` damps the force
#: component along the least observable direction (0.5 of the smallest value seen in the workspace:
#: J_v of a standing or walking leg has sigma_min >= 0.068 m, tarsus vertical, y2 = 0.15-0.24 m).
SIGMA_FLOOR_M = 0.03


class LowPass:
    """First-order low-pass y' = (x - y) / tau over arrays, exact discretisation for a held input.

    ``tau_s = 0`` passes the input through. The first update after :meth:`reset` (or construction
    without ``initial``) takes the input as is.
    """

    def __init__(self, tau_s: float, initial=None):
        if not tau_s >= 0:
            raise ValueError(f"filter time constant must be >= 0 s, got {tau_s}")
        self.tau_s = float(tau_s)
        self.y = None if initial is None else np.array(initial, dtype=float)

    def reset(self, initial=None) -> None:
        self.y = None if initial is None else np.array(initial, dtype=float)

    def update(self, x, dt_s: float) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if self.y is None or self.tau_s == 0.0:
            self.y = x.copy()
        else:
            a = 1.0 - np.exp(-dt_s / self.tau_s)
            self.y += a * (x - self.y)
        return self.y


def vector_norm(x):
    """``np.linalg.norm(x)`` (2-norm of the flattened real array) with its own operations, without
    its argument handling: these norms of single 3-vectors run several times per control tick."""
    x = np.asarray(x)
    if x.dtype.kind != "f":
        return np.linalg.norm(x)
    x = x.ravel(order="K")
    return np.sqrt(x.dot(x))


def up_in_body(roll_rad, pitch_rad) -> np.ndarray:
    """World up (+z0) expressed in the body frame for an IMU roll and pitch (ZYX, yaw irrelevant), (3,);
    arrays of angles (...) give (..., 3)."""
    if np.ndim(roll_rad) == 0 and np.ndim(pitch_rad) == 0:  # one IMU reading (every tick): rotation_rpy's row 3
        roll, pitch = np.asarray(roll_rad, dtype=float), np.asarray(pitch_rad, dtype=float)
        cp = np.cos(pitch)
        return np.array([-np.sin(pitch), cp * np.sin(roll), cp * np.cos(roll)])
    return rotation_rpy(roll_rad, pitch_rad, 0.0)[..., 2, :].copy()


def leg_weight_torques(q_rad, up_body, params: WeaverParams = WEAVER, mass: MassModel = MASS_MODEL, *,
                       frames=None) -> np.ndarray:
    """(..., 6, 5) joint torques the servos spend holding the six legs' own weight (Nm), foot free.

    ``up_body``: world up in the body frame, (3,) or (..., 3) (:func:`up_in_body` of the IMU roll and
    pitch); gravity is ``-up_body`` turned into each Coxa frame. ``q_rad`` (..., 6, 5); ``frames``:
    its ``joint_frames`` if already computed.
    """
    u = np.asarray(up_body, dtype=float)
    r = body_from_coxa(params)[:, :3, :3]  # R_1^2 per leg
    g_coxa = -np.einsum("lji,...j->...li", r, u)  # (..., 6, 3)
    return leg_holding_torques(q_rad, g_coxa, params, mass, frames=frames)


def foot_forces_coxa(q_rad, torque_nm, params: WeaverParams = WEAVER, damping_m: float = 0.0, *,
                     up_body=None, mass: MassModel = MASS_MODEL, sigma_floor_m: float = SIGMA_FLOOR_M) -> np.ndarray:
    """(..., 6, 3) force each foot exerts ON the ground, in its Coxa frame (N), from eq. (3).

    ``M = tau - tau_hold`` then the least squares ``J_v^T F = M`` (point contact, as
    :func:`weaver_sandbox.core.kinematics.foot_force`): a loaded stance foot has F_z2 > 0 (z2 points down).
    The tangential part sqrt(Fx^2 + Fy^2) is the paper's obstacle signal |F_t|.

    * ``up_body`` (world up in the body frame, (3,) or (..., 3), from the IMU): subtract the torques
      holding the legs' own weight (:func:`leg_weight_torques`). None: raw eq. (3), the leg weight is
      read as foot force (about -2.5 N per leg in F_z2 standing level).
    * Conditioning: with the SVD ``J_v = U S V^T`` the solution is ``sum_i s_i / (s_i^2 + l_i^2) u_i
      v_i^T M``; ``damping_m`` (m) damps every direction (l_i = damping_m), and for s_3 < ``sigma_floor_m``
      the least observable direction gets l_3^2 += ``sigma_floor_m^2 (1 - (s_3 / sigma_floor_m)^2)``
      (0 for ordinary poses, s_3 >= 0.068 m; ``sigma_floor_m = 0`` switches it off; D-004).
    """
    if damping_m < 0 or sigma_floor_m < 0:
        raise ValueError(f"damping_m and sigma_floor_m must be >= 0, got {damping_m}, {sigma_floor_m}")
    tau = np.asarray(torque_nm, dtype=float)
    q = np.asarray(q_rad, dtype=float)
    frames = joint_frames(q, params.leg)
    if up_body is not None:
        tau = tau - leg_weight_torques(q, up_body, params, mass, frames=frames)
    # J_v as in kinematics.jacobian, from the frames computed once: column k = z_k x (p_e - o_k)
    z, d = frames[..., :5, :3, 2], frames[..., 5:, :3, 3] - frames[..., :5, :3, 3]
    j_v = np.empty(z.shape[:-2] + (3, 5))
    j_v[..., 0, :] = z[..., 1] * d[..., 2] - z[..., 2] * d[..., 1]
    j_v[..., 1, :] = z[..., 2] * d[..., 0] - z[..., 0] * d[..., 2]
    j_v[..., 2, :] = z[..., 0] * d[..., 1] - z[..., 1] * d[..., 0]
    u, s, vt = np.linalg.svd(j_v, full_matrices=False)  # (..., 3, 3), (..., 3), (..., 3, 5)
    lam2 = np.full(s.shape, float(damping_m) ** 2)
    if sigma_floor_m > 0:
        s_min = s[..., -1]
        lam2[..., -1] += np.where(s_min < sigma_floor_m, sigma_floor_m**2 - s_min**2, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        gain = np.where(s > 1e-10 * s[..., :1], s / (s**2 + lam2), 0.0)  # pinv's cut-off when undamped
    return np.einsum("...ik,...k,...kj,...j->...i", u, gain, vt, tau)


def static_load_shares(feet_body_m, stance, up_body, weight_n: float, com_body_m=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(6,) static support force of each foot along world up, N (0 for legs not in stance).

    The minimum-norm forces f_i >= 0 on the stance feet (points ``feet_body_m`` (6, 3) in frame 1)
    that carry the weight ``weight_n`` at ``com_body_m``: sum f_i = W and the moments about the CoM
    balance, i.e. ``sum f_i (p_i - c)`` has no component perpendicular to ``up_body``. Three equations;
    with three stance feet the shares are unique, with more the least-norm split is taken. Negative
    shares (CoM outside the support polygon) are clipped to 0 and the rest rescaled to W.
    ASSUMPTION: the CoM is at the body centre. The legs weigh 4.6 of the 7.03 kg, but in the nominal
    stance the whole robot's CoM lies 2.2 cm straight below the body centre (:mod:`weaver_sandbox.core.mass_model`).
    """
    p = np.asarray(feet_body_m, dtype=float)
    stance = np.asarray(stance, dtype=bool)
    out = np.zeros(N_LEGS)
    n = int(stance.sum())
    if n == 0:
        return out
    u = np.asarray(up_body, dtype=float)
    u = u / vector_norm(u)
    # two unit vectors perpendicular to up
    e1 = _cross(u, (0.0, 1.0, 0.0)) if abs(u[1]) < 0.9 else _cross(u, (1.0, 0.0, 0.0))
    e1 /= vector_norm(e1)
    e2 = _cross(u, e1)
    r = p[stance] - np.asarray(com_body_m, dtype=float)
    a = np.vstack([np.ones(n), r @ e1, r @ e2])  # (3, n)
    # minimum-norm solution of a f = (W, 0, 0): f = a^T (a a^T)^-1 b; pinv if the feet are collinear
    aat = a @ a.T
    b = np.array([weight_n, 0.0, 0.0])
    if n >= 3 and np.linalg.cond(aat) < 1e12:
        f = a.T @ np.linalg.solve(aat, b)
    else:
        f = np.linalg.pinv(a, rcond=1e-9) @ b
    f = np.maximum(f, 0.0)  # what np.clip(f, 0.0, None) calls
    s = f.sum()
    out[stance] = f * (weight_n / s) if s > 0 else weight_n / n
    return out


def fit_plane(points, mask=None) -> tuple[np.ndarray, float]:
    """Least-squares plane through the masked points (..., 3): unit normal n and offset d (n . p = d).

    The normal is oriented so that the frame origin lies on its positive side (n . 0 > d, i.e. d < 0):
    for feet in the body frame it points from the ground toward the body ("up" of the ground). Needs
    three non-collinear points; raises ValueError otherwise.
    """
    p = np.asarray(points, dtype=float)
    if mask is not None:
        p = p[np.asarray(mask, dtype=bool)]
    if p.shape[0] < 3:
        raise ValueError(f"a plane needs at least 3 points, got {p.shape[0]}")
    c = p.mean(axis=0)
    _, sv, vt = np.linalg.svd(p - c)
    if sv[1] < 1e-9 * max(sv[0], 1e-12):
        raise ValueError("points are collinear: no unique plane")
    n = vt[2]
    d = float(n @ c)
    if d > 0:
        n, d = -n, -d
    return n, d


def rotvec_to_matrix(v) -> np.ndarray:
    """Rodrigues: rotation matrices (..., 3, 3) from rotation vectors (..., 3) (axis * angle, rad)."""
    v = np.asarray(v, dtype=float)
    th = np.sqrt(np.add.reduce(v * v, axis=-1))[..., None, None]  # norm(axis=-1)
    k = np.zeros(v.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    # sin(th)/th and (1-cos th)/th^2, stable at th = 0
    a = np.sinc(th / np.pi)
    b = 0.5 * np.sinc(th / (2.0 * np.pi)) ** 2
    return np.eye(3) + a * k + b * (k @ k)


def _cross(a, b) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross is slow for single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def rotation_between(a, b) -> np.ndarray:
    """Rotation vector (3,) of the smallest rotation taking unit vector a onto unit vector b (rad)."""
    a = np.asarray(a, dtype=float) / vector_norm(a)
    b = np.asarray(b, dtype=float) / vector_norm(b)
    axis = _cross(a, b)
    s = vector_norm(axis)
    ang = np.arctan2(s, float(a @ b))
    if s < 1e-12:
        if ang < 1.0:
            return np.zeros(3)
        raise ValueError("opposite vectors: rotation axis undefined")
    return axis * (ang / s)


@dataclass(frozen=True)
class GroundInclination:
    """The slope under the robot, relative to world vertical, in the ground-aligned frame G.

    G: z along the ground normal (up), reached from the measured body frame by the smallest rotation;
    its x axis is the body heading on the ground. ``rotvec_g`` (3,): the rotation (axis * angle, rad,
    z component 0) that tilts world vertical onto the ground normal, in G. Its y component is the
    paper's q_inc,p (pitch part: > 0 when the ground falls away ahead, nose down for a body parallel to
    it) and its x component q_inc,r (roll part: > 0 when the ground falls away to the left).
    ``normal_body``: ground normal in the body frame; ``up_body``: world up in the body frame.
    """

    rotvec_g: np.ndarray
    normal_body: np.ndarray
    up_body: np.ndarray

    @property
    def pitch_rad(self) -> float:
        return float(self.rotvec_g[1])

    @property
    def roll_rad(self) -> float:
        return float(self.rotvec_g[0])

    @property
    def angle_rad(self) -> float:
        return float(np.linalg.norm(self.rotvec_g))


def ground_inclination(roll_rad: float, pitch_rad: float, feet_body_m, stance) -> GroundInclination:
    """Eq. (15): slope relative to the world from the IMU attitude and the stance foot positions P_i.

    The plane fitted through the stance feet (in the body frame, from forward kinematics) gives the
    ground normal relative to the body; the IMU's roll and pitch give world up relative to the body.
    The rotation between the two, expressed in the ground-aligned frame G, is the inclination; it does
    not depend on how the body is posed on the ground (which is what makes the posture loop benign),
    and it is defined for any slope heading. Raises ValueError with fewer than 3 stance feet.
    """
    n_b, _ = fit_plane(feet_body_m, stance)
    u_b = up_in_body(roll_rad, pitch_rad)
    r_bg = rotvec_to_matrix(rotation_between([0.0, 0.0, 1.0], n_b))
    u_g = r_bg.T @ u_b
    rv = rotation_between(u_g, [0.0, 0.0, 1.0])
    rv[2] = 0.0  # exactly zero up to rounding: the axis is perpendicular to the normal
    return GroundInclination(rotvec_g=rv, normal_body=n_b, up_body=u_b)


def feet_body_from_q(q_rad, params: WeaverParams = WEAVER, h_body_coxa=None) -> np.ndarray:
    """(6, 3) foot tips in the body frame from measured joint angles; pass a cached
    ``body_from_coxa(params)`` as ``h_body_coxa`` to save its recomputation every tick."""
    h = body_from_coxa(params) if h_body_coxa is None else h_body_coxa
    return transform_points(h, forward_kinematics(q_rad, params.leg))


__all__ = [
    "GroundInclination",
    "LowPass",
    "feet_body_from_q",
    "fit_plane",
    "foot_forces_coxa",
    "ground_inclination",
    "leg_weight_torques",
    "rotation_between",
    "rotvec_to_matrix",
    "static_load_shares",
    "up_in_body",
]
