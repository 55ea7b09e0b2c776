"""THE identified parameter set of each servo type (MX-64, MX-106), all referred to the output shaft.

The one set the URDF (armature), the servo model, the hardware emulator and the adapter read.

Motor and friction: Rhoban's identification ("Extended Friction Models for the Physics Simulation of
Servo Actuators", Duclusaud et al., arXiv 2410.08650; parameter files params/mx64/m6.json and
params/mx106/m5.json of github.com/Rhoban/bam). Thermal: a maxon datasheet proxy. Value, unit,
source and uncertainty of every entry: docs/parameters.md.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from weaver_sandbox.core.dynamixel.datasheet import ServoSpec

#: Temperature coefficient of copper resistance, 1/K (annealed copper near 20 C).
ALPHA_CU_PER_K = 0.00393
#: Ambient temperature of the model, C.
AMBIENT_C = 25.0


@dataclass(frozen=True)
class MotorParams:
    """DC motor through the gearbox: tau_m = k_t I, I = (duty V - k_t qdot) / R(T)."""

    kt_nm_per_a: float  #: torque constant = back-EMF constant, Nm/A = V s/rad
    resistance_ohm: float  #: terminal resistance at ``reference_temperature_c``, ohm
    armature_kg_m2: float  #: rotor inertia reflected through the gearbox
    max_duty: float  #: largest duty cycle the H-bridge reaches (oscilloscope, bam)
    reference_temperature_c: float = AMBIENT_C  #: ASSUMPTION: winding temperature of the identification


@dataclass(frozen=True)
class FrictionParams:
    """Friction budget tau_fm of bam's models m5 / m6 (m5: quadratic terms zero), Nm and 1/Nm.

    tau_fm = K_c + |K_m tau_m - K_e tau_e| + s(qdot) (K_cs + |K_ms tau_m - K_es tau_e| + Q),
    s = exp(-|qdot / qdot_s|^alpha), Q = K_eq tau_e^2 if |tau_m| > |tau_e| else K_mq tau_m^2 when
    tau_m and tau_e oppose, else 0. Viscous K_v qdot acts on top.
    """

    base_nm: float  #: K_c
    stribeck_nm: float  #: K_cs
    load_motor: float  #: K_m
    load_external: float  #: K_e
    load_motor_stribeck: float  #: K_ms
    load_external_stribeck: float  #: K_es
    quad_motor_per_nm: float  #: K_mq
    quad_external_per_nm: float  #: K_eq
    stribeck_speed_rad_s: float  #: qdot_s
    stribeck_exponent: float  #: alpha
    viscous_nm_s_per_rad: float  #: K_v


@dataclass(frozen=True)
class ThermalParams:
    """Two-node network winding -> housing -> ambient (maxon datasheet convention)."""

    rth_winding_housing_k_per_w: float
    rth_housing_ambient_k_per_w: float
    tau_winding_s: float  #: winding time constant = C_w * Rth_wh
    tau_housing_s: float  #: motor time constant = C_h * Rth_ha
    max_winding_c: float  #: the motor maker's winding limit (reported, not enforced by firmware)
    alpha_per_k: float = ALPHA_CU_PER_K

    @property
    def winding_capacity_j_per_k(self) -> float:
        return self.tau_winding_s / self.rth_winding_housing_k_per_w

    @property
    def housing_capacity_j_per_k(self) -> float:
        return self.tau_housing_s / self.rth_housing_ambient_k_per_w


@dataclass(frozen=True)
class ServoParameters:
    """Everything the servo model needs for one servo type."""

    motor: MotorParams
    friction: FrictionParams
    thermal: ThermalParams


#: bam "max_pwm": the MX H-bridge's largest duty cycle, measured with an oscilloscope.
BAM_MAX_DUTY = 0.9625

#: Proxy for the coreless maxon motors inside MX servos: maxon RE 25 (118743) datasheet thermal data.
MAXON_RE25_THERMAL = ThermalParams(rth_winding_housing_k_per_w=3.1, rth_housing_ambient_k_per_w=14.0,
                                   tau_winding_s=12.0, tau_housing_s=612.0, max_winding_c=100.0)

MX64_PARAMETERS = ServoParameters(
    motor=MotorParams(kt_nm_per_a=1.6017, resistance_ohm=2.3164, armature_kg_m2=0.012266, max_duty=BAM_MAX_DUTY),
    friction=FrictionParams(base_nm=6.2e-07, stribeck_nm=0.12270, load_motor=0.31147, load_external=2.0e-08,
                            load_motor_stribeck=0.18774, load_external_stribeck=0.014066,
                            quad_motor_per_nm=0.0069085, quad_external_per_nm=0.0100000,
                            stribeck_speed_rad_s=2.5753, stribeck_exponent=0.84090,
                            viscous_nm_s_per_rad=0.025337),
    thermal=MAXON_RE25_THERMAL,
)

MX106_PARAMETERS = ServoParameters(
    motor=MotorParams(kt_nm_per_a=2.2088, resistance_ohm=2.0142, armature_kg_m2=0.026018, max_duty=BAM_MAX_DUTY),
    friction=FrictionParams(base_nm=1.9e-10, stribeck_nm=0.12243, load_motor=0.20764, load_external=0.022684,
                            load_motor_stribeck=0.19519, load_external_stribeck=0.084902,
                            quad_motor_per_nm=0.0, quad_external_per_nm=0.0,
                            stribeck_speed_rad_s=1.7457, stribeck_exponent=1.13831,
                            viscous_nm_s_per_rad=0.050665),
    thermal=MAXON_RE25_THERMAL,
)

IDENTIFIED: dict[str, ServoParameters] = {"MX-64": MX64_PARAMETERS, "MX-106": MX106_PARAMETERS}


#: The friction budget terms :func:`scaled_parameters` scales by ``gear_friction`` (all but the
#: Stribeck speed and exponent, which shape the budget instead of sizing it, and the viscous term).
BUDGET_TERMS = ("base_nm", "stribeck_nm", "load_motor", "load_external", "load_motor_stribeck",
                "load_external_stribeck", "quad_motor_per_nm", "quad_external_per_nm")


def scaled_parameters(p: ServoParameters, *, thermal_resistance: float = 1.0, thermal_capacity: float = 1.0,
                      gear_friction: float = 1.0, gear_viscous: float = 1.0) -> ServoParameters:
    """``p`` with its uncertain parameters scaled: both thermal resistances by ``thermal_resistance``,
    both heat capacities by ``thermal_capacity`` (time constants tau = C Rth by their product), the
    friction budget terms (:data:`BUDGET_TERMS`) by ``gear_friction`` and K_v by ``gear_viscous``.
    All factors 1 returns ``p`` itself."""
    factors = (thermal_resistance, thermal_capacity, gear_friction, gear_viscous)
    if any(not f > 0.0 for f in factors):
        raise ValueError(f"scale factors must be > 0, got {factors}")
    if factors == (1.0, 1.0, 1.0, 1.0):
        return p
    t = p.thermal
    tau = thermal_resistance * thermal_capacity
    thermal = replace(t, rth_winding_housing_k_per_w=t.rth_winding_housing_k_per_w * thermal_resistance,
                      rth_housing_ambient_k_per_w=t.rth_housing_ambient_k_per_w * thermal_resistance,
                      tau_winding_s=t.tau_winding_s * tau, tau_housing_s=t.tau_housing_s * tau)
    f = p.friction
    scaled = {k.name: getattr(f, k.name) * gear_friction for k in fields(f) if k.name in BUDGET_TERMS}
    friction = replace(f, viscous_nm_s_per_rad=f.viscous_nm_s_per_rad * gear_viscous, **scaled)
    return replace(p, thermal=thermal, friction=friction)


def servo_parameters(spec: ServoSpec) -> ServoParameters:
    """The identified parameters of ``spec.model`` (ValueError for a servo type without them)."""
    try:
        return IDENTIFIED[spec.model]
    except KeyError:
        raise ValueError(f"servo model {spec.model!r}: no identified parameters "
                         f"(known: {', '.join(sorted(IDENTIFIED))})") from None
