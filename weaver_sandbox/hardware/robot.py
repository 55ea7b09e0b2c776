"""``DynamixelRobot``: :class:`weaver_sandbox.core.interface.RobotInterface` on 30 Dynamixel servos.

Protocol 2.0 through dynamixel-sdk (:mod:`weaver_sandbox.hardware.bus`). Per control tick exactly
one ``GroupSyncRead`` (torque enable, hardware error status, bus watchdog, present current,
position, input voltage, temperature, gathered into 12 bytes by indirect addresses -- the SDK's
group reads drop each servo's error byte, so address 70 is read as data) and one
``GroupSyncWrite`` of goal positions.

Life cycle (:meth:`DynamixelRobot.open`, or ``with DynamixelRobot(cfg) as robot``): the checks and
configuration of :mod:`weaver_sandbox.hardware.startup`; then read positions, refuse if a joint is
outside its limits; write goal = present position and read it back; set the bus watchdog; enable
torque and read it back -- no jump.

Every tick: goals through :func:`~weaver_sandbox.hardware.safety.guard_goal` (finite, inside the
limits, rate-limited), reads retried and tolerated for ``comm_failure_window_s``, status checked
(:func:`~weaver_sandbox.hardware.safety.check_status`). Any stop puts the servos in the configured
safe state (``hold``: goal = present position, kept up by :meth:`hold`; ``torque_off``) and raises
a :class:`~weaver_sandbox.hardware.safety.SafetyStop`; :meth:`close` always switches torque off.

After :meth:`open` the servos' bus watchdog runs: tick (or :meth:`hold`) at least every
``bus_watchdog_ms``, or the servos stop where they are with torque on and refuse goals (MX 2.0
firmware, e-manual Bus Watchdog(98)); the next read sees Bus Watchdog = -1 and stops the run.
``dry_run=True`` does the checks, the configuration and the first read,
never enables torque and never writes goals; it records what would be sent.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import NoReturn

import dynamixel_sdk as sdk
import numpy as np

from weaver_sandbox.core.interface import Observation
from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware import startup
from weaver_sandbox.hardware.bus import TICK_BLOCK_BYTES, Bus, PortLost, open_port, read_tick_block
from weaver_sandbox.hardware.config import HardwareConfig
from weaver_sandbox.hardware.imu import ImuSource, load_imu
from weaver_sandbox.hardware.joints import BusStatus, JointMap, decode_block
from weaver_sandbox.hardware.protocol import Addr
from weaver_sandbox.hardware.safety import (
    CommunicationLost,
    CommWatch,
    Finding,
    GuardedGoal,
    HardwareFault,
    SafetyStop,
    StartRefused,
    check_status,
    guard_goal,
    ticks_within,
)
from weaver_sandbox.hardware.shutdown import TorqueOffReport, rearm_watchdog, torque_off
from weaver_sandbox.hardware.timing import OverrunStop, TickClock, TickStats

log = logging.getLogger(__name__)

#: Retries per exchange during start-up (the run itself uses ``comm_retries``).
STARTUP_RETRIES = 3


class DynamixelRobot:
    """The hardware backend; see the module docstring for the life cycle and the guarantees.

    One life cycle per object (open ... close); after a safety stop make a new one. ``clock`` (s,
    monotonic) and ``sleep`` are injectable for tests; ``imu`` overrides the configured plug-in.
    ``tick_wait``: called by :meth:`step` instead of sleeping to the schedule (a lockstep bus: it returns
    once the plant has stepped, :class:`~weaver_sandbox.hardware.emulator.link.LockstepWait`).
    """

    def __init__(self, config: HardwareConfig, *, dry_run: bool = False, imu: ImuSource | None = None,
                 read_poll_s: float = 0.001, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep, tick_wait: Callable[[], None] | None = None) -> None:
        self.config = config
        self.dt_s = config.dt_s
        self.dry_run = dry_run
        self._imu = imu if imu is not None else load_imu(config)
        self._clock, self._sleep = clock, sleep
        self.joints = JointMap(config)
        self._read_poll_s = read_poll_s
        self.bus: Bus | None = None
        self._reader: sdk.GroupSyncRead | None = None
        self._comm = CommWatch(config.comm_failure_window_s)
        self._tick = TickClock(self.dt_s, clock, sleep, stop_after=config.overrun_stop_after)
        self._tick_wait = tick_wait
        self._failed_attempts = 0
        self._t0 = 0.0
        self._torque_on = False
        self._stopped: SafetyStop | None = None
        self._warned: set[tuple[str, str]] = set()
        self.holding = False
        self._hold_ticks = np.zeros((6, 5), dtype=np.int64)
        self._hold_known: set[tuple[str, str]] = set()
        self.last_obs: Observation | None = None
        self.status: BusStatus | None = None
        self.last_goal_rad: np.ndarray | None = None
        self.last_goal_ticks: np.ndarray | None = None
        self.last_guard: GuardedGoal | None = None
        self.findings: list[Finding] = []
        #: What the last torque-off confirmed (None: none attempted yet).
        self.torque_report: TorqueOffReport | None = None
        self.comm_log: list[str] = []
        #: Dry run: every (t_s, goal ticks (6, 5)) that would have been sent.
        self.would_send: list[tuple[float, np.ndarray]] = []

    # -- context manager and life cycle ----------------------------------------------------------
    def __enter__(self) -> DynamixelRobot:
        return self if self.bus is not None else self.open()

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc is not None and self._stopped is None and self.bus is not None:
            self.safe_stop(f"{exc_type.__name__}: {exc}" if str(exc) else exc_type.__name__, allow_hold=False)
        self.close()

    def open(self) -> DynamixelRobot:
        """Run the start-up sequence; raises :class:`StartRefused` (port closed again) if a check fails."""
        try:
            bus = self.open_port()
            with bus.patient(STARTUP_RETRIES):
                startup.check_servos(bus, self.joints, self.config.port)
                startup.configure(bus, self.joints, self.config.return_delay_us)
                self._reader = bus.reader(Addr.INDIRECT_DATA_1, TICK_BLOCK_BYTES, self.joints.ids)
                self._start_from_present()
        except BaseException:
            self.shutdown_port(torque_off=self._torque_on)
            raise
        return self

    def close(self) -> None:
        """Switch torque off on every servo (also after a hold) and close the port. Idempotent."""
        self.shutdown_port(torque_off=not self.dry_run)

    def shutdown_port(self, torque_off: bool) -> None:
        """Optionally switch torque off, then close the port (no-op if it is closed)."""
        if self.bus is None:
            return
        self.bus.port.is_using = False  # an interrupted SDK call leaves the port marked busy
        if torque_off:
            self._torque_off_all()
        if self.bus is not None:
            self.bus.close()
        self.bus = None
        self.holding = False

    @property
    def _open_bus(self) -> Bus:
        """The open bus; SafetyStop if the port is closed."""
        if self.bus is None:
            raise SafetyStop("robot is not open")
        return self.bus

    def open_port(self) -> Bus:
        """Open the configured port (StartRefused if that fails), start the robot clock; the bus."""
        self.bus = bus = self._new_bus()
        self._t0 = self._clock()
        return bus

    def _new_bus(self) -> Bus:
        cfg = self.config
        port = open_port(cfg.port, cfg.baud_rate, cfg.latency_timer_ms, self._read_poll_s)
        return Bus(port, cfg.comm_retries)  # wall time: the wire's timing, whatever clock the robot runs on

    def _reopen(self) -> Bus | None:
        """One attempt to open the port again after it was lost (None if that fails)."""
        try:
            return self._new_bus()
        except StartRefused as exc:
            log.error("port lost and not reopened: %s", exc)
            return None

    def probe(self) -> list[startup.ServoProbe]:
        """Ping every configured servo and read its state (needs an open port, changes nothing)."""
        return startup.probe(self._open_bus, self.joints)

    def _start_from_present(self) -> None:
        block = self._read_tick_block()
        if block is None:
            raise StartRefused("the first sync read of all servos failed: " + "; ".join(self.comm_log[-3:]))
        obs, status = self._decode(block)
        outside = self.joints.outside_limits(obs.q_rad)
        if outside:
            raise StartRefused("joints outside their limits (move them by hand, torque off): " + ", ".join(outside))
        stops = [f.message for f in check_status(*status.flat(), self.joints.status_limits,
                                                 self.joints.names, expect_torque=False) if f.severity == "stop"]
        if stops:
            raise StartRefused("servo status before torque on: " + "; ".join(stops))
        self.last_obs, self.status = obs, status
        self._comm.ok(obs.t_s)
        ticks = self.joints.to_ticks(obs.q_rad)
        self.last_goal_rad, self.last_goal_ticks = obs.q_rad.copy(), ticks
        if self.dry_run:
            return
        bus, joints, n = self._open_bus, self.joints, len(self.joints.ids)
        startup.write_verified(bus, joints, Addr.GOAL_POSITION, 4, ticks.ravel(), "goal = present position")
        wd_units = self.config.bus_watchdog_ms // 20
        startup.write_verified(bus, joints, Addr.BUS_WATCHDOG, 1, [wd_units] * n, "bus watchdog")
        self._torque_on = True  # from here on a failure switches torque off again
        startup.write_verified(bus, joints, Addr.TORQUE_ENABLE, 1, [1] * n, "torque enable")

    # -- RobotInterface --------------------------------------------------------------------------
    def read(self) -> Observation:
        """One sync read: (6, 5) q_rad, current_a (signed), torque_nm = k_C I, IMU if configured.

        Failed reads are retried; within the tolerance window the last good observation is returned
        (``status.stale``); beyond it, or on a bad status, a safe stop and a :class:`SafetyStop`.
        """
        self._raise_if_stopped()
        try:
            block = self._read_tick_block()
        except PortLost as exc:
            self._stop(exc)
        t_s = self._clock() - self._t0
        if block is None:
            if not self._comm.failed(t_s):
                self._stop(CommunicationLost(f"no complete read for {self._comm.silent_s(t_s):.3f} s "
                                             f"(window {self._comm.window_s} s): {self.comm_log[-1]}"))
            assert self.status is not None and self.last_obs is not None  # open() read the first ones
            self.status.stale = True
            return self.last_obs
        self._comm.ok(t_s)
        self.last_obs, self.status = self._decode(block)
        self._monitor()
        return self.last_obs

    def write_goal_positions(self, q_goal_rad: np.ndarray) -> None:
        """Guard (finite, limits, max step) and send (6, 5) goals in rad with one sync write."""
        self._raise_if_stopped()
        try:
            guarded = guard_goal(q_goal_rad, self.last_goal_rad, self.joints.limits)
        except SafetyStop as exc:
            self._stop(exc)
        ticks = self.joints.to_ticks(guarded.q_rad)
        if not ticks_within(ticks, self.joints.tick_low, self.joints.tick_high):
            self._stop(SafetyStop(f"goal ticks outside the servo limits after the guard: {ticks.tolist()}"))
        self.last_guard = guarded
        if self.dry_run:
            self.would_send.append((self._clock() - self._t0, ticks.copy()))
        elif not self._guarded(self._open_bus.sync_write, Addr.GOAL_POSITION, 4, self.joints.ids, ticks.ravel()):
            self.comm_log.append("goal sync write failed")
        self.last_goal_rad, self.last_goal_ticks = guarded.q_rad, ticks

    def step(self) -> None:
        """Wait for the next tick at ``control_rate_hz``; a late tick resets the schedule (no catch-up burst).
        ``overrun_stop_after`` overruns in a row: a safe stop. With ``tick_wait``: wait for the plant's step
        instead (no schedule, no overruns)."""
        if self._tick_wait is None:
            try:
                self._tick.step()
            except OverrunStop as exc:  # the overrun policy (D-202); a hold keeps its own checks
                if not self.holding:
                    self._stop(exc)
        else:
            self._tick_wait()
            self._tick.times_s.append(self._clock())

    def set_pid_gains(self, p_gain, i_gain, d_gain) -> None:
        """(6, 5) or (5,) position gains in control-table units (K_P = P/128, K_I = I/65536, K_D = D/16)."""
        self._raise_if_stopped()
        gains = [np.broadcast_to(np.asarray(g), (6, 5)) for g in (d_gain, i_gain, p_gain)]
        for g in gains:
            if not np.all(np.isfinite(g)) or np.any(g < 0) or np.any(g > 16383) or np.any(g != np.round(g)):
                raise ValueError("PID gains must be integers in 0..16383")
        values = [pr.le_int(b"".join(pr.le_bytes(int(g.ravel()[k]), 2) for g in gains))
                  for k in range(len(self.joints.ids))]
        if self.dry_run:
            return
        if not self._guarded(self._open_bus.sync_write, Addr.POSITION_D_GAIN, 6, self.joints.ids, values):
            self._stop(CommunicationLost("PID gain sync write failed"))

    def _guarded(self, fn: Callable, *args):
        """A bus call during a run: a lost port is a safe stop (torque off attempted) and raises PortLost."""
        try:
            return fn(*args)
        except PortLost as exc:
            self._stop(exc)

    # -- safe state ------------------------------------------------------------------------------
    def safe_stop(self, reason: str, allow_hold: bool = True) -> None:
        """Put the servos in the configured safe state; never raises (a lost port ends in a torque-off
        attempt). ``allow_hold=False`` (exceptions, SIGTERM, SIGHUP): torque off now. Later calls to
        read/write raise."""
        if self._stopped is None:
            self._stopped = SafetyStop(reason)
        self.findings.append(Finding("stop", "robot", "stop", reason))
        log.info("safe stop (%s): %s", self.config.safe_state if allow_hold else "torque_off", reason)
        if self.bus is None or self.dry_run:
            return
        self.bus.port.is_using = False
        if allow_hold and self.config.safe_state == "hold" and self.bus.lost is None:
            try:
                if self._hold_goals():
                    self.holding = True
                    return
            except PortLost:
                pass
        self._torque_off_all()

    def _stop(self, exc: SafetyStop) -> NoReturn:
        self.safe_stop(str(exc))
        self._stopped = exc
        raise exc

    def _raise_if_stopped(self) -> None:
        if self.bus is None:
            raise SafetyStop("robot is not open")
        if self._stopped is not None:
            raise SafetyStop(f"robot stopped: {self._stopped}")

    @property
    def stop_reason(self) -> str | None:
        return None if self._stopped is None else str(self._stopped)

    def _hold_goals(self) -> bool:
        """Goal = last present position (inside the servo limits); False if it could not be sent."""
        q = self.last_obs.q_rad if self.last_obs is not None else self.last_goal_rad
        if q is None or self.bus is None:  # never read a position: nothing to hold
            return False
        ticks = np.clip(self.joints.to_ticks(q), self.joints.tick_low, self.joints.tick_high)
        self._hold_ticks = ticks
        self._hold_known = {(f.where, f.kind) for f in self._findings()} if self.status is not None else set()
        if self.status is not None and self.status.watchdog_expired.any():  # goals are refused until re-armed
            rearm_watchdog(self.bus, self.joints, self.config.bus_watchdog_ms // 20)
        return self.bus.sync_write(Addr.GOAL_POSITION, 4, self.joints.ids, ticks.ravel())

    def hold(self, duration_s: float, should_stop: Callable[[], bool] = lambda: False) -> None:
        """Keep a ``hold`` safe state alive (watchdog fed, status monitored) for ``duration_s`` or until
        ``should_stop()``; switches torque off if the bus fails or a servo faults meanwhile."""
        end = self._clock() + duration_s
        while self.holding and self._clock() < end and not should_stop():
            try:
                block = self._read_tick_block()
                ok = block is not None and self._open_bus.sync_write(Addr.GOAL_POSITION, 4, self.joints.ids,
                                                                     self._hold_ticks.ravel())
            except PortLost:
                ok = False
            if ok and block is not None:
                self.last_obs, self.status = self._decode(block)
                stops = [f for f in self._findings()
                         if f.severity == "stop" and (f.where, f.kind) not in self._hold_known]
            if not ok or stops:
                log.warning("hold abandoned: %s", "bus failure" if not ok else stops[0].message)
                self._torque_off_all()
                self.holding = False
            self.step()

    def _torque_off_all(self) -> None:
        """Torque off on every servo (:func:`.shutdown.torque_off`); the result goes to ``torque_report``."""
        self._torque_on = False
        self.holding = False
        self.torque_report, self.bus = torque_off(self._open_bus, self.joints, self._reopen)

    # -- monitoring ------------------------------------------------------------------------------
    def _findings(self) -> list[Finding]:
        if self.status is None:  # nothing read yet
            return []
        return check_status(*self.status.flat(), self.joints.status_limits, self.joints.names,
                            expect_torque=self._torque_on)

    def _monitor(self) -> None:
        findings = self._findings()
        for f in findings:
            if (f.where, f.kind) not in self._warned:
                self._warned.add((f.where, f.kind))
                self.findings.append(f)
                log.warning(f.message)
        stops = [f.message for f in findings if f.severity == "stop"]
        if stops:
            self._stop(HardwareFault("; ".join(stops)))

    def tick_stats(self) -> TickStats:
        """Timing of the ticks so far (from the returns of :meth:`step`)."""
        return self._tick.stats(self.config.control_rate_hz, self._comm.failures, self._failed_attempts)

    # -- the per-tick read -----------------------------------------------------------------------
    def _read_tick_block(self) -> dict[int, bytes] | None:
        """The per-tick sync read with retries: id -> 12 bytes, or None (reason in ``comm_log``)."""
        if self._reader is None:
            raise SafetyStop("robot is not open")
        block, failed = read_tick_block(self._open_bus, self._reader, self.joints.ids, self.joints.label,
                                        self.comm_log)
        self._failed_attempts += failed
        return block

    def _decode(self, block: dict[int, bytes]) -> tuple[Observation, BusStatus]:
        obs, status = decode_block(self.joints, block, self._clock() - self._t0)
        if self._imu is not None:
            imu = self._imu.read()
            obs.imu_roll_rad, obs.imu_pitch_rad = float(imu.roll_rad), float(imu.pitch_rad)
            obs.imu_rate_rad_s = np.asarray(imu.rate_rad_s, dtype=float)
        return obs, status
