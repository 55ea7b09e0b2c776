"""What moves the emulated servos' shafts: a :class:`Plant` advances present position, velocity and current.

* :class:`FirstOrderPlant` -- each servo on its own: present position moves toward goal at a rate
  ``error / tau`` (``tau = 40 ms * 850 / P gain``) limited to the no-load speed; present current
  grows with the error (``stall current * P/850 * error / 0.15 rad``, clipped to the Current
  Limit). No gravity, no contacts: a bench of unloaded servos.
* :class:`~weaver_sandbox.hardware.emulator.physics.SimPlant` -- the 30 joints of a running
  simulation (gravity, contacts, the identified servo model).

The emulator's clock is the plant's: :meth:`Plant.pace` is called by the serving loop with the
wall time and returns the emulator time (the first-order plant follows the wall clock).
"""

from __future__ import annotations

import math
from typing import Protocol

from weaver_sandbox.core.dynamixel.units import CURRENT_UNIT_A, RAD_PER_TICK
from weaver_sandbox.hardware.emulator.servo import DEFAULT_P_GAIN, EmulatedServo
from weaver_sandbox.hardware.protocol import Addr

#: Emulated position-loop time constant at the default P gain (s).
TAU_AT_DEFAULT_P_S = 0.040
#: Position error (rad) at which the emulated current reaches stall current at the default gain.
ERROR_AT_STALL_RAD = 0.15


class Plant(Protocol):
    """Moves the servos of a bus; the emulator's clock."""

    def pace(self, wall_s: float) -> float:
        """Called by the serving loop with wall time ``wall_s`` (s since start); returns emulator time (s).

        May do a bounded amount of work (one simulation step); must not block for long."""
        ...

    def now(self, wall_s: float) -> float:
        """The emulator time at wall time ``wall_s``, without doing any work."""
        ...

    def heard(self, t_s: float) -> None:
        """A packet arrived at emulator time ``t_s``."""
        ...

    def received(self, packet, wall_s: float) -> bool:
        """``packet`` (a :class:`~weaver_sandbox.hardware.protocol.Packet`) was just handled at wall time
        ``wall_s``; True if the plant advanced because of it (lockstep: the goals of a sync write applied,
        one step run), so the bus publishes the new present values before it handles the next packet."""
        ...

    def advance(self, servos: dict[int, EmulatedServo], t_s: float) -> None:
        """Update each servo's ``position_ticks``, ``velocity_rad_s``, ``current_a`` up to time ``t_s``."""
        ...


def first_order_error(e0: float, k: float, speed: float, dt: float) -> float:
    """Position error after ``dt`` of de/dt = -clip(k e, +-speed) from ``e0`` (rad, 1/s, rad/s, s)."""
    if k <= 0.0:
        return e0
    sign, mag = (1.0 if e0 >= 0.0 else -1.0), abs(e0)
    knee = speed / k  # below this error the loop is linear
    t_sat = max(0.0, (mag - knee) / speed)
    if dt <= t_sat:
        return sign * (mag - speed * dt)
    return sign * min(mag, knee) * math.exp(-k * (dt - t_sat))


class FirstOrderPlant:
    """Unloaded servos, each a rate-limited first-order position loop (exact for a constant goal)."""

    def pace(self, wall_s: float) -> float:
        return wall_s

    def now(self, wall_s: float) -> float:
        return wall_s

    def heard(self, t_s: float) -> None:
        pass

    def received(self, packet, wall_s: float) -> bool:
        return False

    def advance(self, servos: dict[int, EmulatedServo], t_s: float) -> None:
        for s in servos.values():
            dt = t_s - s.last_update_s
            if dt > 0.0:
                self._integrate(s, dt)

    @staticmethod
    def _integrate(s: EmulatedServo, dt: float) -> None:
        if not s.torque_on:
            s.current_a = s.velocity_rad_s = 0.0
            return
        k = s.get(Addr.POSITION_P_GAIN) / DEFAULT_P_GAIN / TAU_AT_DEFAULT_P_S  # 1/s
        speed = s.spec.no_load_speed_rad_s
        e0 = (s.get(Addr.GOAL_POSITION, signed=True) - s.position_ticks) * RAD_PER_TICK
        e1 = first_order_error(e0, k, speed, dt)
        s.position_ticks += (e0 - e1) / RAD_PER_TICK
        s.velocity_rad_s = max(-speed, min(speed, k * e1))
        limit_a = s.get(Addr.CURRENT_LIMIT) * CURRENT_UNIT_A
        raw_a = s.spec.stall_current_a * k * TAU_AT_DEFAULT_P_S * e1 / ERROR_AT_STALL_RAD
        s.current_a = max(-limit_a, min(limit_a, raw_a))
        s.saturated_s = s.saturated_s + dt if abs(raw_a) >= limit_a else 0.0
