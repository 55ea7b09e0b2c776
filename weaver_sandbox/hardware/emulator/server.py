"""``ServoBusEmulator``: a chain of emulated Dynamixel MX servos behind a pseudo-terminal.

It opens a pty pair, hands out the slave path (``emulator.port``) to any serial client --
dynamixel-sdk's ``PortHandler`` included -- and answers on the master side from a background
thread with a :class:`~weaver_sandbox.hardware.emulator.chain.ServoBus`. Every Goal Position
write that arrives (accepted or refused) is recorded; see :meth:`ServoBusEmulator.goal_log`.
"""

from __future__ import annotations

import os
import select
import threading
import time
import tty

import numpy as np

from weaver_sandbox.core import paper
from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.emulator.chain import ServoBus, _ActiveFault, _Reply
from weaver_sandbox.hardware.emulator.faults import Fault
from weaver_sandbox.hardware.emulator.plant import FirstOrderPlant, Plant
from weaver_sandbox.hardware.emulator.servo import EmulatedServo, GoalWrite, ServoSetup, ServoSnapshot

#: Largest read from the pseudo-terminal at once, bytes.
READ_CHUNK_BYTES = 4096
#: The bus advances its servos at least this often (s), also without traffic (bus watchdog).
IDLE_ADVANCE_S = 0.01


class ServoBusEmulator:
    """A :class:`ServoBus` behind a pseudo-terminal, served by a background thread.

    Use as a context manager (``with ServoBusEmulator(setups) as emu: PortHandler(emu.port)``) or
    call :meth:`start` / :meth:`stop`. ``supply_v`` is the emulated bus voltage (V); ``seed`` seeds
    the generator behind probabilistic faults. Thread-safe: tests may inject faults and take
    snapshots while a client talks to the bus.
    """

    def __init__(self, servos: list[ServoSetup], supply_v: float = paper.SUPPLY_VOLTAGE_V, seed: int = 0,
                 plant: Plant | None = None) -> None:
        ids = [s.dxl_id for s in servos]
        if len(set(ids)) != len(ids) or not all(0 <= i <= pr.MAX_ID for i in ids):
            raise ValueError(f"servo IDs must be unique and in 0..{pr.MAX_ID}: {ids}")
        self._t0 = time.monotonic()
        self._bus = ServoBus({s.dxl_id: EmulatedServo(s, supply_v, 0.0) for s in servos}, np.random.default_rng(seed),
                             plant if plant is not None else FirstOrderPlant())
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._master = self._slave = -1
        self.port = ""
        self.packets_received = 0
        #: One line saying what is emulated (the CLI prints it).
        self.description = f"{len(servos)} unloaded servos"

    @classmethod
    def from_config(cls, config, initial_q_rad=None, **kwargs) -> ServoBusEmulator:
        """Emulate the 30 servos of a :class:`~weaver_sandbox.hardware.config.HardwareConfig`.

        ``initial_q_rad``: (6, 5) joint angles (rad) the servos stand at on power-up (default 0).
        """
        q = np.zeros((6, 5)) if initial_q_rad is None else np.asarray(initial_q_rad, dtype=float)
        ticks = pr.rad_to_ticks(q, config.direction_array(), config.zero_offset_array())
        ids, specs = config.id_array(), config.servo_spec_array()
        setups = [ServoSetup(int(ids[leg, j]), specs[leg][j], int(ticks[leg, j])) for leg in range(6) for j in range(5)]
        return cls(setups, **kwargs)

    def wall(self) -> float:
        """Wall time (s since construction): the bus itself (reply delays) runs on it."""
        return time.monotonic() - self._t0

    def now(self) -> float:
        """Emulator time (s): the plant's clock (wall time for the first-order plant, simulated time for a sim)."""
        return self._bus.plant.now(self.wall())

    # -- life cycle -----------------------------------------------------------------------------
    def start(self) -> ServoBusEmulator:
        """Open the pty and start answering; ``self.port`` is the slave path to open."""
        if self._thread is not None:
            return self
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.port = os.ttyname(self._slave)
        self._stop.clear()
        self._thread = threading.Thread(target=self._serve, name="dxl-emulator", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the thread and close the pty (idempotent)."""
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join(timeout=2.0)
        self._thread = None
        for fd in (self._master, self._slave):
            os.close(fd)
        self._master = self._slave = -1

    def __enter__(self) -> ServoBusEmulator:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _serve(self) -> None:
        parser = pr.PacketParser()
        last_advance = -1.0
        outbox: list[tuple[float, bytes]] = []  # (due wall time, status packet), in bus order
        while not self._stop.is_set():
            wait = IDLE_ADVANCE_S / 2 if not outbox else max(0.0, min(IDLE_ADVANCE_S / 2, outbox[0][0] - self.wall()))
            readable, _, _ = select.select([self._master], [], [], wait)
            data = self._read_master() if readable else b""
            packets = parser.feed(data) if data else []
            with self._lock:
                t_s = self._bus.plant.now(self.wall())
                replies = []
                if packets or t_s - last_advance >= IDLE_ADVANCE_S:
                    self._bus.advance(t_s)
                    replies = self._handle(packets, t_s)
                    t_s = self._bus.plant.now(self.wall())
                    if packets:
                        self._bus.plant.heard(t_s)
                    self.packets_received += len(packets)
                    last_advance = t_s
            self._schedule(outbox, replies, self.wall())
            self._flush_due(outbox)
            if not outbox:  # answer first, then let the plant work (one simulation step at most)
                with self._lock:
                    self._bus.plant.pace(self.wall())

    def _handle(self, packets: list[pr.Packet], t_s: float) -> list[_Reply]:
        """Answer ``packets`` in order; a plant that advances on a packet (lockstep) does so before the
        next one is handled, and the servos' present values follow it at once."""
        replies: list[_Reply] = []
        plant = self._bus.plant
        for p in packets:
            replies += self._bus.handle(p, t_s)
            if plant.received(p, self.wall()):
                t_s = plant.now(self.wall())
                self._bus.advance(t_s)
        return replies

    @staticmethod
    def _schedule(outbox: list[tuple[float, bytes]], replies: list[_Reply], t_s: float) -> None:
        """Queue status packets one after the other on the bus, each after its servo's delay."""
        due = max(t_s, outbox[-1][0]) if outbox else t_s
        for r in replies:
            due += r.delay_s
            outbox.append((due, r.data))

    def _flush_due(self, outbox: list[tuple[float, bytes]]) -> None:
        """Send every queued status packet whose time has come (the thread never sleeps on a reply)."""
        now, ready = self.wall(), bytearray()
        while outbox and outbox[0][0] <= now:
            ready += outbox.pop(0)[1]
        self._write_master(bytes(ready))

    def _read_master(self) -> bytes:
        try:
            return os.read(self._master, READ_CHUNK_BYTES)
        except (BlockingIOError, OSError):
            return b""

    def _write_master(self, data: bytes) -> None:
        """Write to the bus; bytes nobody reads are dropped like on a real line."""
        try:
            if data:
                os.write(self._master, data)
        except (BlockingIOError, OSError):
            pass

    # -- test and tutorial API ------------------------------------------------------------------
    def inject(self, fault: Fault) -> None:
        """Add ``fault``; it acts ``fault.after_s`` from now."""
        with self._lock:
            self._bus.faults.append(_ActiveFault(fault, self.now()))

    def clear_faults(self) -> None:
        """Remove every injected fault (Hardware Error Status bits already latched stay until REBOOT)."""
        with self._lock:
            self._bus.faults.clear()

    def goal_log(self) -> list[GoalWrite]:
        """Every Goal Position write received so far, accepted or refused, in arrival order."""
        with self._lock:
            return [GoalWrite(*g) for g in self._bus.goals]

    def snapshot(self) -> dict[int, ServoSnapshot]:
        """The present state of every servo (including ones injected as missing), by ID."""
        with self._lock:
            self._bus.advance(self.now())
            return {i: s.snapshot() for i, s in self._bus.servos.items()}

    def set_supply_voltage(self, volts: float) -> None:
        """Change the emulated supply voltage (V) of every servo."""
        with self._lock:
            for s in self._bus.servos.values():
                s.supply_v = volts
