"""The force-sensing chain of eq. (3) in the contact loop: servo spring, gearbox friction, current quantum, bus delay.

The impedance reads F_z2 from the servos' Present Current (M = k_C I, eq. 3). Between the commanded
retraction u = dz (m) and that reading lie, in this order:

* the servo position loop, a spring K_s (N/m along z2; the leg's joint springs of P gain ``p_gain``
  through the Jacobian, foot held), in series with the ground and foot, ``ground_stiffness_n_m``;
* the gearbox friction between them. The MX encoder sits on the output shaft, so the current reads
  the servo spring, K_s (u - q), and the friction decides whether the output q moves (slides, the
  two springs in series) or sticks (the servo spring alone). A stuck gearbox makes the contact look
  stiffer, up to K_s. In the static reading the friction is a band: the true foot force lies within
  the estimate +- ``friction_band_n``. Magnitudes: Rhoban's BAM identification of the MX-64 (model m6)
  and MX-106 (model m5), Duclusaud & Passault, arXiv 2410.08650, at rest (Stribeck factor 1);
* the Present Current unit, 3.36 mA (ROBOTIS e-manual, MX-64(2.0) / MX-106(2.0), Present Current);
* the bus read: ``read_delay_ticks`` whole control ticks between the current's sample and its use.

Nonlinear parts enter by their describing function (computed numerically): N(A) = first harmonic
of the estimate / A (N/m) for u = A sin wt. Gain margin = min over A of 1 / max(-Re N(A) L_1) at the
phase crossings of the unit loop L_1 = z^-d (-G_rk4). Forces in N, torques in N m, lengths in m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from weaver_sandbox.core.dynamixel import units
from weaver_sandbox.core.dynamixel.identified import IDENTIFIED
from weaver_sandbox.core.kinematics import jacobian, nominal_stance_q
from weaver_sandbox.core.robot import WEAVER, WeaverParams

#: Present Current unit, A (the facts: :mod:`weaver_sandbox.core.dynamixel.units`).
CURRENT_UNIT_A = units.CURRENT_UNIT_A
#: Position P gain, firmware default of the MX (2.0) series (e-manual, address 84); K_P = P / 128.
DEFAULT_P_GAIN = units.DEFAULT_POSITION_P_GAIN
_TICKS_PER_RAD = units.TICKS_PER_RAD
_PWM_FULL_SCALE = units.PWM_FULL_SCALE
#: ASSUMPTION: whole control ticks between the servo's current sample and its use (bus sample-and-hold).
DEFAULT_READ_DELAY_TICKS = 1


@dataclass(frozen=True)
class GearboxFriction:
    """One servo type's friction budget in BAM's terms (arXiv 2410.08650), referred to the output shaft.

    Budget = base + Stribeck + |mu_e tau_e - mu_m tau_m| + Stribeck part of the same (the m6 quadratic
    terms vanish at a static equilibrium, |tau_e| = |tau_m|). Torques in N m, mu dimensionless.
    """

    friction_base_nm: float
    friction_stribeck_nm: float
    load_friction_motor: float
    load_friction_external: float
    load_friction_motor_stribeck: float
    load_friction_external_stribeck: float

    def at_rest_nm(self, holding_torque_nm) -> np.ndarray:
        """Friction budget (N m) at rest while the motor holds ``holding_torque_nm`` against the load."""
        mu = (self.load_friction_motor + self.load_friction_external + self.load_friction_motor_stribeck
              + self.load_friction_external_stribeck)
        return self.friction_base_nm + self.friction_stribeck_nm + mu * np.abs(holding_torque_nm)


def _from_identified(model: str) -> GearboxFriction:
    """The at-rest terms of the identified friction the simulation uses (:mod:`~.dynamixel.identified`)."""
    f = IDENTIFIED[model].friction
    return GearboxFriction(f.base_nm, f.stribeck_nm, f.load_motor, f.load_external, f.load_motor_stribeck,
                           f.load_external_stribeck)


#: BAM model m6 of the MX-64 and m5 of the MX-106 (arXiv 2410.08650), as the servo model has them.
BAM_MX64_M6 = _from_identified("MX-64")
BAM_MX106_M5 = _from_identified("MX-106")


@dataclass(frozen=True)
class SensingChain:
    """Parameters of the chain (module docstring); ``friction_scale`` multiplies both servos' friction."""

    read_delay_ticks: int = DEFAULT_READ_DELAY_TICKS
    current_unit_a: float = CURRENT_UNIT_A
    friction: dict = field(default_factory=lambda: {"MX-64": BAM_MX64_M6, "MX-106": BAM_MX106_M5})
    friction_scale: float = 1.0
    p_gain: float = DEFAULT_P_GAIN
    ground_stiffness_n_m: float = math.inf  #: ground + foot in series with the servo spring; inf: rigid

    def __post_init__(self) -> None:
        if not (isinstance(self.read_delay_ticks, int) and self.read_delay_ticks >= 0):
            raise ValueError(f"read_delay_ticks must be an integer >= 0, got {self.read_delay_ticks!r}")
        for name in ("current_unit_a", "friction_scale"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {getattr(self, name)}")
        if not (math.isfinite(self.p_gain) and self.p_gain > 0.0):
            raise ValueError(f"p_gain must be > 0, got {self.p_gain}")
        if not self.ground_stiffness_n_m > 0.0:
            raise ValueError(f"ground_stiffness_n_m must be > 0 N/m, got {self.ground_stiffness_n_m}")


@dataclass(frozen=True)
class OperatingPoint:
    """The chain's figures for one stance leg at the nominal stance carrying ``load_n`` along z2."""

    load_n: float
    joint_torque_nm: tuple[float, ...]  #: holding torques tau = J^T F (5 joints)
    joint_friction_nm: tuple[float, ...]  #: friction budget at rest per joint
    servo_spring_n_m: float  #: K_s = [(J K^-1 J^T)^-1]_zz, foot held in x and y
    contact_stiffness_n_m: float  #: K_s in series with the ground (the sliding gearbox)
    force_quantum_n: float  #: sum_j |P_zj| k_C,j * current unit (P: F = P tau)
    friction_band_n: float  #: half-width: sum_j |P_zj| friction_j (worst case, all joints alike)


def joint_spring_nm_per_rad(p_gain: float, params: WeaverParams = WEAVER) -> np.ndarray:
    """(5,) small-signal servo stiffness K_P * ticks/rad / 885 * stall torque (N m/rad) per joint."""
    return p_gain / 128.0 * _TICKS_PER_RAD / _PWM_FULL_SCALE * params.joint_array("stall_torque_nm")


def operating_point(chain: SensingChain, load_n: float, params: WeaverParams = WEAVER) -> OperatingPoint:
    """Figures of the chain at the nominal stance of leg 0 (all legs alike there) under ``load_n``."""
    q = nominal_stance_q(params)[0]
    j = jacobian(q, params.leg)[:3]
    tau = j.T @ np.array([0.0, 0.0, load_n])
    p_z = np.linalg.pinv(j.T)[2]
    friction = np.array([chain.friction_scale * chain.friction[params.joint_servos[i]].at_rest_nm(tau[i])
                         for i in range(len(tau))])
    k_s = float(np.linalg.inv(j @ np.diag(1.0 / joint_spring_nm_per_rad(chain.p_gain, params)) @ j.T)[2, 2])
    k_g = chain.ground_stiffness_n_m
    series = k_s if math.isinf(k_g) else k_s * k_g / (k_s + k_g)
    return OperatingPoint(
        load_n=load_n,
        joint_torque_nm=tuple(float(t) for t in tau),
        joint_friction_nm=tuple(float(f) for f in friction),
        servo_spring_n_m=k_s,
        contact_stiffness_n_m=series,
        force_quantum_n=float(np.sum(np.abs(p_z) * params.k_c_nm_per_a) * chain.current_unit_a),
        friction_band_n=float(np.sum(np.abs(p_z) * friction)),
    )


def _play(x: np.ndarray, half_width: np.ndarray) -> np.ndarray:
    """Play (backlash) operator along axis 1 of x (amplitudes x samples), started at x[:, 0]."""
    y = np.empty_like(x)
    s = x[:, 0].copy()
    for i in range(x.shape[1]):
        s = np.clip(s, x[:, i] - half_width, x[:, i] + half_width)
        y[:, i] = s
    return y


def estimate_waveform(op: OperatingPoint, chain: SensingChain, u: np.ndarray) -> np.ndarray:
    """Force estimate (N, deviation from the operating point) for retraction waveforms u (m), rows = cases."""
    k_s, k_g = op.servo_spring_n_m, chain.ground_stiffness_n_m
    if math.isinf(k_g):
        f = k_s * u  # rigid ground: the output cannot move, friction never enters the current
    else:
        q = _play(k_s * u / (k_s + k_g), np.full(u.shape[0], op.friction_band_n / (k_s + k_g)))
        f = k_s * (u - q)
    quantum = op.force_quantum_n
    return quantum * np.round(f / quantum) if quantum > 0.0 else f


def describing_function(op: OperatingPoint, chain: SensingChain, amplitudes_m, n: int = 1024) -> np.ndarray:
    """Complex N(A) (N/m) of the chain from retraction u = A sin(theta) to the estimate; steady second period."""
    a = np.asarray(amplitudes_m, dtype=float)[:, None]
    theta = np.linspace(0.0, 4.0 * math.pi, 2 * n, endpoint=False)
    y = estimate_waveform(op, chain, a * np.sin(theta))[:, n:]
    th = theta[n:]
    return (2.0 / n) * (y @ np.sin(th) + 1j * (y @ np.cos(th))) / a[:, 0]


def amplitude_grid(op: OperatingPoint, n: int = 96) -> np.ndarray:
    """Retraction amplitudes (m) from a third of the current quantum to far beyond the friction band, with
    q / (sqrt(2) K_s), where a quantiser's describing function peaks at 4 / pi (gearbox stuck)."""
    k = op.servo_spring_n_m
    small = max(op.force_quantum_n, 1e-6) / (3.0 * k)
    large = 1e3 * max(op.friction_band_n, op.force_quantum_n, 1e-3) / op.contact_stiffness_n_m
    peak = [op.force_quantum_n / (math.sqrt(2.0) * k)] if op.force_quantum_n > 0.0 else []
    return np.sort(np.append(np.geomspace(small, large, n), peak))


def df_gain_margin(unit_loop_response: np.ndarray, gains: np.ndarray) -> tuple[float, int]:
    """(min over gains of the gain margin of gains[i] * L_1, index of the worst gain) from L_1 on a grid.

    ``unit_loop_response``: L_1 at frequencies rising to Nyquist; the margin of one gain is
    1 / max(-Re) where the imaginary part changes sign (interpolated), inf if it never crosses left.
    """
    r = np.asarray(gains)[:, None] * unit_loop_response[None, :]
    im0, im1 = r.imag[:, :-1], r.imag[:, 1:]
    cross = (np.sign(im0) != np.sign(im1)) | (im1 == 0.0)
    den = np.where(cross & (im0 != im1), im0 - im1, 1.0)
    frac = np.where(cross & (im0 != im1), im0 / den, 0.0)
    re = r.real[:, :-1] + frac * (r.real[:, 1:] - r.real[:, :-1])
    worst = np.max(np.where(cross, -re, 0.0), axis=1, initial=0.0)
    worst = np.maximum(worst, -r.real[:, -1])  # Nyquist frequency on the negative real axis
    margins = np.where(worst > 0.0, 1.0 / np.maximum(worst, 1e-300), math.inf)
    i = int(np.argmin(margins))
    return float(margins[i]), i
