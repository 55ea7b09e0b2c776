"""Position loop of N Dynamixel MX (2.0) servos: the PID of Position Control Mode in control-table units.

ROBOTIS e-manual, MX-64(2.0) / MX-106(2.0), Position P/I/D Gain (84/82/80): PWM = K_P/128 e
+ K_I/65536 sum(e) + K_D/16 de, e in encoder ticks per firmware cycle. Used by
:class:`weaver_sandbox.sim.servo_model.ServoBank` every physics step; the arithmetic runs in
preallocated (N,) buffers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from weaver_sandbox.core.dynamixel import units
from weaver_sandbox.sim.servo_validate import per_servo

#: Encoder ticks per radian and the largest gain value (the facts: :mod:`weaver_sandbox.core.dynamixel.units`).
TICKS_PER_RAD = units.TICKS_PER_RAD
GAIN_MAX = units.GAIN_MAX
#: The clip ufunc itself (``np.clip`` adds a Python wrapper around it).
clip = np._core.umath.clip  # type: ignore[attr-defined]  # numpy's stubs omit the private np._core


@dataclass(frozen=True)
class PidGains:
    """Position PID gains in control-table units (Position P/I/D Gain, addresses 84/82/80).

    Each is a scalar or an (N,) array. Firmware defaults: P = 850, I = 0, D = 0.
    """

    p: float | np.ndarray = units.DEFAULT_POSITION_P_GAIN
    i: float | np.ndarray = 0.0
    d: float | np.ndarray = 0.0


class PositionPid:
    """The PID of N servos: gains converted to PWM per tick, the integrator, the output before the PWM limit.

    Args:
        n: number of servos.
        firmware_period_s: firmware loop period T_fw of the I and D conversions, s.
        quantise_encoder: the P/I terms see the position rounded to encoder ticks, like the firmware.
    """

    def __init__(self, n: int, firmware_period_s: float, quantise_encoder: bool) -> None:
        self.n = n
        self.firmware_period_s = float(firmware_period_s)
        self.quantise_encoder = bool(quantise_encoder)
        self.integral = np.zeros(n)  # sum of error ticks over firmware cycles
        self._integral_max = self._integral_min = np.zeros(n)
        self._ticks, self._out, self._work = np.zeros(n), np.zeros(n), np.zeros(n)
        self._ticks_per_rad = np.full(n, TICKS_PER_RAD)  # a scalar as an array: the fastest ufunc call

    def set_gains(self, gains: PidGains, pwm_limit: np.ndarray) -> PidGains:
        """Validate and convert P/I/D (0..16383, scalar or (N,) each); the gains as (N,) arrays.
        ``pwm_limit`` (N,) bounds the integrator (anti-windup at the PWM limit)."""
        p, i, d = (per_servo(g, self.n, name) for g, name in ((gains.p, "p"), (gains.i, "i"), (gains.d, "d")))
        for arr, name in ((p, "p"), (i, "i"), (d, "d")):
            if np.any(arr < 0.0) or np.any(arr > GAIN_MAX):
                raise ValueError(f"PID gain {name}: must lie in 0..{GAIN_MAX}")
        self.kp = p / units.KP_DIVISOR  # PWM per tick
        self.ki = i / units.KI_DIVISOR  # PWM per (tick * firmware cycle)
        # PWM per (rad/s) of measured speed: K_D * ticks/rad * T_fw
        self.kd_rad_s = d / units.KD_DIVISOR * TICKS_PER_RAD * self.firmware_period_s
        self._use_i = bool(np.any(self.ki > 0.0))
        self._use_d = bool(np.any(self.kd_rad_s > 0.0))
        self._integral_max = np.zeros(self.n)  # integrator held at 0 where I = 0
        has_i = self.ki > 0.0
        self._integral_max[has_i] = pwm_limit[has_i] / self.ki[has_i]
        self._integral_min = -self._integral_max
        np.clip(self.integral, self._integral_min, self._integral_max, out=self.integral)
        return PidGains(p=p, i=i, d=d)

    def pwm(self, goal_ticks: np.ndarray, q_rad: np.ndarray, qdot_rad_s: np.ndarray, dt_s: float) -> np.ndarray:
        """PID output before the PWM limit, PWM units (a buffer the next call overwrites)."""
        ticks = np.multiply(q_rad, self._ticks_per_rad, out=self._ticks)
        if self.quantise_encoder:
            np.rint(ticks, out=ticks)
        e = np.subtract(goal_ticks, ticks, out=ticks)
        pwm = np.multiply(self.kp, e, out=self._out)
        work = self._work
        if self._use_i:
            self.integral += np.multiply(e, dt_s / self.firmware_period_s, out=work)
            clip(self.integral, self._integral_min, self._integral_max, out=self.integral)
            pwm += np.multiply(self.ki, self.integral, out=work)
        if self._use_d:
            pwm -= np.multiply(self.kd_rad_s, qdot_rad_s, out=work)
        return pwm
