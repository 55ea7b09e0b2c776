"""The emulated bus: servos and faults answering decoded Protocol 2.0 instruction packets (no I/O, no threads).

PING (unicast and broadcast), READ, WRITE, REBOOT, SYNC_READ, SYNC_WRITE, BULK_READ, BULK_WRITE;
status packets with error numbers and the alert bit; Status Return Level and Return Delay Time
honoured; injected faults (missing servo, no reply, corrupted CRC, slow replies) applied.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.emulator.faults import Fault, FaultKind
from weaver_sandbox.hardware.emulator.plant import FirstOrderPlant, Plant
from weaver_sandbox.hardware.emulator.servo import EmulatedServo
from weaver_sandbox.hardware.protocol import Addr, Instruction, StatusError


@dataclass
class _ActiveFault:
    fault: Fault
    since_s: float


@dataclass
class _Reply:
    delay_s: float
    data: bytes


@dataclass
class ServoBus:
    """The servos and faults of one bus, answering decoded instruction packets (no I/O, no threads)."""

    servos: dict[int, EmulatedServo]
    rng: np.random.Generator
    plant: Plant = field(default_factory=FirstOrderPlant)
    faults: list[_ActiveFault] = field(default_factory=list)
    goals: list[tuple] = field(default_factory=list)  #: GoalWrite fields as plain tuples (servo.write)

    def active(self, servo_id: int, t_s: float) -> dict[FaultKind, float]:
        """The faults acting on ``servo_id`` at time ``t_s``, kind -> amount (hw_error bits OR-ed)."""
        out: dict[FaultKind, float] = {}
        for f in self.faults:
            if f.fault.servo_id in (None, servo_id) and t_s - f.since_s >= f.fault.after_s:
                if f.fault.kind is FaultKind.HW_ERROR and FaultKind.HW_ERROR in out:
                    out[FaultKind.HW_ERROR] = float(int(out[FaultKind.HW_ERROR]) | int(f.fault.amount))
                else:
                    out[f.fault.kind] = f.fault.amount
        return out

    def present(self, t_s: float) -> list[EmulatedServo]:
        """Servos on the bus (not injected as missing), in ID order."""
        return [s for i, s in sorted(self.servos.items()) if FaultKind.MISSING not in self.active(i, t_s)]

    def advance(self, t_s: float) -> None:
        """Move every servo to emulator time ``t_s`` (the plant), then heat, watchdog, errors, table."""
        self.plant.advance(self.servos, t_s)
        for i, s in self.servos.items():
            s.settle(t_s, self.active(i, t_s))

    def handle(self, packet: pr.Packet, t_s: float) -> list[_Reply]:
        """Execute one instruction packet; the status packets to send, in order."""
        on_bus = {s.dxl_id: s for s in self.present(t_s)}
        broadcast = packet.dxl_id == pr.BROADCAST_ID
        if not packet.crc_ok:
            target = on_bus.get(packet.dxl_id)
            return [] if target is None else self._status(target, StatusError.CRC, b"", t_s, packet.instruction)
        if not broadcast and packet.dxl_id not in on_bus:
            return []
        handler = _HANDLERS.get(packet.instruction)
        if handler is None:
            if broadcast:
                return []
            return self._status(on_bus[packet.dxl_id], StatusError.INSTRUCTION, b"", t_s, packet.instruction)
        try:
            return handler(self, packet, on_bus, t_s)
        except (IndexError, ValueError):
            if broadcast:
                return []
            return self._status(on_bus[packet.dxl_id], StatusError.DATA_LENGTH, b"", t_s, packet.instruction)

    def _touch(self, servos, t_s: float) -> None:
        for s in servos:
            s.last_contact_s = t_s

    def _status(self, servo: EmulatedServo, error: int, params: bytes, t_s: float, inst: int) -> list[_Reply]:
        """The status packet of ``servo``, subject to Status Return Level and injected faults."""
        # e-manual, Status Return Level(68): 0 answers PING only, 1 also READ, 2 every instruction;
        # Return Delay Time(9) delays the answer by 2 us per unit
        level = servo.table[Addr.STATUS_RETURN_LEVEL]
        reads = (Instruction.PING, Instruction.READ, Instruction.SYNC_READ, Instruction.BULK_READ)
        if inst != Instruction.PING and (level == 0 or (level == 1 and inst not in reads)):
            return []
        faults = self.active(servo.dxl_id, t_s)
        if FaultKind.NO_REPLY in faults and self.rng.random() < faults[FaultKind.NO_REPLY]:
            return []
        if servo.table[Addr.HARDWARE_ERROR_STATUS]:
            error |= pr.ALERT_BIT
        data = pr.encode_status(servo.dxl_id, error, params)
        if FaultKind.CORRUPT_CRC in faults and self.rng.random() < faults[FaultKind.CORRUPT_CRC]:
            data = data[:-2] + bytes([data[-2] ^ 0x5A, data[-1] ^ 0xA5])
        delay = servo.table[Addr.RETURN_DELAY_TIME] * 2e-6 + faults.get(FaultKind.SLOW, 0.0) * 1e-3
        return [_Reply(delay, data)]

    # -- instructions ---------------------------------------------------------------------------
    def _ping(self, p: pr.Packet, on_bus, t_s: float) -> list[_Reply]:
        targets = list(on_bus.values()) if p.dxl_id == pr.BROADCAST_ID else [on_bus[p.dxl_id]]
        self._touch(targets, t_s)
        out = []
        for s in targets:
            params = pr.le_bytes(s.get(Addr.MODEL_NUMBER), 2) + bytes([s.table[Addr.FIRMWARE_VERSION]])
            out += self._status(s, StatusError.NONE, params, t_s, p.instruction)
        return out

    def _read(self, p: pr.Packet, on_bus, t_s: float) -> list[_Reply]:
        if p.dxl_id == pr.BROADCAST_ID:
            return []
        s = on_bus[p.dxl_id]
        self._touch([s], t_s)
        addr, length = pr.le_int(p.params[0:2]), pr.le_int(p.params[2:4])
        if len(p.params) != 4:
            raise ValueError("READ takes 4 parameter bytes")
        error, data = s.read(addr, length)
        return self._status(s, error, data, t_s, p.instruction)

    def _write(self, p: pr.Packet, on_bus, t_s: float) -> list[_Reply]:
        if len(p.params) < 3:
            raise ValueError("WRITE needs an address and data")
        targets = list(on_bus.values()) if p.dxl_id == pr.BROADCAST_ID else [on_bus[p.dxl_id]]
        self._touch(targets, t_s)
        out = []
        for s in targets:
            error = s.write(pr.le_int(p.params[0:2]), p.params[2:], t_s, self.goals)
            if p.dxl_id != pr.BROADCAST_ID:
                out += self._status(s, error, b"", t_s, p.instruction)
        return out

    def _reboot(self, p: pr.Packet, on_bus, t_s: float) -> list[_Reply]:
        targets = list(on_bus.values()) if p.dxl_id == pr.BROADCAST_ID else [on_bus[p.dxl_id]]
        self._touch(targets, t_s)
        out = []
        for s in targets:
            s.reboot()
            if p.dxl_id != pr.BROADCAST_ID:
                out += self._status(s, StatusError.NONE, b"", t_s, p.instruction)
        return out

    def _sync_read(self, p: pr.Packet, on_bus, t_s: float) -> list[_Reply]:
        addr, length = pr.le_int(p.params[0:2]), pr.le_int(p.params[2:4])
        targets = [on_bus[i] for i in p.params[4:] if i in on_bus]
        self._touch(targets, t_s)
        out = []
        for s in targets:
            error, data = s.read(addr, length)
            out += self._status(s, error, data, t_s, p.instruction)
        return out

    def _sync_write(self, p: pr.Packet, on_bus, t_s: float) -> list[_Reply]:
        addr, length = pr.le_int(p.params[0:2]), pr.le_int(p.params[2:4])
        body = p.params[4:]
        if length == 0 or len(body) % (length + 1):
            raise ValueError("SYNC_WRITE body is not a whole number of (ID, data) blocks")
        for k in range(0, len(body), length + 1):
            s = on_bus.get(body[k])
            if s is not None:
                self._touch([s], t_s)
                s.write(addr, body[k + 1: k + 1 + length], t_s, self.goals)
        return []

    def _bulk_read(self, p: pr.Packet, on_bus, t_s: float) -> list[_Reply]:
        if len(p.params) % 5:
            raise ValueError("BULK_READ body is not a whole number of 5-byte blocks")
        out = []
        for k in range(0, len(p.params), 5):
            s = on_bus.get(p.params[k])
            if s is None:
                continue
            self._touch([s], t_s)
            error, data = s.read(pr.le_int(p.params[k + 1: k + 3]), pr.le_int(p.params[k + 3: k + 5]))
            out += self._status(s, error, data, t_s, p.instruction)
        return out

    def _bulk_write(self, p: pr.Packet, on_bus, t_s: float) -> list[_Reply]:
        k = 0
        while k < len(p.params):
            dxl_id, addr, length = p.params[k], pr.le_int(p.params[k + 1: k + 3]), pr.le_int(p.params[k + 3: k + 5])
            data = p.params[k + 5: k + 5 + length]
            if len(data) != length:
                raise ValueError("BULK_WRITE block shorter than its length")
            s = on_bus.get(dxl_id)
            if s is not None:
                self._touch([s], t_s)
                s.write(addr, data, t_s, self.goals)
            k += 5 + length
        return []


#: Instruction code -> its handler (a packet may carry any code; unknown ones have none).
_HANDLERS: dict[int, Callable[[ServoBus, pr.Packet, Any, float], list[_Reply]]] = {
    Instruction.PING: ServoBus._ping, Instruction.READ: ServoBus._read, Instruction.WRITE: ServoBus._write,
    Instruction.REBOOT: ServoBus._reboot, Instruction.SYNC_READ: ServoBus._sync_read,
    Instruction.SYNC_WRITE: ServoBus._sync_write, Instruction.BULK_READ: ServoBus._bulk_read,
    Instruction.BULK_WRITE: ServoBus._bulk_write,
}
