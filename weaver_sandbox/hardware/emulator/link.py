"""The side channel of a physics-backed bus: simulated time and the simulated IMU, shared through a file.

A real Weaver has an IMU beside its servo bus, and time is wall time. A simulation behind the bus
has both in the simulation: the emulator writes them into a small memory-mapped file (eight
float64: simulated time s, wall time s, roll rad, pitch rad, body rate x y z rad/s, real-time
factor) and any process reads them -- :class:`LinkImu` as the adapter's IMU plug-in (config
``imu: {plugin: "weaver_sandbox.hardware.emulator.link:LinkImu", options: {path: ...}}``),
:class:`LinkClock` as the adapter's clock when the simulation cannot keep up with real time
(the whole loop then runs in slow motion instead of the servos lagging).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from weaver_sandbox.hardware.imu import ImuReading

SIM_T, WALL_T, ROLL, PITCH, RATE_X, RATE_Y, RATE_Z, RTF = range(8)
N_FIELDS = 8
#: Simulated times this close (s) count as reached (float sums of the tick period).
TIME_TOLERANCE_S = 1e-9


class LinkWriter:
    """The emulator's end: creates the file and publishes each simulation step."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._data = np.memmap(self.path, dtype=np.float64, mode="w+", shape=(N_FIELDS,))

    def publish(self, sim_t_s: float, wall_t_s: float, roll_rad: float, pitch_rad: float, rate_rad_s,
                real_time_factor: float) -> None:
        """Write one sample (the time last, so a reader that sees the new time sees the new IMU)."""
        d = self._data
        d[ROLL], d[PITCH] = roll_rad, pitch_rad
        d[RATE_X:RATE_Z + 1] = rate_rad_s
        d[WALL_T], d[RTF] = wall_t_s, real_time_factor
        d[SIM_T] = sim_t_s


class LinkReader:
    """A reader of a link file written by :class:`LinkWriter`."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._data = np.memmap(self.path, dtype=np.float64, mode="r", shape=(N_FIELDS,))

    def sim_time_s(self) -> float:
        return float(self._data[SIM_T])

    def real_time_factor(self) -> float:
        return float(self._data[RTF])

    def imu(self) -> ImuReading:
        d = np.array(self._data)
        return ImuReading(float(d[ROLL]), float(d[PITCH]), d[RATE_X:RATE_Z + 1].copy())


class LinkImu:
    """The IMU plug-in: the simulated IMU of a physics-backed bus (``path``: the link file)."""

    def __init__(self, path: str) -> None:
        self._reader = LinkReader(path)

    def read(self) -> ImuReading:
        return self._reader.imu()


class LinkClock:
    """Simulated time as a clock (s) and a sleep that waits for it; never blocks longer than
    ``stall_s`` of wall time when the simulation stops advancing (emulator gone or paused)."""

    def __init__(self, path: str | Path, stall_s: float = 1.0) -> None:
        self._reader = LinkReader(path)
        self.stall_s = stall_s

    def __call__(self) -> float:
        return self._reader.sim_time_s()

    def sleep(self, duration_s: float) -> None:
        """Wait until simulated time reached now + ``duration_s`` (within 1 ns: a tick schedule summed in
        floats meets a lockstep plant's ``steps * dt`` exactly, not an ulp short)."""
        target = self() + duration_s - TIME_TOLERANCE_S
        last, last_wall = self(), time.monotonic()
        while (now := self()) < target:
            if now != last:
                last, last_wall = now, time.monotonic()
            elif time.monotonic() - last_wall > self.stall_s:
                return
            time.sleep(0.0005)


class LockstepWait:
    """The adapter's tick wait against a lockstep bus (``emulate --physics --pacing lockstep``): returns
    once the simulated time published in the link file has moved on from where the previous call left
    it -- the plant has run the one step of the goals just written -- so the next sync read sees that
    step. Waits at most ``stall_s`` of wall time (emulator gone, write lost), then returns anyway."""

    def __init__(self, path: str | Path, stall_s: float = 1.0, poll_s: float = 0.0002) -> None:
        self._reader = LinkReader(path)
        self.stall_s, self.poll_s = stall_s, poll_s
        self._seen = self._reader.sim_time_s()
        #: Calls that returned because of ``stall_s`` (the plant did not step).
        self.stalls = 0

    def __call__(self) -> None:
        end = time.monotonic() + self.stall_s
        while (now := self._reader.sim_time_s()) == self._seen:
            if time.monotonic() > end:
                self.stalls += 1
                return
            time.sleep(self.poll_s)
        self._seen = now
