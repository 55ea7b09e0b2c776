"""The datasheet of each Dynamixel servo type Weaver uses, at the paper's supply voltage.

Source: ROBOTIS e-manual, MX-64(2.0) and MX-106(2.0) specifications (model number, gear ratio, mass,
stall torque and current, no-load speed at 11.1 / 12 / 14.8 V). The identified motor constants are
not datasheet values: :mod:`weaver_sandbox.core.dynamixel.identified`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from weaver_sandbox.core import paper
from weaver_sandbox.core.dynamixel.identified import ServoParameters, servo_parameters

#: Datasheet rows: servo type -> supply voltage (V) -> (stall torque Nm, stall current A, no-load speed rpm).
DATASHEET: dict[str, dict[float, tuple[float, float, float]]] = {
    "MX-64": {11.1: (5.5, 3.9, 58.0), 12.0: (6.0, 4.1, 63.0), 14.8: (7.3, 5.2, 78.0)},
    "MX-106": {11.1: (8.0, 4.8, 41.0), 12.0: (8.4, 5.2, 45.0), 14.8: (10.0, 6.3, 55.0)},
}
#: ROBOTIS: "stable motions are possible with robots designed for loads with 1/5 or less of the stall torque".
CONTINUOUS_FRACTION = 0.2


@dataclass(frozen=True)
class ServoSpec:
    """One Dynamixel servo type at the paper's 14.8 V supply.

    Datasheet values (ROBOTIS e-manual, 2.0 firmware). The motor constants (torque constant, winding
    resistance, armature) are not datasheet values: they are read from THE identified set of the type
    (:data:`weaver_sandbox.core.dynamixel.identified.IDENTIFIED`), so the URDF, the servo model and the
    emulator cannot disagree.
    """

    model: str
    model_number: int  #: Protocol 2.0 model number, checked at ping.
    supply_voltage_v: float
    stall_torque_nm: float
    stall_current_a: float
    no_load_speed_rad_s: float
    gear_ratio: float
    mass_kg: float
    #: The paper's torque calibration gain k_C (table III). Its current signal is not in ampere:
    #: 22.22 / 16.06 = 1.38 matches the stall-torque ratio 10.0 / 7.3 = 1.37, and k_C times 0.45
    #: gives each servo's stall torque, so the paper's signal is a normalised current with stall
    #: near 0.45. Kept for reference; the sandbox works in ampere with :attr:`k_c_nm_per_a`.
    k_c_paper: float

    @property
    def identified(self) -> ServoParameters:
        """THE identified parameter set of this servo type (motor, friction, thermal)."""
        return servo_parameters(self)

    @property
    def kt_nm_per_a(self) -> float:
        """Identified torque constant = back-EMF constant at the output shaft, Nm/A."""
        return self.identified.motor.kt_nm_per_a

    @property
    def resistance_ohm(self) -> float:
        """Identified winding resistance at the identification's temperature, ohm."""
        return self.identified.motor.resistance_ohm

    @property
    def armature_kg_m2(self) -> float:
        """Identified rotor inertia reflected through the gearbox, kg m^2."""
        return self.identified.motor.armature_kg_m2

    @property
    def k_c_nm_per_a(self) -> float:
        """Torque calibration gain in Nm/A used for M = k_C * I (stall torque / stall current)."""
        return self.stall_torque_nm / self.stall_current_a

    @property
    def current_to_paper_signal(self) -> float:
        """Factor from ampere to the paper's (normalised) current signal, so k_c_paper applies."""
        return self.k_c_nm_per_a / self.k_c_paper


def _rpm(rpm: float) -> float:
    return rpm * 2.0 * math.pi / 60.0


def _at_supply(model: str) -> dict[str, float]:
    """Stall torque (Nm), stall current (A) and no-load speed (rad/s) of ``model`` at the paper's supply."""
    torque, current, rpm = DATASHEET[model][paper.SUPPLY_VOLTAGE_V]
    return {"supply_voltage_v": paper.SUPPLY_VOLTAGE_V, "stall_torque_nm": torque, "stall_current_a": current,
            "no_load_speed_rad_s": _rpm(rpm)}


MX64 = ServoSpec(
    model="MX-64",
    model_number=311,
    **_at_supply("MX-64"),
    gear_ratio=200.0,
    mass_kg=0.135,
    k_c_paper=paper.K_C_MX64,
)

MX106 = ServoSpec(
    model="MX-106",
    model_number=321,
    **_at_supply("MX-106"),
    gear_ratio=225.0,
    mass_kg=0.153,
    k_c_paper=paper.K_C_MX106,
)

SERVOS: dict[str, ServoSpec] = {"MX-64": MX64, "MX-106": MX106}
