"""Dynamixel Protocol 2.0 codec, control-table map and unit conversions (pure Python + numpy).

Used by the emulator to parse instruction packets and build status packets, and by the backend
to decode control-table bytes into SI units. Nothing here touches a serial port.

Packet layout (ROBOTIS e-manual, "DYNAMIXEL Protocol 2.0", instruction and status packets)::

    FF FF FD 00 | ID | LEN_L LEN_H | INST | params ... | CRC_L CRC_H

``LEN`` counts INST + params + 2 CRC bytes *after* byte stuffing; the CRC-16 (polynomial 0x8005,
initial 0, not reflected) runs over the stuffed header through params. Status packets carry INST
0x55 and an error byte as their first parameter.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum, IntFlag

import numpy as np

# The control table is a fact of the servo; the protocol's users read it through this module.
from weaver_sandbox.core.dynamixel import units
from weaver_sandbox.core.dynamixel.control_table import EEPROM_END, N_INDIRECT, SIZE, Addr  # noqa: F401

HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE
MAX_ID = 0xFC
CRC_POLY = 0x8005


class Instruction(IntEnum):
    """Protocol 2.0 instruction bytes."""

    PING = 0x01
    READ = 0x02
    WRITE = 0x03
    REBOOT = 0x08
    STATUS = 0x55
    SYNC_READ = 0x82
    SYNC_WRITE = 0x83
    BULK_READ = 0x92
    BULK_WRITE = 0x93


class StatusError(IntEnum):
    """Error numbers in bits 0..6 of a status packet's error byte."""

    NONE = 0
    RESULT_FAIL = 1
    INSTRUCTION = 2
    CRC = 3
    DATA_RANGE = 4
    DATA_LENGTH = 5
    DATA_LIMIT = 6
    ACCESS = 7


#: Bit 7 of a status packet's error byte: the servo has a Hardware Error Status bit set.
ALERT_BIT = 0x80


class HardwareError(IntFlag):
    """Bits of Hardware Error Status (address 70)."""

    INPUT_VOLTAGE = 1 << 0
    OVERHEATING = 1 << 2
    MOTOR_ENCODER = 1 << 3
    ELECTRICAL_SHOCK = 1 << 4
    OVERLOAD = 1 << 5


_HW_ERROR_TEXT = {
    HardwareError.INPUT_VOLTAGE: "input voltage out of range",
    HardwareError.OVERHEATING: "overheating",
    HardwareError.MOTOR_ENCODER: "motor encoder malfunction",
    HardwareError.ELECTRICAL_SHOCK: "electrical shock / insufficient power",
    HardwareError.OVERLOAD: "overload",
}


def decode_hardware_error(status: int) -> list[str]:
    """Human-readable names of the bits set in a Hardware Error Status byte (unknown bits by number)."""
    names = [text for bit, text in _HW_ERROR_TEXT.items() if status & bit]
    known = sum(int(bit) for bit in _HW_ERROR_TEXT)
    names += [f"unknown bit {b}" for b in range(8) if (status & ~known) & (1 << b)]
    return names


def to_signed(value, bits: int):
    """Two's complement: unsigned ``bits``-wide integers (scalar or array) to signed."""
    v = np.asarray(value, dtype=np.int64)
    half = 1 << (bits - 1)
    out = np.where(v >= half, v - (1 << bits), v)
    return int(out) if out.ndim == 0 else out


def to_unsigned(value, bits: int):
    """Inverse of :func:`to_signed`: signed integers to their ``bits``-wide unsigned encoding."""
    v = np.asarray(value, dtype=np.int64) & ((1 << bits) - 1)
    return int(v) if v.ndim == 0 else v


def le_bytes(value: int, size: int) -> bytes:
    """``value`` (signed or unsigned) as ``size`` little-endian bytes."""
    return (int(value) & ((1 << (8 * size)) - 1)).to_bytes(size, "little")


def le_int(data: bytes | bytearray, signed: bool = False) -> int:
    """Little-endian bytes to an integer."""
    return int.from_bytes(bytes(data), "little", signed=signed)


# --- CRC and stuffing ------------------------------------------------------------------------


def _crc_table() -> tuple[int, ...]:
    """The 256-entry table of the MSB-first CRC-16 with polynomial 0x8005."""
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ CRC_POLY) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return tuple(table)


_CRC_TABLE = _crc_table()


def crc16(data: bytes, crc: int = 0) -> int:
    """CRC-16 of Protocol 2.0 (poly 0x8005, init 0, not reflected); ``crc16(b"123456789") == 0xFEE8``."""
    for b in data:
        crc = ((crc << 8) ^ _CRC_TABLE[((crc >> 8) ^ b) & 0xFF]) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """Byte stuffing of INST + params: every ``FF FF FD`` gets an extra ``FD``."""
    out = bytearray()
    for b in body:
        out.append(b)
        if b == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    """Inverse of :func:`stuff`: drop the ``FD`` after every ``FF FF FD``."""
    out = bytearray()
    i = 0
    while i < len(body):
        b = body[i]
        out.append(b)
        if b == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF and i + 1 < len(body) \
                and body[i + 1] == 0xFD:
            i += 1
        i += 1
    return bytes(out)


# --- packets ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Packet:
    """One decoded packet: ``params`` are unstuffed; for a status packet ``error`` is its error byte."""

    dxl_id: int
    instruction: int
    params: bytes
    crc_ok: bool = True
    error: int = 0


def encode(dxl_id: int, instruction: int, params: bytes = b"") -> bytes:
    """A complete packet (header, stuffed body, CRC) for ``instruction`` with raw ``params``."""
    body = stuff(bytes([instruction]) + bytes(params))
    length = len(body) + 2
    head = HEADER + bytes([dxl_id, length & 0xFF, length >> 8])
    crc = crc16(head + body)
    return head + body + bytes([crc & 0xFF, crc >> 8])


def encode_status(dxl_id: int, error: int, params: bytes = b"") -> bytes:
    """A status packet (INST 0x55) from servo ``dxl_id`` with ``error`` byte and ``params``."""
    return encode(dxl_id, Instruction.STATUS, bytes([error]) + bytes(params))


class PacketParser:
    """Streaming decoder: :meth:`feed` bytes as they arrive, get the complete packets.

    Bytes before a header are skipped (line noise, partial packets). A packet whose CRC does not
    match is returned with ``crc_ok=False`` so a servo can answer with a CRC error.
    """

    def __init__(self, max_length: int = 1024) -> None:
        self._buf = bytearray()
        self._max_length = max_length

    def feed(self, data: bytes) -> list[Packet]:
        """Append ``data``; return every packet completed by it, in order."""
        self._buf += data
        packets: list[Packet] = []
        while True:
            packet = self._next()
            if packet is None:
                return packets
            packets.append(packet)

    def _next(self) -> Packet | None:
        start = self._buf.find(HEADER)
        if start < 0:
            del self._buf[: max(0, len(self._buf) - 3)]  # keep a possible partial header
            return None
        del self._buf[:start]
        if len(self._buf) < 7:
            return None
        length = self._buf[5] | (self._buf[6] << 8)
        if length < 3 or length > self._max_length:
            del self._buf[:1]  # not a real header; resynchronise
            return self._next()
        total = 7 + length
        if len(self._buf) < total:
            return None
        raw = bytes(self._buf[:total])
        del self._buf[:total]
        crc_ok = crc16(raw[:-2]) == (raw[-2] | (raw[-1] << 8))
        body = unstuff(raw[7:-2])
        inst = body[0]
        if inst == Instruction.STATUS and len(body) >= 2:
            return Packet(raw[4], inst, body[2:], crc_ok, body[1])
        return Packet(raw[4], inst, body[1:], crc_ok)


# --- joint <-> servo units -------------------------------------------------------------------


def rad_to_ticks(q_rad, direction, zero_offset_ticks):
    """Joint angle (rad) to Goal/Present Position ticks: ``2048 + zero_offset + direction * q / RAD_PER_TICK``.

    Rounded to the nearest integer tick; broadcasts.
    """
    q = np.asarray(q_rad, dtype=float)
    ticks = units.CENTER_TICKS + np.asarray(zero_offset_ticks) + np.asarray(direction) * q / units.RAD_PER_TICK
    return np.rint(ticks).astype(np.int64)


def ticks_to_rad(ticks, direction, zero_offset_ticks):
    """Present Position ticks (signed) to joint angle in rad; inverse of :func:`rad_to_ticks`."""
    t = np.asarray(ticks, dtype=float)
    return np.asarray(direction) * (t - units.CENTER_TICKS - np.asarray(zero_offset_ticks)) * units.RAD_PER_TICK
