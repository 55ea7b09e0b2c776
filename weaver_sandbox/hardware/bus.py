"""The bus layer under the adapter: the per-tick indirect layout, the port and the retried SDK exchanges.

:class:`BusPort` is dynamixel-sdk's ``PortHandler`` with a per-port latency timer; :class:`Bus`
wraps one port and one Protocol 2.0 ``PacketHandler`` with retried, bounded primitives (sync
write, verified write, read, ping, sync read of one item, drain after a failure). Nothing here
knows about joints; :mod:`weaver_sandbox.hardware.joints` maps servos to joints.

A serial error of the port itself (``OSError`` / ``SerialException``: USB adapter unplugged, a
pty whose other end died) is raised as :class:`PortLost` from every primitive, so the adapter can
tell a dead port from a servo that does not answer.
"""

from __future__ import annotations

import select
import termios
import time
from collections.abc import Callable
from contextlib import contextmanager

import dynamixel_sdk as sdk
import serial

from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.protocol import Addr
from weaver_sandbox.hardware.safety import CommunicationLost, SafetyStop, StartRefused, contains_unstuffed_header

#: What the per-tick sync read gathers through indirect addresses, in order: (address, bytes).
TICK_LAYOUT: tuple[tuple[Addr, int], ...] = (
    (Addr.TORQUE_ENABLE, 1),
    (Addr.HARDWARE_ERROR_STATUS, 1),
    (Addr.BUS_WATCHDOG, 1),
    (Addr.PRESENT_CURRENT, 2),
    (Addr.PRESENT_POSITION, 4),
    (Addr.PRESENT_INPUT_VOLTAGE, 2),
    (Addr.PRESENT_TEMPERATURE, 1),
)
TICK_BLOCK_BYTES = sum(size for _, size in TICK_LAYOUT)


def tick_offsets() -> dict[Addr, int]:
    """Offset of each :data:`TICK_LAYOUT` item inside the indirect data block."""
    offsets, k = {}, 0
    for addr, size in TICK_LAYOUT:
        offsets[addr] = k
        k += size
    return offsets


def indirect_map() -> list[int]:
    """The physical address behind each indirect slot 0.. (one per byte of :data:`TICK_LAYOUT`)."""
    return [addr + b for addr, size in TICK_LAYOUT for b in range(size)]


class PortLost(CommunicationLost):
    """The serial port itself failed (EIO, unplugged adapter, closed pty): nothing more can be sent."""


class BusPort(sdk.PortHandler):
    """dynamixel-sdk's PortHandler with a per-port latency timer and a short blocking read.

    The SDK's ``LATENCY_TIMER`` is a module constant; here it is ``latency_timer_ms`` (ms) of this
    port. A read waits for its bytes in the kernel until the packet's deadline (see :meth:`readPort`)
    and then blocks at most ``read_poll_s`` (s) more, instead of spinning, which frees the CPU (and
    the GIL, for an emulator in the same process) while a status packet is on its way.
    """

    def __init__(self, port_name: str, latency_timer_ms: float, read_poll_s: float = 0.001) -> None:
        super().__init__(port_name)
        self.latency_timer_ms = latency_timer_ms
        self.read_poll_s = read_poll_s
        #: Floor of every packet timeout (ms); raised by :meth:`Bus.patient` for start-up and shutdown.
        self.min_timeout_ms = 0.0

    def setupPort(self, cflag_baud):  # noqa: N802 -- SDK name
        ok = super().setupPort(cflag_baud)
        self.ser.timeout = self.read_poll_s
        return ok

    def setPacketTimeout(self, packet_length):  # noqa: N802 -- SDK name
        self.packet_start_time = self.getCurrentTime()
        self.packet_timeout = max(self.tx_time_per_byte * packet_length + 2.0 * self.latency_timer_ms + 2.0,
                                  self.min_timeout_ms)

    def readPort(self, length):  # noqa: N802 -- SDK name
        """Up to ``length`` bytes. While fewer are waiting, first wait in one ``select`` (GIL released)
        until more arrive or the packet's deadline (start + timeout, ms) passes, instead of the SDK's
        loop of reads that each block ``read_poll_s``: that loop took and dropped the GIL every
        millisecond, and on a loaded host an emulator thread in the same process then lost every race
        for it (up to 0.8 s without one packet answered; D-094)."""
        left_s = (self.packet_start_time + self.packet_timeout - self.getCurrentTime()) * 1e-3
        if left_s > 0 and self.ser.in_waiting < length:
            select.select([self.ser.fileno()], [], [], left_s)
        return super().readPort(length)


def open_port(name: str, baud_rate: int, latency_timer_ms: float, read_poll_s: float = 0.001) -> BusPort:
    """Open ``name`` at ``baud_rate``; :class:`StartRefused` with the reason if that fails."""
    port = BusPort(name, latency_timer_ms, read_poll_s)
    try:
        ok = port.openPort() and port.setBaudRate(baud_rate)
    except Exception as exc:  # pyserial raises SerialException / OSError subclasses
        raise StartRefused(f"cannot open {name}: {exc}") from None
    if not ok:
        raise StartRefused(f"cannot open {name} at {baud_rate} baud")
    return port


#: What pyserial raises when the device goes away mid-call (termios EIO, "device reports readiness to
#: read but returned no data", a port closed under the SDK: ``None`` has no ``read``).
_PORT_ERRORS = (OSError, serial.SerialException, termios.error, AttributeError)


#: Packet timeout floor (ms) of :meth:`Bus.patient` exchanges: a healthy servo answers within a
#: millisecond, so this costs time only for a servo that does not answer (4 attempts ~0.45 s; a bus
#: without power is refused after ~14 s). Start-ups refused with two CPU-bound processes on 2 cores:
#: 16 % at 50 ms, 6 % at 100 ms, 2 % at 200 ms (D-093).
PATIENT_TIMEOUT_MS = 100.0


class Bus:
    """One open port and its packet handler, with retried primitives (``retries`` extra attempts each).

    ``clock`` (s, monotonic) and ``sleep`` are injectable for tests.
    """

    def __init__(self, port: BusPort, retries: int, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.port = port
        self.packets = sdk.PacketHandler(2.0)
        self.retries = retries
        self._clock, self._sleep = clock, sleep
        self.lost: str | None = None

    def call(self, fn: Callable, *args):
        """Run one SDK call; a serial error marks the port lost and raises :class:`PortLost`."""
        if self.lost is not None:
            raise PortLost(f"serial port lost: {self.lost}")
        try:
            return fn(*args)
        except _PORT_ERRORS as exc:
            self.lost = f"{type(exc).__name__}: {exc}"
            raise PortLost(f"serial port lost: {self.lost}") from None

    @contextmanager
    def patient(self, retries: int, min_timeout_ms: float = PATIENT_TIMEOUT_MS):
        """At least ``retries`` retries per exchange inside the block, each waiting at least
        ``min_timeout_ms`` for its status packet (start-up is not time-critical: a loaded host or a slow
        emulator must not make a healthy servo look missing; more tries of a timeout the host misses
        every time would not help)."""
        saved = self.retries, self.port.min_timeout_ms
        self.retries, self.port.min_timeout_ms = max(self.retries, retries), max(saved[1], min_timeout_ms)
        try:
            yield self
        finally:
            self.retries, self.port.min_timeout_ms = saved

    def sync_write(self, addr: int, size: int, ids: list[int], values) -> bool:
        """One GroupSyncWrite of ``values`` (one per id), retried on TX failure."""
        writer = sdk.GroupSyncWrite(self.port, self.packets, int(addr), size)
        payload = bytearray(pr.le_bytes(int(addr), 2) + pr.le_bytes(size, 2))
        for dxl_id, v in zip(ids, values, strict=True):
            data = pr.le_bytes(int(v), size)
            writer.addParam(dxl_id, list(data))
            payload += bytes([dxl_id]) + data
        if contains_unstuffed_header(bytes(payload)):
            raise SafetyStop(f"refusing to send a packet containing FF FF FD (address {int(addr)})")
        for _ in range(1 + self.retries):
            if self.call(writer.txPacket) == sdk.COMM_SUCCESS:
                return True
        return False

    def write(self, dxl_id: int, addr: int, data: bytes) -> bool:
        """One verified WRITE of ``data`` at ``addr`` (status packet checked), retried."""
        if contains_unstuffed_header(bytes([dxl_id]) + pr.le_bytes(int(addr), 2) + data):
            raise SafetyStop(f"refusing to send a packet containing FF FF FD (address {int(addr)})")
        for _ in range(1 + self.retries):
            result, error = self.call(self.packets.writeTxRx, self.port, dxl_id, int(addr), len(data), list(data))
            if result == sdk.COMM_SUCCESS and (error & 0x7F) == 0:
                return True
            self.drain()
        return False

    def read(self, dxl_id: int, addr: int, size: int) -> bytes | None:
        """One READ of ``size`` bytes at ``addr``, retried; None if no clean answer."""
        for _ in range(1 + self.retries):
            data, result, error = self.call(self.packets.readTxRx, self.port, dxl_id, int(addr), size)
            if result == sdk.COMM_SUCCESS and (error & 0x7F) == 0 and len(data) == size:
                return bytes(data)
            self.drain()
        return None

    def ping(self, dxl_id: int) -> tuple[int | None, str]:
        """PING, retried: (model number or None, the SDK's text for the last failure)."""
        why = ""
        for _ in range(1 + self.retries):
            model, result, _ = self.call(self.packets.ping, self.port, dxl_id)
            if result == sdk.COMM_SUCCESS:
                return int(model), ""
            why = self.packets.getTxRxResult(result)
            self.drain()
        return None, why

    def sync_read(self, addr: int, size: int, ids: list[int], attempts: int | None = None) -> dict[int, int] | None:
        """One GroupSyncRead of one item from every id (``attempts``, default 1 + retries): id -> unsigned value."""
        reader = self.reader(addr, size, ids)
        for _ in range(1 + self.retries if attempts is None else attempts):
            if self.call(reader.txRxPacket) == sdk.COMM_SUCCESS:
                return {i: reader.getData(i, int(addr), size) for i in ids}
        return None

    def reader(self, addr: int, size: int, ids: list[int]) -> sdk.GroupSyncRead:
        """A GroupSyncRead of ``size`` bytes at ``addr`` from ``ids``."""
        reader = sdk.GroupSyncRead(self.port, self.packets, int(addr), size)
        for dxl_id in ids:
            reader.addParam(dxl_id)
        return reader

    def drain(self) -> None:
        """After a failed exchange: discard bytes until the line has been quiet for one latency period
        (at most 4 periods + 50 ms), so a late status packet is not taken for the answer to the retry --
        the SDK matches status packets by ID only."""
        self.port.is_using = False
        quiet_s = self.port.latency_timer_ms * 1e-3
        start = last_byte = self._clock()
        while self._clock() - last_byte < quiet_s and self._clock() - start < 4 * quiet_s + 0.05:
            if self.call(self.port.getBytesAvailable):
                self.call(self.port.readPort, self.port.getBytesAvailable())
                last_byte = self._clock()
            else:
                self._sleep(min(quiet_s / 4, 0.001))
        self.call(self.port.clearPort)

    def close(self) -> None:
        """Close the port (errors of an already dead port ignored)."""
        self.port.is_using = False
        try:
            self.port.closePort()
        except _PORT_ERRORS:
            pass


def read_tick_block(bus: Bus, reader: sdk.GroupSyncRead, ids, label: Callable[[int], str],
                    comm_log: list[str]) -> tuple[dict[int, bytes] | None, int]:
    """The per-tick sync read with the bus's retries: (servo id -> TICK_BLOCK_BYTES bytes, or None when
    every attempt failed; the failed attempts). Each failure's reason and first silent servo (the SDK
    stops at it; ``label`` names it) is appended to ``comm_log``, and the port is drained before the retry."""
    failed = 0
    for _ in range(1 + bus.retries):
        result = bus.call(reader.txRxPacket)
        if result == sdk.COMM_SUCCESS:
            block = {i: bytes(reader.data_dict[i]) for i in ids}
            if all(len(v) == TICK_BLOCK_BYTES for v in block.values()):
                return block, failed
        silent = next((label(i) for i in ids if len(reader.data_dict.get(i) or []) != TICK_BLOCK_BYTES),
                      "unknown servo")
        comm_log.append(f"sync read: {bus.packets.getTxRxResult(result)} at {silent}")
        failed += 1
        bus.drain()
    return None, failed
