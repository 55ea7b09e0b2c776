"""Vectorised model of Dynamixel MX-64 / MX-106 servos (2.0 firmware) in Position Control Mode.

Numpy only. One :class:`ServoBank` models N servos (Weaver: 30); the physics backend calls
``torque(q, qdot, dt)`` every physics step and applies the output-shaft torque it returns. Per
servo: position PID in control-table units (:mod:`~weaver_sandbox.sim.servo_pid`), PWM limit, DC
motor with temperature-dependent winding resistance, load-dependent gearbox friction
(:mod:`~weaver_sandbox.sim.servo_friction`), two-node thermal model
(:mod:`~weaver_sandbox.sim.servo_thermal`) and the firmware's protections
(:mod:`~weaver_sandbox.sim.servo_firmware`). Parameters: :mod:`~weaver_sandbox.core.dynamixel.identified`;
choices: docs/design/servo-model.md (D-024..D-031). The hot path works in preallocated buffers
(D-098).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from weaver_sandbox.core import paper
from weaver_sandbox.core.dynamixel import units
from weaver_sandbox.core.dynamixel.datasheet import ServoSpec
from weaver_sandbox.core.dynamixel.identified import AMBIENT_C, ServoParameters, servo_parameters
from weaver_sandbox.sim.servo_firmware import FirmwareSettings, Protection
from weaver_sandbox.sim.servo_friction import FrictionBudget, PreslidingFriction
from weaver_sandbox.sim.servo_pid import TICKS_PER_RAD, PidGains, PositionPid, clip
from weaver_sandbox.sim.servo_thermal import MotorThermal
from weaver_sandbox.sim.servo_validate import check_options, per_servo

#: PWM value of 100 % duty and the Present Current unit, A (:mod:`weaver_sandbox.core.dynamixel.units`).
PWM_FULL_SCALE = units.PWM_FULL_SCALE
CURRENT_UNIT_A = units.CURRENT_UNIT_A
#: ASSUMPTION: period of the firmware's position loop, s (enters only the I and D conversions).
FIRMWARE_PERIOD_S = 1e-3
#: Standby current per servo, A (e-manual, MX-64(2.0) / MX-106(2.0) specifications).
STANDBY_CURRENT_A = units.STANDBY_CURRENT_A
#: Period of the slow loop (heating, temperature and overload checks), s; numerical choice.
SLOW_PERIOD_S = 0.01


def quantise_position_rad(q_rad: np.ndarray) -> np.ndarray:
    """Joint angle as the encoder reports it: rounded to one encoder tick (``TICKS_PER_RAD``), rad."""
    return np.rint(np.asarray(q_rad) * TICKS_PER_RAD) / TICKS_PER_RAD


def _readonly(arr: np.ndarray) -> np.ndarray:
    view = arr.view()
    view.flags.writeable = False
    return view


class ServoBank:
    """N Dynamixel servos in Position Control Mode, vectorised; one per simulated joint.

    Per physics step the backend calls :meth:`torque` with the joint state and applies the result.
    All arrays are (N,), SI units (rad, rad/s, Nm, A, W, C), gains in control-table units.

    Args:
        specs: servo type per joint (:data:`weaver_sandbox.core.robot.MX64` / ``MX106``).
        gains: position PID gains, control-table units; default the firmware's P=850, I=0, D=0.
        current_noise_a: standard deviation of Gaussian noise on the reported current, A.
        rng: generator for that noise; required when ``current_noise_a > 0``.
        supply_voltage_v: bus voltage, V.
        pwm_limit: PWM Limit (36) / Goal PWM (100), 0..885, scalar or (N,).
        quantise_encoder: the P/I terms see the position rounded to encoder ticks, like the firmware.
        standby_current_a: electronics' current drawn at any duty, A per servo.
        firmware_period_s: firmware loop period T_fw used by the I and D conversions, s.
        firmware: protection settings (Temperature Limit, Shutdown, overload assumption).
        parameters: physical parameters per servo; default the identified ones of each spec's model.
        ambient_c: ambient temperature, C.
    """

    def __init__(
        self,
        specs: Sequence[ServoSpec],
        gains: PidGains | None = None,
        *,
        current_noise_a: float = 0.0,
        rng: np.random.Generator | None = None,
        supply_voltage_v: float = paper.SUPPLY_VOLTAGE_V,
        pwm_limit: float | np.ndarray = PWM_FULL_SCALE,
        quantise_encoder: bool = True,
        standby_current_a: float = STANDBY_CURRENT_A,
        firmware_period_s: float = FIRMWARE_PERIOD_S,
        firmware: FirmwareSettings | None = None,
        parameters: Sequence[ServoParameters] | None = None,
        ambient_c: float = AMBIENT_C,
    ) -> None:
        self.specs: tuple[ServoSpec, ...] = tuple(specs)
        n = len(self.specs)
        check_options(n, current_noise_a, rng, supply_voltage_v, firmware_period_s, standby_current_a)
        self.n = n
        self._shape = (n,)
        self.current_noise_a = float(current_noise_a)
        self.rng = rng
        self.supply_voltage_v = float(supply_voltage_v)
        self.pid = PositionPid(n, firmware_period_s, quantise_encoder)
        self.standby_current_a = float(standby_current_a)
        self.firmware_period_s = float(firmware_period_s)
        self._set_physics(parameters, ambient_c)
        self.protection = Protection(n, firmware if firmware is not None else FirmwareSettings())
        pwm_lim = per_servo(pwm_limit, n, "pwm_limit")
        if np.any(pwm_lim < 0.0) or np.any(pwm_lim > PWM_FULL_SCALE):
            raise ValueError(f"pwm_limit: must lie in 0..{PWM_FULL_SCALE:g}")
        self.pwm_limit = pwm_lim
        self._allocate_state()
        self.set_pid_gains(gains if gains is not None else PidGains())

    def _set_physics(self, parameters: Sequence[ServoParameters] | None, ambient_c: float) -> None:
        params = tuple(parameters) if parameters is not None else tuple(servo_parameters(s) for s in self.specs)
        if len(params) != self.n:
            raise ValueError(f"parameters: expected {self.n} entries, got {len(params)}")
        self.parameters = params
        self.kt_nm_per_a = np.array([p.motor.kt_nm_per_a for p in params])
        self.resistance_ref_ohm = np.array([p.motor.resistance_ohm for p in params])
        self.armature_kg_m2 = np.array([p.motor.armature_kg_m2 for p in params])
        self.max_duty = np.array([p.motor.max_duty for p in params])
        self.friction_budget = FrictionBudget([p.friction for p in params])
        self.friction = PreslidingFriction(self.armature_kg_m2)
        self.thermal = MotorThermal([p.thermal for p in params],
                                    np.array([p.motor.reference_temperature_c for p in params]), ambient_c)

    def _allocate_state(self) -> None:
        """State; the arrays behind the read-only views keep their identity between steps."""
        n = self.n
        self._goal_ticks = np.zeros(n)
        self._duty = np.zeros(n)
        self._current = np.zeros(n)
        self._tau = np.zeros(n)
        self._tau_motor = np.zeros(n)
        self._tau_external = np.zeros(n)  # the torque the gearbox transmits, for the friction budget
        self._tau_view = _readonly(self._tau)
        self._t_s = 0.0
        self._pwm_cap = np.minimum(self.pwm_limit, self.max_duty * PWM_FULL_SCALE)
        self._neg_pwm_cap = -self._pwm_cap
        # clip(pwm, -cap, cap) as max/min: identical where no bound is zero, and faster than the clip ufunc
        self._cap_nonzero = bool(np.all(self._pwm_cap > 0.0))
        # scratch of the hot path (no allocation per physics step)
        self._work, self._volts = np.zeros(n), np.zeros(n)
        self._budget, self._friction = np.zeros(n), np.zeros(n)
        self._saturated = np.zeros(n, dtype=bool)
        self._supply_v = np.full(n, self.supply_voltage_v)
        self._clear_slow_loop()
        self._refresh_drive()

    def _clear_slow_loop(self) -> None:
        self._slow_t_s = 0.0
        self._loss_j = np.zeros(self.n)  # copper loss accumulated over the slow period
        self._all_saturated = np.ones(self.n, dtype=bool)

    def _refresh_drive(self) -> None:
        """Cache what changes only in the slow loop: R(T), and torque on/off as factors."""
        on = self.protection.torque_enabled.astype(float)
        self._resistance = self.resistance_ref_ohm * self.thermal.resistance_factor()
        self._duty_scale = on / PWM_FULL_SCALE
        self._on_per_ohm = on / self._resistance  # torque off: terminals open, no current
        self._r_dt: tuple = (None,)  # (dt, R(T) dt) of the last step

    # ----------------------------------------------------------------- configuration
    def set_pid_gains(self, gains: PidGains) -> None:
        """Set Position P/I/D Gain (control-table units, 0..16383, scalar or (N,) each)."""
        self.gains = self.pid.set_gains(gains, self.pwm_limit)

    def reset(self, q_rad: np.ndarray) -> None:
        """Fresh servos powered on at rest at ``q_rad``: goal = present position, motors at ambient
        temperature, no error, torque enabled, friction unloaded, clock at 0."""
        self.set_goal(q_rad)
        self.pid.integral.fill(0.0)
        for arr in (self._duty, self._current, self._tau, self._tau_motor):
            arr.fill(0.0)
        self.friction.reset()
        self.thermal.reset()
        self.protection.reset()
        self._t_s = 0.0
        self._clear_slow_loop()
        self._refresh_drive()

    def set_goal(self, q_goal_rad: np.ndarray) -> None:
        """Write Goal Position, rad (stored as integer encoder ticks like the control table)."""
        q = self._check(q_goal_rad, "q_goal_rad")
        np.rint(q * TICKS_PER_RAD, out=self._goal_ticks)

    def reboot(self, mask: np.ndarray | None = None) -> None:
        """REBOOT instruction (all servos or a boolean (N,) mask): errors cleared, torque stays off."""
        self.protection.reboot(np.ones(self.n, dtype=bool) if mask is None else mask)
        self._refresh_drive()

    def enable_torque(self, mask: np.ndarray | None = None) -> None:
        """Write Torque Enable = 1 (refused where a shutdown error is latched, as on the servo)."""
        self.protection.enable_torque(np.ones(self.n, dtype=bool) if mask is None else mask)
        self._refresh_drive()

    # ----------------------------------------------------------------- hot path
    def torque(self, q_rad: np.ndarray, qdot_rad_s: np.ndarray, dt_s: float) -> np.ndarray:
        """Output-shaft torque (N,), Nm, to apply during the next physics step of ``dt_s`` seconds.

        PID, PWM limit, motor and friction at the present joint state; heating and protections every
        SLOW_PERIOD_S. A read-only view of a buffer the next call overwrites: copy it to keep it.
        """
        q_rad = self._check(q_rad, "q_rad")
        qd = self._check(qdot_rad_s, "qdot_rad_s")
        pwm = self.pid.pwm(self._goal_ticks, q_rad, qd, dt_s)
        work, duty, current = self._work, self._duty, self._current
        self._all_saturated &= np.greater_equal(np.abs(pwm, out=work), self._pwm_cap, out=self._saturated)
        if self._cap_nonzero:
            np.minimum(np.maximum(pwm, self._neg_pwm_cap, out=duty), self._pwm_cap, out=duty)
        else:
            clip(pwm, self._neg_pwm_cap, self._pwm_cap, out=duty)
        duty *= self._duty_scale
        volts = np.multiply(duty, self._supply_v, out=self._volts)
        volts -= np.multiply(self.kt_nm_per_a, qd, out=work)
        np.multiply(volts, self._on_per_ohm, out=current)
        np.multiply(self.kt_nm_per_a, current, out=self._tau_motor)
        # the external torque the gearbox transmits: minus the torque applied in the last step
        np.negative(self._tau, out=self._tau_external)
        budget = self.friction_budget.budget_into(self._tau_motor, self._tau_external, qd, self._budget)
        friction = self.friction.torque_nm(qd, budget, dt_s, out=self._friction)
        friction -= np.multiply(self.friction_budget.viscous, qd, out=work)
        np.add(self._tau_motor, friction, out=self._tau)
        loss = np.multiply(current, current, out=work)
        if self._r_dt[0] != dt_s:
            self._r_dt = (dt_s, self._resistance * dt_s)
        loss *= self._r_dt[1]
        self._loss_j += loss
        self._slow_t_s += dt_s
        if self._slow_t_s >= SLOW_PERIOD_S - 1e-12:
            self._slow_loop()
        return self._tau_view

    def _slow_loop(self) -> None:
        """Heating with the mean copper loss of the period, then the firmware's checks."""
        period = self._slow_t_s
        self.thermal.step(self._loss_j / period, period)
        self._t_s += period
        self.protection.update(self._all_saturated, self.present_temperature_c(), self._t_s, period)
        self._clear_slow_loop()
        self._refresh_drive()

    # ----------------------------------------------------------------- what the servo reports
    def present_current_a(self) -> np.ndarray:
        """Present Current (N,), A: signed winding current + noise, quantised to 3.36 mA (new array)."""
        units = self._current / CURRENT_UNIT_A
        if self.current_noise_a > 0.0 and self.rng is not None:  # check_options refuses noise without one
            units += self.rng.standard_normal(self.n) * (self.current_noise_a / CURRENT_UNIT_A)
        np.rint(units, out=units)
        np.clip(units, -32768, 32767, out=units)
        return units * CURRENT_UNIT_A

    def present_temperature_c(self) -> np.ndarray:
        """Present Temperature (N,), integer C: the motor housing node (ASSUMPTION: sensor location)."""
        return np.floor(self.thermal.housing_c + 0.5)

    @property
    def hardware_error_status(self) -> np.ndarray:
        """Hardware Error Status (70) per servo, uint8 bits (servo_firmware constants; new array)."""
        return self.protection.error_status.copy()

    @property
    def torque_enabled(self) -> np.ndarray:
        """Torque Enable (64) per servo, bool (new array)."""
        return self.protection.torque_enabled.copy()

    @property
    def shutdown_time_s(self) -> np.ndarray:
        """Bank time of each servo's first shutdown since :meth:`reset`, s (NaN: none; new array)."""
        return self.protection.trip_time_s.copy()

    @property
    def winding_temperature_c(self) -> np.ndarray:
        """Winding temperature (N,), C (not reported by the servo; read-only view)."""
        return _readonly(self.thermal.winding_c)

    @property
    def housing_temperature_c(self) -> np.ndarray:
        """Motor housing temperature (N,), C (read-only view)."""
        return _readonly(self.thermal.housing_c)

    def electrical_power_w(self) -> np.ndarray:
        """Power drawn from the supply per servo (N,), W, >= 0 (regeneration dissipated; new array)."""
        return self.supply_power_w(self.motor_power_w())

    def motor_power_w(self, out: np.ndarray | None = None) -> np.ndarray:
        """Power into the motor terminals per servo (N,), W, duty V I: negative while regenerating.

        Written into ``out`` if given (no allocation: the backend calls it every physics step and
        converts a whole control period at once with :meth:`supply_power_w`)."""
        p = np.multiply(self._duty, self._supply_v, out=out)
        return np.multiply(p, self._current, out=p)

    def supply_power_w(self, motor_power_w: np.ndarray) -> np.ndarray:
        """Supply power for motor powers from :meth:`motor_power_w` (shape (..., N)), IN PLACE:
        max(P, 0) + standby (regeneration dissipated in the servo, D-029)."""
        np.maximum(motor_power_w, 0.0, out=motor_power_w)
        motor_power_w += self.supply_voltage_v * self.standby_current_a
        return motor_power_w

    # ----------------------------------------------------------------- state for the backend
    @property
    def goal_rad(self) -> np.ndarray:
        """Goal Position as stored (rounded to ticks), rad (new array)."""
        return self._goal_ticks / TICKS_PER_RAD

    @property
    def duty(self) -> np.ndarray:
        """Duty of the last step, -1..1 (Present PWM / 885); read-only view."""
        return _readonly(self._duty)

    @property
    def motor_current_a(self) -> np.ndarray:
        """True winding current of the last step, A (no noise, no quantisation); read-only view."""
        return _readonly(self._current)

    @property
    def motor_torque_nm(self) -> np.ndarray:
        """Motor torque k_t I of the last step at the output shaft, Nm; read-only view."""
        return _readonly(self._tau_motor)

    @property
    def last_torque_nm(self) -> np.ndarray:
        """Output torque returned by the last :meth:`torque` call, Nm; read-only view."""
        return self._tau_view

    @property
    def stall_torque_nm(self) -> np.ndarray:
        """Motor torque at rest and full duty, cold winding: k_t d_max V / R_ref, Nm (before friction)."""
        return self.kt_nm_per_a * self.stall_current_a

    @property
    def stall_current_a(self) -> np.ndarray:
        """Winding current at rest and full duty, cold winding: d_max V / R_ref, A."""
        return self.max_duty * self.supply_voltage_v / self.resistance_ref_ohm

    @property
    def resistance_ohm(self) -> np.ndarray:
        """Winding resistance R(T_w) the motor model uses now, ohm (new array)."""
        return self._resistance.copy()

    @property
    def viscous_nm_s_per_rad(self) -> np.ndarray:
        """Viscous friction K_v, Nm s/rad."""
        return self.friction_budget.viscous

    @property
    def gains_d_pwm_per_rad_s(self) -> np.ndarray:
        """The D term's PWM per rad/s of measured speed (K_D * ticks/rad * T_fw)."""
        return self.pid.kd_rad_s

    @property
    def _torque_per_duty_nm(self) -> np.ndarray:
        """Motor torque at rest per unit duty, k_t V / R_ref, Nm."""
        return self.kt_nm_per_a * self.supply_voltage_v / self.resistance_ref_ohm

    @property
    def stiffness_nm_per_rad(self) -> np.ndarray:
        """Small-signal position-loop stiffness at rest, K_P * ticks/rad / 885 * k_t V / R, Nm/rad."""
        return self.pid.kp * TICKS_PER_RAD / PWM_FULL_SCALE * self._torque_per_duty_nm

    def _check(self, x: np.ndarray, name: str) -> np.ndarray:
        if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == self._shape:
            return x  # the physics backend's own buffers: nothing to convert
        arr = np.asarray(x, dtype=float)
        if arr.shape != (self.n,):
            raise ValueError(f"{name}: expected shape ({self.n},), got {arr.shape}")
        return arr
