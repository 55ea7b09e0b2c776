"""One emulated Dynamixel MX servo (Protocol 2.0 firmware): control table, position loop, thermal model, errors.

* control table with its access rules: EEPROM and indirect addresses writable only with torque
  off; indirect data 224.. mapped through indirect addresses 168..;
* position loop: present position moves toward goal at a rate ``error / tau``
  (``tau = 40 ms * 850 / P gain``) limited to the no-load speed; present current grows with the
  error (``stall current * P/850 * error / 0.15 rad``, clipped to the Current Limit); a slow
  thermal model heats with I^2 R. Goal positions outside Min/Max Position Limit are refused
  (data limit error) and never reach the loop;
* Hardware Error Status: overheating above Temperature Limit, input voltage outside the limits,
  overload after 2 s at the current limit; bits set in Shutdown clear Torque Enable until a REBOOT;
* Goal Position starts at 2048, *not* at the present position, so a client that enables torque
  before writing goals makes the emulated servo jump -- as a real servo with a stale goal would.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from weaver_sandbox.core.dynamixel import units
from weaver_sandbox.core.dynamixel.datasheet import ServoSpec
from weaver_sandbox.core.dynamixel.identified import AMBIENT_C
from weaver_sandbox.core.dynamixel.units import (
    CENTER_TICKS,
    CURRENT_UNIT_A,
    TICKS_PER_REV,
    VOLTAGE_UNIT_V,
    WATCHDOG_UNIT_S,
)
from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.emulator.faults import FaultKind
from weaver_sandbox.hardware.protocol import Addr, HardwareError, StatusError

DEFAULT_P_GAIN = int(units.DEFAULT_POSITION_P_GAIN)
THERMAL_TAU_S = 300.0
#: Steady-state temperature rise per watt of copper loss (K/W).
THERMAL_RESISTANCE_K_PER_W = 2.0
OVERLOAD_AFTER_S = 2.0
TABLE_SIZE = 256
RAD_S_PER_VELOCITY_UNIT = units.VELOCITY_UNIT_RAD_S
FIRMWARE_VERSION = 46


@dataclass(frozen=True)
class ServoSetup:
    """One servo on the emulated bus: ID, type, and its present position at power-up (ticks)."""

    dxl_id: int
    spec: ServoSpec
    initial_ticks: int = CENTER_TICKS


@dataclass(frozen=True)
class GoalWrite:
    """A Goal Position value that arrived at servo ``dxl_id`` at emulator time ``t_s``."""

    t_s: float
    dxl_id: int
    ticks: int
    accepted: bool


@dataclass(frozen=True)
class ServoSnapshot:
    """A servo's state for tests and plots (ticks, deg C, V)."""

    dxl_id: int
    present_ticks: int
    goal_ticks: int
    torque_enabled: bool
    hardware_error: int
    temperature_c: float
    voltage_v: float
    watchdog_expired: bool


class EmulatedServo:
    """One MX servo: control table, position loop, thermal model, error detection."""

    def __init__(self, setup: ServoSetup, supply_v: float, t_s: float) -> None:
        self.spec = setup.spec
        self.table = bytearray(TABLE_SIZE)
        self.position_ticks = float(setup.initial_ticks)
        self.temperature_c = AMBIENT_C
        self.supply_v = supply_v
        self.current_a = 0.0
        self.velocity_rad_s = 0.0
        self.saturated_s = 0.0
        self.last_contact_s = t_s
        self.last_update_s = t_s
        self._factory_reset(setup.dxl_id)
        self._publish()

    # -- control table --------------------------------------------------------------------------
    def _factory_reset(self, dxl_id: int) -> None:
        current_limit = min(2047, int(round(self.spec.stall_current_a / CURRENT_UNIT_A)))
        self._set(Addr.MODEL_NUMBER, self.spec.model_number)
        self._set(Addr.FIRMWARE_VERSION, FIRMWARE_VERSION)
        self._set(Addr.ID, dxl_id)
        self._set(Addr.BAUD_RATE, 3)
        self._set(Addr.RETURN_DELAY_TIME, 250)  # Return Delay Time(9) 250 x 2 us
        self._set(Addr.OPERATING_MODE, 3)
        self._set(Addr.TEMPERATURE_LIMIT, 80)  # e-manual defaults: Temperature Limit(31) 80 C,
        self._set(Addr.MAX_VOLTAGE_LIMIT, 160)  # Max/Min Voltage Limit(32/34) 16.0 / 9.5 V,
        self._set(Addr.MIN_VOLTAGE_LIMIT, 95)
        self._set(Addr.PWM_LIMIT, 885)
        self._set(Addr.CURRENT_LIMIT, current_limit)
        self._set(Addr.VELOCITY_LIMIT, 1023)
        self._set(Addr.MAX_POSITION_LIMIT, TICKS_PER_REV - 1)
        self._set(Addr.MIN_POSITION_LIMIT, 0)
        # Shutdown(63) factory value 0x34: overheating, electrical shock, overload
        self._set(Addr.SHUTDOWN, int(HardwareError.OVERHEATING | HardwareError.ELECTRICAL_SHOCK
                                     | HardwareError.OVERLOAD))
        self._reset_ram()

    def _reset_ram(self) -> None:
        """RAM after power-up or REBOOT (EEPROM and indirect addresses kept)."""
        self.table[Addr.TORQUE_ENABLE: Addr.INDIRECT_ADDRESS_1] = bytes(Addr.INDIRECT_ADDRESS_1 - Addr.TORQUE_ENABLE)
        self._set(Addr.STATUS_RETURN_LEVEL, 2)
        self._set(Addr.VELOCITY_I_GAIN, 1920)
        self._set(Addr.VELOCITY_P_GAIN, 100)
        self._set(Addr.POSITION_P_GAIN, DEFAULT_P_GAIN)
        self._set(Addr.GOAL_POSITION, CENTER_TICKS)
        self._set(Addr.GOAL_CURRENT, self.get(Addr.CURRENT_LIMIT))
        self.saturated_s = 0.0

    def _set(self, addr: Addr, value: int) -> None:
        size = pr.SIZE[addr]
        self.table[addr: addr + size] = pr.le_bytes(int(value), size)

    def get(self, addr: Addr, signed: bool = False) -> int:
        """Control-table item ``addr`` as an integer."""
        return pr.le_int(self.table[addr: addr + pr.SIZE[addr]], signed)

    @property
    def dxl_id(self) -> int:
        return self.table[Addr.ID]

    @property
    def torque_on(self) -> bool:
        return self.table[Addr.TORQUE_ENABLE] == 1

    def _physical(self, addr: int) -> int:
        """Indirect data 224+k resolves through indirect address 168+2k; other addresses map to themselves."""
        k = addr - Addr.INDIRECT_DATA_1
        if 0 <= k < pr.N_INDIRECT:
            a = Addr.INDIRECT_ADDRESS_1 + 2 * k
            return self.table[a] | (self.table[a + 1] << 8)
        return addr

    def read(self, addr: int, length: int) -> tuple[int, bytes]:
        """READ: (status error number, data)."""
        phys = [self._physical(a) for a in range(addr, addr + length)]
        if length <= 0 or any(not 0 <= p < TABLE_SIZE for p in phys):
            return StatusError.ACCESS, b""
        return StatusError.NONE, bytes(self.table[p] for p in phys)

    def _writable(self, phys: int) -> bool:
        if phys in (Addr.MODEL_NUMBER, Addr.MODEL_NUMBER + 1) or 2 <= phys <= Addr.FIRMWARE_VERSION:
            return False
        if phys < pr.EEPROM_END or Addr.INDIRECT_ADDRESS_1 <= phys < Addr.INDIRECT_DATA_1:
            return not self.torque_on
        return phys in (64, 65, 68) or 76 <= phys < Addr.MOVING

    def write(self, addr: int, data: bytes, t_s: float, log: list[tuple]) -> int:
        """WRITE: apply ``data`` at ``addr`` if every byte is writable; returns the status error number.
        A Goal Position value is logged as a plain ``(t_s, id, ticks, accepted)`` tuple (the fields of
        :class:`GoalWrite`): tuples of numbers leave the garbage collector's lists, so the long log of a
        long run does not make the emulator's full collections stall it (60 ms at 13 s, D-203)."""
        phys = [self._physical(a) for a in range(addr, addr + len(data))]
        if not data or any(not 0 <= p < TABLE_SIZE or not self._writable(p) for p in phys):
            return StatusError.ACCESS
        goal = self._incoming_goal(phys, data)
        if goal is not None:
            # e-manual, Bus Watchdog(98): after a Bus Watchdog Error the Goal Values are read-only and a
            # write is answered with a Range Error; Min/Max Position Limit(48/52): a goal outside is refused
            watchdog = self.watchdog_error
            accepted = not watchdog and self._goal_allowed(goal)
            log.append((t_s, self.dxl_id, goal, accepted))
            if not accepted:
                return StatusError.DATA_RANGE if watchdog else StatusError.DATA_LIMIT
        if Addr.BUS_WATCHDOG in phys and self.watchdog_error and data[phys.index(Addr.BUS_WATCHDOG)] != 0:
            return StatusError.DATA_RANGE  # the error is cleared only by writing 0 (e-manual, Bus Watchdog(98))
        if Addr.TORQUE_ENABLE in phys and data[phys.index(Addr.TORQUE_ENABLE)] == 1 and not self._may_enable():
            return StatusError.RESULT_FAIL
        for p, b in zip(phys, data, strict=True):
            self.table[p] = b
        if Addr.BUS_WATCHDOG in phys:
            self.last_contact_s = t_s
        return StatusError.NONE

    def _incoming_goal(self, phys: list[int], data: bytes) -> int | None:
        """The Goal Position this write would leave in the table, or None if it does not touch it."""
        span = range(Addr.GOAL_POSITION, Addr.GOAL_POSITION + 4)
        if not any(p in span for p in phys):
            return None
        goal = bytearray(self.table[Addr.GOAL_POSITION: Addr.GOAL_POSITION + 4])
        for p, b in zip(phys, data, strict=True):
            if p in span:
                goal[p - Addr.GOAL_POSITION] = b
        return pr.le_int(goal, signed=True)

    def _goal_allowed(self, goal: int) -> bool:
        return self.get(Addr.MIN_POSITION_LIMIT) <= goal <= self.get(Addr.MAX_POSITION_LIMIT)

    @property
    def watchdog_error(self) -> bool:
        """Bus Watchdog (98) reads -1: the watchdog expired (e-manual, Bus Watchdog(98))."""
        return self.table[Addr.BUS_WATCHDOG] == 0xFF

    def _may_enable(self) -> bool:
        """e-manual, Shutdown(63): after a shutdown Torque Enable cannot be set until a REBOOT (emulator
        choice for the answer: Result Fail)."""
        shutdown = self.table[Addr.HARDWARE_ERROR_STATUS] & self.table[Addr.SHUTDOWN]
        return not shutdown and self.table[Addr.BUS_WATCHDOG] != 0xFF

    def reboot(self) -> None:
        """REBOOT: clear hardware errors, torque off, RAM to defaults, goal back to 2048."""
        self._reset_ram()
        self.current_a = 0.0
        self.velocity_rad_s = 0.0

    # -- time ---------------------------------------------------------------------------------
    def settle(self, t_s: float, forced: dict[FaultKind, float]) -> None:
        """After the plant moved the servo to time ``t_s``: heating, watchdog, error detection, table update."""
        dt = t_s - self.last_update_s
        if dt > 0.0:
            self._heat(dt)
            self.last_update_s = t_s
        self._check_watchdog(t_s)
        self._detect_errors(forced)
        self._publish(forced)

    def _heat(self, dt: float) -> None:
        """Exponential approach to ambient + R_th * I^2 R over ``dt`` (s)."""
        target_c = AMBIENT_C + THERMAL_RESISTANCE_K_PER_W * self.current_a**2 * self.spec.resistance_ohm
        self.temperature_c = target_c + (self.temperature_c - target_c) * math.exp(-dt / THERMAL_TAU_S)

    def _check_watchdog(self, t_s: float) -> None:
        units = self.table[Addr.BUS_WATCHDOG]
        if 0 < units < 0x80 and self.torque_on and t_s - self.last_contact_s > units * WATCHDOG_UNIT_S:
            # e-manual, Bus Watchdog(98): the servo stops (torque stays on: it holds where it is) and the
            # item reads -1; goal writes are refused until 0 is written (see write)
            self._set(Addr.GOAL_POSITION, int(round(self.position_ticks)))
            self.table[Addr.BUS_WATCHDOG] = 0xFF

    def _detect_errors(self, forced: dict[FaultKind, float]) -> None:
        status = self.table[Addr.HARDWARE_ERROR_STATUS] | int(forced.get(FaultKind.HW_ERROR, 0))
        temperature = forced.get(FaultKind.OVERHEAT, self.temperature_c)
        voltage = forced.get(FaultKind.VOLTAGE, self.supply_v)
        if temperature > self.table[Addr.TEMPERATURE_LIMIT]:
            status |= HardwareError.OVERHEATING
        v_units = voltage / VOLTAGE_UNIT_V
        if not self.get(Addr.MIN_VOLTAGE_LIMIT) <= v_units <= self.get(Addr.MAX_VOLTAGE_LIMIT):
            status |= HardwareError.INPUT_VOLTAGE
        if self.saturated_s > OVERLOAD_AFTER_S:
            status |= HardwareError.OVERLOAD
        # e-manual, Hardware Error Status(70): bits latch until REBOOT; Shutdown(63): a bit set in both
        # clears Torque Enable (and the alert bit 7 of every status packet is set, see chain._status)
        self.table[Addr.HARDWARE_ERROR_STATUS] = status
        if status & self.table[Addr.SHUTDOWN]:
            self.table[Addr.TORQUE_ENABLE] = 0

    def _publish(self, forced: dict[FaultKind, float] | None = None) -> None:
        forced = forced or {}
        if FaultKind.WRONG_MODEL in forced:
            self._set(Addr.MODEL_NUMBER, int(forced[FaultKind.WRONG_MODEL]))
        ticks = int(round(self.position_ticks))
        self._set(Addr.PRESENT_POSITION, ticks)
        self._set(Addr.PRESENT_CURRENT, int(round(self.current_a / CURRENT_UNIT_A)))
        self._set(Addr.PRESENT_VELOCITY, int(round(self.velocity_rad_s / RAD_S_PER_VELOCITY_UNIT)))
        moving = abs(self.get(Addr.GOAL_POSITION, signed=True) - ticks) > 20 and self.torque_on
        self._set(Addr.MOVING, int(moving))
        voltage = forced.get(FaultKind.VOLTAGE, self.supply_v)
        self._set(Addr.PRESENT_INPUT_VOLTAGE, int(round(voltage / VOLTAGE_UNIT_V)))
        temperature = forced.get(FaultKind.OVERHEAT, self.temperature_c)
        self._set(Addr.PRESENT_TEMPERATURE, max(0, min(255, round(temperature))))

    def snapshot(self) -> ServoSnapshot:
        return ServoSnapshot(
            self.dxl_id, self.get(Addr.PRESENT_POSITION, signed=True), self.get(Addr.GOAL_POSITION, signed=True),
            self.torque_on, self.table[Addr.HARDWARE_ERROR_STATUS], float(self.get(Addr.PRESENT_TEMPERATURE)),
            self.get(Addr.PRESENT_INPUT_VOLTAGE) * VOLTAGE_UNIT_V, self.table[Addr.BUS_WATCHDOG] == 0xFF,
        )
