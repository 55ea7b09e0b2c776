"""The adapter's guards as pure functions and small classes: testable without a bus.

What the guards guarantee, tick by tick (the backend calls them; nothing else reaches the bus):

* :func:`guard_goal`: a goal that reaches the servos is finite, inside the joint limits and at
  most ``max_step_rad`` away from the previous goal sent, per joint. A non-finite request is not
  repaired: it raises :class:`NonFiniteGoal` and the backend stops safely.
* :class:`CommWatch`: failed reads are tolerated for at most ``window_s`` since the last good one,
  then :class:`CommunicationLost`.
* :func:`check_status`: every servo's Hardware Error Status, temperature, voltage and torque state
  are checked; a set error bit, a temperature above the stop limit, a voltage outside the limits or
  an expired bus watchdog or a servo whose torque went off by itself (shutdown) is a stop, a
  temperature above the warning limit a warning.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from weaver_sandbox.hardware.protocol import decode_hardware_error


class HardwareStop(RuntimeError):
    """Base of every reason the adapter refuses to start or stops."""


class StartRefused(HardwareStop):
    """Start-up checks failed (missing servo, wrong model, error bits, joint outside its limits, ...)."""


class SafetyStop(HardwareStop):
    """A guard stopped a running robot; the servos were put in the configured safe state."""


class NonFiniteGoal(SafetyStop):
    """A controller asked for a NaN or infinite goal."""


class CommunicationLost(SafetyStop):
    """Reads kept failing for longer than the tolerance window."""


class HardwareFault(SafetyStop):
    """A servo reported a hardware error, overheated, saw a bad voltage or lost torque."""


@dataclass(frozen=True)
class GoalLimits:
    """Per-joint limits of the goal guard: (6, 5) bounds in rad and the largest step per tick (rad)."""

    lower_rad: np.ndarray
    upper_rad: np.ndarray
    max_step_rad: float


@dataclass(frozen=True)
class GuardedGoal:
    """A goal after the guard, with masks of the joints it changed."""

    q_rad: np.ndarray
    clamped_to_limits: np.ndarray
    rate_limited: np.ndarray

    @property
    def modified(self) -> bool:
        return bool(self.clamped_to_limits.any() or self.rate_limited.any())


def guard_goal(q_request_rad, q_previous_rad, limits: GoalLimits) -> GuardedGoal:
    """Clamp a (6, 5) request into the limits, then to ``max_step_rad`` from ``q_previous_rad``.

    ``q_previous_rad`` is the last goal sent (inside the limits). Raises :class:`NonFiniteGoal`
    naming the joints if any entry is NaN or infinite, ``ValueError`` on a wrong shape.
    """
    q = np.asarray(q_request_rad, dtype=float)
    prev = np.asarray(q_previous_rad, dtype=float)
    if q.shape != limits.lower_rad.shape:
        raise ValueError(f"goal must have shape {limits.lower_rad.shape}, got {q.shape}")
    bad = ~np.isfinite(q)
    if bad.any():
        where = [tuple(int(i) for i in ix) for ix in np.argwhere(bad)]
        raise NonFiniteGoal(f"non-finite goal at [leg, joint] {where}")
    inside = np.clip(q, limits.lower_rad, limits.upper_rad)
    step = np.clip(inside - prev, -limits.max_step_rad, limits.max_step_rad)
    out = np.clip(prev + step, limits.lower_rad, limits.upper_rad)
    return GuardedGoal(out, inside != q, step != inside - prev)


def ticks_within(ticks, low_ticks, high_ticks) -> bool:
    """Last check before the bus: every goal tick inside its servo's tick range (arrays broadcast)."""
    t = np.asarray(ticks)
    return bool(np.all((t >= low_ticks) & (t <= high_ticks)))


def contains_unstuffed_header(payload: bytes) -> bool:
    """True if ``payload`` holds ``FF FF FD``: dynamixel-sdk 4.1 does not byte-stuff the packets it sends
    (``txPacket`` drops ``addStuffing``'s result), so such a packet would be misread by the servos."""
    return b"\xff\xff\xfd" in bytes(payload)


class CommWatch:
    """Tolerance window for failed reads: ``window_s`` seconds since the last good read."""

    def __init__(self, window_s: float) -> None:
        self.window_s = window_s
        self.last_ok_s: float | None = None
        self.failures = 0
        self.consecutive = 0

    def ok(self, t_s: float) -> None:
        """A complete read at time ``t_s`` (s)."""
        self.last_ok_s = t_s
        self.consecutive = 0

    def failed(self, t_s: float) -> bool:
        """A failed read at ``t_s``; returns True while still inside the tolerance window."""
        self.failures += 1
        self.consecutive += 1
        if self.last_ok_s is None:
            self.last_ok_s = t_s
        return self.silent_s(t_s) <= self.window_s

    def silent_s(self, t_s: float) -> float:
        """Seconds from the last good read (or the first failure, if none was good) to ``t_s``."""
        return 0.0 if self.last_ok_s is None else t_s - self.last_ok_s


@dataclass(frozen=True)
class StatusLimits:
    """Monitoring thresholds: temperature warn/stop (deg C), input voltage range (V)."""

    temperature_warn_c: float
    temperature_stop_c: float
    voltage_min_v: float
    voltage_max_v: float


@dataclass(frozen=True)
class Finding:
    """One monitoring result: ``severity`` is ``"warning"`` or ``"stop"``; ``where`` names the servo."""

    severity: str
    where: str
    kind: str
    message: str


def check_status(hardware_error, temperature_c, voltage_v, torque_enabled, watchdog_expired,
                 limits: StatusLimits, names: list[str], expect_torque: bool = True) -> list[Finding]:
    """Check one tick's status of N servos (flat arrays of length N, ``names[k]`` labels servo k).

    A set error bit, a temperature above the stop limit, a voltage outside the limits, an expired
    bus watchdog (MX 2.0 firmware keeps torque on, stops and refuses goals: e-manual, Bus
    Watchdog(98)) and, with ``expect_torque``, a servo whose torque went off by itself are stops.
    """
    out: list[Finding] = []
    for k, name in enumerate(names):
        out += servo_findings(name, int(hardware_error[k]), float(temperature_c[k]), float(voltage_v[k]), limits)
        if watchdog_expired[k]:
            out.append(Finding("stop", name, "watchdog", f"{name}: bus watchdog expired (the servo stopped and "
                                                         "refuses goals until re-armed)"))
        if expect_torque and not torque_enabled[k]:
            out.append(Finding("stop", name, "torque", f"{name}: torque switched off by the servo (shutdown on an "
                                                       "error)"))
    return out


def servo_findings(name: str, err: int, temp: float, volt: float, limits: StatusLimits) -> list[Finding]:
    """Error bits, temperature and voltage of one servo against ``limits``."""
    out: list[Finding] = []
    if err:
        out.append(Finding("stop", name, "hardware_error",
                           f"{name}: hardware error {', '.join(decode_hardware_error(err))} (status 0x{err:02x})"))
    if temp > limits.temperature_stop_c:
        out.append(Finding("stop", name, "temperature", f"{name}: {temp:.0f} C above the stop limit "
                                                        f"{limits.temperature_stop_c:.0f} C"))
    elif temp > limits.temperature_warn_c:
        out.append(Finding("warning", name, "temperature", f"{name}: {temp:.0f} C above the warning limit "
                                                           f"{limits.temperature_warn_c:.0f} C"))
    if not limits.voltage_min_v <= volt <= limits.voltage_max_v:
        out.append(Finding("stop", name, "voltage", f"{name}: input {volt:.1f} V outside "
                                                    f"[{limits.voltage_min_v:.1f}, {limits.voltage_max_v:.1f}] V"))
    return out
