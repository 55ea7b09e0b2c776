"""The virtual impedance of eq. (20): m dz'' + b dz' + c dz = F, on a virtual clock.

``m_virtual_kg``, ``b_virtual_n_s_per_m`` and ``c_n_per_m`` are eq. 20's parameters in virtual time
(the paper's c = 1044 N/m, omega0 = 0.89 1/s, D = 0.7). The integrator advances ``time_scale`` X
virtual seconds per real second, so the real-time ("effective") system is (m / X^2, b / X, c):
natural frequency X omega0, the same damping ratio and static compliance 1/c. dz (m) is along the
Coxa frame's z2 (down); F (N) is the foot force along z2. Used by the impedance controller, the
analysis and the bridge; why a virtual clock: D-010; why 3 by default: D-022.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.paper import IMPEDANCE_DAMPING_RATIO, IMPEDANCE_OMEGA0_RAD_S, IMPEDANCE_STIFFNESS_N_PER_M

#: OpenSHC's default virtual-time stretch: 0.5 s of virtual time per 0.02 s control tick.
OPENSHC_TIME_SCALE = 25.0
#: The controller's default time stretch: the largest candidate of
#: :data:`weaver_sandbox.core.analysis.sensing.TIME_SCALE_CANDIDATES` whose contact loop, with the
#: force-sensing chain, keeps a gain margin of at least 2 (D-022).
DEFAULT_TIME_SCALE = 3.0


@dataclass(frozen=True)
class ImpedanceModel:
    """Eq. (20) as virtual mass (kg), damping (N s/m), stiffness (N/m) and the time stretch X."""

    m_virtual_kg: float
    b_virtual_n_s_per_m: float
    c_n_per_m: float
    time_scale: float = 1.0

    def __post_init__(self) -> None:
        values = (self.m_virtual_kg, self.b_virtual_n_s_per_m, self.c_n_per_m, self.time_scale)
        _require(all(math.isfinite(v) for v in values), f"impedance parameters must be finite, got {values}")
        _require(self.m_virtual_kg > 0.0, f"virtual mass must be > 0 kg, got {self.m_virtual_kg}")
        _require(self.c_n_per_m > 0.0, f"virtual stiffness must be > 0 N/m, got {self.c_n_per_m}")
        _require(self.b_virtual_n_s_per_m >= 0.0, f"virtual damping must be >= 0 N s/m, got {self.b_virtual_n_s_per_m}")
        _require(self.time_scale > 0.0, f"time scale must be > 0, got {self.time_scale}")

    @classmethod
    def from_mbc(cls, m_virtual_kg: float, b_virtual_n_s_per_m: float, c_n_per_m: float,
                 time_scale: float = 1.0) -> ImpedanceModel:
        """From virtual mass (kg), damping (N s/m) and stiffness (N/m)."""
        return cls(float(m_virtual_kg), float(b_virtual_n_s_per_m), float(c_n_per_m), float(time_scale))

    @classmethod
    def from_natural(cls, c_n_per_m: float = IMPEDANCE_STIFFNESS_N_PER_M,
                     omega0_virtual_rad_s: float = IMPEDANCE_OMEGA0_RAD_S,
                     damping_ratio: float = IMPEDANCE_DAMPING_RATIO, time_scale: float = 1.0) -> ImpedanceModel:
        """From c (N/m), omega0 on the virtual clock (rad/s) and D: m = c / omega0^2, b = 2 D sqrt(m c)."""
        _require(math.isfinite(omega0_virtual_rad_s) and omega0_virtual_rad_s > 0.0,
                 f"omega0 must be > 0 rad/s, got {omega0_virtual_rad_s}")
        _require(math.isfinite(damping_ratio) and damping_ratio >= 0.0,
                 f"damping ratio must be >= 0, got {damping_ratio}")
        _require(math.isfinite(c_n_per_m) and c_n_per_m > 0.0, f"stiffness must be > 0 N/m, got {c_n_per_m}")
        mass = c_n_per_m / omega0_virtual_rad_s**2
        return cls.from_mbc(mass, 2.0 * damping_ratio * math.sqrt(mass * c_n_per_m), c_n_per_m, time_scale)

    @classmethod
    def paper(cls, time_scale: float = 1.0) -> ImpedanceModel:
        """The paper's c = 1044 N/m, omega0 = 0.89 1/s, D = 0.7 with the given time stretch."""
        return cls.from_natural(time_scale=time_scale)

    @property
    def omega0_virtual_rad_s(self) -> float:
        """sqrt(c/m), rad per second of virtual time (the paper's omega0)."""
        return math.sqrt(self.c_n_per_m / self.m_virtual_kg)

    @property
    def omega0_effective_rad_s(self) -> float:
        """Natural frequency in real time, X omega0 (rad/s)."""
        return self.time_scale * self.omega0_virtual_rad_s

    @property
    def damping_ratio(self) -> float:
        """D = b / (2 sqrt(m c)), dimensionless; unchanged by the time stretch."""
        return self.b_virtual_n_s_per_m / (2.0 * math.sqrt(self.m_virtual_kg * self.c_n_per_m))

    @property
    def m_effective_kg(self) -> float:
        """Mass of the equivalent real-time system, m / X^2 (kg)."""
        return self.m_virtual_kg / self.time_scale**2

    @property
    def b_effective_n_s_per_m(self) -> float:
        """Damping of the equivalent real-time system, b / X (N s/m)."""
        return self.b_virtual_n_s_per_m / self.time_scale

    @property
    def static_compliance_m_per_n(self) -> float:
        """1/c (m/N)."""
        return 1.0 / self.c_n_per_m

    def describe(self) -> dict[str, float]:
        """The parameters, virtual and effective, as a JSON-ready dict (SI units)."""
        return {
            "stiffness_n_m": self.c_n_per_m,
            "virtual_mass_kg": self.m_virtual_kg,
            "virtual_damping_n_s_m": self.b_virtual_n_s_per_m,
            "virtual_omega0_rad_s": self.omega0_virtual_rad_s,
            "time_scale": self.time_scale,
            "effective_mass_kg": self.m_effective_kg,
            "effective_damping_n_s_m": self.b_effective_n_s_per_m,
        }


def _require(ok: bool, message: str) -> None:
    """:class:`~weaver_sandbox.core.errors.InputError` unless ``ok``: an impedance's values always come from
    the user (options, scenario keys, plug-in parameters)."""
    if not ok:
        raise InputError(message)


def rk4_mass_spring_damper(z, zd, u, m: float, b: float, c: float, dt_s: float):
    """One RK4 step of m z'' + b z' + c z = u (u held over the step), arrays over legs (SI units)."""

    def f(x, v):
        return v, (u - b * v - c * x) / m

    k1x, k1v = f(z, zd)
    k2x, k2v = f(z + 0.5 * dt_s * k1x, zd + 0.5 * dt_s * k1v)
    k3x, k3v = f(z + 0.5 * dt_s * k2x, zd + 0.5 * dt_s * k2v)
    k4x, k4v = f(z + dt_s * k3x, zd + dt_s * k3v)
    z_new = z + dt_s / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
    zd_new = zd + dt_s / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return z_new, zd_new


def rk4_step(model: ImpedanceModel, z, zd, u, dt_s: float):
    """One real-time RK4 step of ``model`` (its effective m, b and c) over dt_s seconds."""
    return rk4_mass_spring_damper(z, zd, u, model.m_effective_kg, model.b_effective_n_s_per_m, model.c_n_per_m, dt_s)


def clamped_rk4_step(model: ImpedanceModel, z, zd, u, dt_s: float, lo_m: float, hi_m: float):
    """:func:`rk4_step`, then dz clamped to [lo_m, hi_m] (m) with its rate zeroed where it was clamped."""
    z, zd = rk4_step(model, z, zd, u, dt_s)
    clamped = (z < lo_m) | (z > hi_m)
    return z.clip(lo_m, hi_m), np.where(clamped, 0.0, zd)  # ndarray.clip: np.clip without its dispatch wrapper
