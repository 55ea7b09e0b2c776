"""The adapter's start-up steps on an open :class:`~weaver_sandbox.hardware.bus.Bus`, each refusing with a reason.

1. :func:`probe` / :func:`check_servos`: ping every configured servo and read its state; refuse if
   one is missing, answers corrupt packets, reports another model, has torque on, reports a
   hardware error, is above the temperature stop limit or outside the voltage limits -- all before
   any torque write (as ros2_control's hardware life cycle separates configure from activate,
   where torque goes on);
2. :func:`configure`: with torque off, verified writes of Status Return Level, Bus Watchdog 0,
   Return Delay Time, position mode, Min/Max Position Limit from the joint limits and the indirect map;
3. :func:`verify`: read an item back from every servo after a sync write.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from weaver_sandbox.core.dynamixel.units import VOLTAGE_UNIT_V
from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.bus import Bus, indirect_map
from weaver_sandbox.hardware.joints import JointMap
from weaver_sandbox.hardware.protocol import Addr
from weaver_sandbox.hardware.safety import StartRefused, StatusLimits, servo_findings


@dataclass(frozen=True)
class ServoProbe:
    """What ``ping`` learns about one configured servo (``model_number`` None: no valid PING reply,
    ``ping_error`` the SDK's reason; ``torque_enabled`` None: no valid READ reply)."""

    dxl_id: int
    joint: str
    expected_model: int
    model_number: int | None = None
    firmware: int | None = None
    torque_enabled: bool | None = None
    hardware_error: int = 0
    position_deg: float | None = None
    voltage_v: float | None = None
    temperature_c: float | None = None
    ping_error: str = ""
    limits: StatusLimits | None = None

    @property
    def problem(self) -> str | None:
        """Why this servo stops a start-up (before any torque write), or None."""
        if self.model_number is None:
            if "Incorrect status packet" in self.ping_error:
                return "corrupt reply to PING (bad CRC or framing)"
            return "no answer to PING"
        if self.model_number != self.expected_model:
            return f"model {self.model_number}, expected {self.expected_model}"
        if self.torque_enabled is None:
            return "no valid reply to READ of its state"
        if self.hardware_error:
            return "hardware error: " + ", ".join(pr.decode_hardware_error(self.hardware_error))
        if self.limits is not None and self.temperature_c is not None and self.voltage_v is not None:
            stops = [f.message.split(": ", 1)[1] for f in servo_findings(
                self.joint, 0, self.temperature_c, self.voltage_v, self.limits) if f.severity == "stop"]
            if stops:
                return "; ".join(stops)
        return None


def probe(bus: Bus, joints: JointMap) -> list[ServoProbe]:
    """Ping every configured servo and read its state (changes nothing)."""
    return [probe_one(bus, joints, k) for k in range(len(joints.ids))]


def probe_one(bus: Bus, joints: JointMap, k: int) -> ServoProbe:
    """Ping servo ``k`` (flat config order) and read torque, error, position, voltage, temperature, firmware."""
    dxl_id, name, expected = joints.ids[k], joints.names[k], joints.models[k]
    model, why = bus.ping(dxl_id)
    if model is None:
        return ServoProbe(dxl_id, name, expected, ping_error=why)
    start, end = Addr.TORQUE_ENABLE, Addr.PRESENT_TEMPERATURE + 1
    data = bus.read(dxl_id, start, end - start)
    fw = bus.read(dxl_id, Addr.FIRMWARE_VERSION, 1)
    if data is None:
        return ServoProbe(dxl_id, name, expected, model)

    def item(addr: Addr, signed: bool = False) -> int:
        return pr.le_int(data[addr - start: addr - start + pr.SIZE[addr]], signed)

    q = joints.to_rad(item(Addr.PRESENT_POSITION, True), k)
    return ServoProbe(dxl_id, name, expected, model, None if fw is None else fw[0],
                      bool(item(Addr.TORQUE_ENABLE)), item(Addr.HARDWARE_ERROR_STATUS), float(np.degrees(q)),
                      item(Addr.PRESENT_INPUT_VOLTAGE) * VOLTAGE_UNIT_V,
                      float(item(Addr.PRESENT_TEMPERATURE)), limits=joints.status_limits)


def check_servos(bus: Bus, joints: JointMap, port_name: str) -> None:
    """Step 1: StartRefused naming every servo that is missing, of another model, faulted or already on."""
    probes = probe(bus, joints)
    problems = [f"id {p.dxl_id} ({p.joint}): {p.problem}" for p in probes if p.problem]
    on = [f"id {p.dxl_id} ({p.joint})" for p in probes if p.torque_enabled]
    if on:
        problems.append("torque already on at " + ", ".join(on) + " (another program drives the bus, or a run "
                        "crashed with the watchdog off); support the robot and run `weaver hardware torque-off`")
    if problems:
        raise StartRefused(f"refusing to start on {port_name}: " + "; ".join(problems))


def configure(bus: Bus, joints: JointMap, return_delay_us: int) -> None:
    """Step 2, torque off, verified writes (a dry run too: none of it moves a joint): status return
    level, watchdog cleared, return delay, position mode, servo-side position limits, indirect map."""
    mapping = b"".join(pr.le_bytes(a, 2) for a in indirect_map())
    per_servo: list[tuple[int, Callable[[int], bytes]]] = [
        (Addr.STATUS_RETURN_LEVEL, lambda k: bytes([2])),
        (Addr.BUS_WATCHDOG, lambda k: bytes([0])),
        (Addr.RETURN_DELAY_TIME, lambda k: bytes([return_delay_us // 2])),
        (Addr.OPERATING_MODE, lambda k: bytes([3])),
        (Addr.MAX_POSITION_LIMIT, lambda k: pr.le_bytes(int(joints.tick_high.ravel()[k]), 4)),
        (Addr.MIN_POSITION_LIMIT, lambda k: pr.le_bytes(int(joints.tick_low.ravel()[k]), 4)),
        (Addr.INDIRECT_ADDRESS_1, lambda k: mapping),
    ]
    problems = [f"id {dxl_id} address {int(addr)}" for addr, data in per_servo
                for k, dxl_id in enumerate(joints.ids) if not bus.write(dxl_id, addr, data(k))]
    if problems:
        raise StartRefused("configuration writes failed: " + ", ".join(problems[:6]))


def verify(bus: Bus, joints: JointMap, addr: Addr, size: int, expected, what: str) -> None:
    """Read ``addr`` back from every servo with one sync read; StartRefused on a mismatch."""
    values = bus.sync_read(addr, size, joints.ids)
    if values is None:
        raise StartRefused(f"could not read back {what}")
    wrong = [i for i, v in zip(joints.ids, expected, strict=True)
             if pr.to_signed(values[i], 8 * size) != pr.to_signed(int(v), 8 * size)]
    if wrong:
        raise StartRefused(f"{what} did not take on ids {wrong}")


def write_verified(bus: Bus, joints: JointMap, addr: Addr, size: int, values, what: str) -> None:
    """Sync write ``values`` (one per servo) and :func:`verify` them."""
    bus.sync_write(addr, size, joints.ids, values)
    verify(bus, joints, addr, size, values, what)
