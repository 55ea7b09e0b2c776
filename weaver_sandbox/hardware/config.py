"""The hardware config: which servo drives which joint, and the limits the adapter enforces.

A YAML file validated by pydantic (unknown keys are errors). Degrees at the file's edge, named
``_deg``; SI inside (the accessors return rad, A, V, s). Every key has a default taken from
:data:`weaver_sandbox.core.robot.WEAVER`, so an empty file is Weaver with IDs ``10 * leg + joint``
(leg 1..6 in paper order, joint 1..5 proximal to distal). The documented template is
``weaver_sandbox/hardware/weaver.yaml``.

Joint angle and servo ticks are related by ``ticks = 2048 + zero_offset_ticks + direction * q / (2 pi / 4096)``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from weaver_sandbox.core.dynamixel.units import TICKS_PER_REV
from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.params import FloatPair, StrictModel
from weaver_sandbox.core.robot import JOINT_NAMES, N_LEGS, SERVOS, WEAVER, ServoSpec
from weaver_sandbox.hardware import protocol as pr

LEG_NAMES: tuple[str, ...] = tuple(leg.name for leg in WEAVER.legs)
DEFAULT_CONFIG_PATH = Path(__file__).with_name("weaver.yaml")


class HardwareConfigError(InputError):
    """A bad hardware config; the message names the file, the key and the problem."""


class JointServo(StrictModel):
    """One joint's servo: bus ID, mounting direction (+1/-1) and zero offset (ticks)."""

    id: int = Field(ge=0, le=pr.MAX_ID)
    direction: Literal[1, -1] = 1
    #: Ticks added to 2048 where the joint angle is 0 (calibration of the horn).
    zero_offset_ticks: int = Field(0, ge=-1024, le=1024)


def _default_leg(leg_number: int) -> dict[str, JointServo]:
    return {name: JointServo(id=10 * leg_number + j + 1) for j, name in enumerate(JOINT_NAMES)}


class ServoType(StrictModel):
    """Per servo type: the model number checked at ping and the torque gain of M = k_C I (Nm/A)."""

    model_number: int = Field(ge=0, le=0xFFFF)
    k_c_nm_per_a: float = Field(gt=0.0)


def _default_servo_types() -> dict[str, ServoType]:
    return {name: ServoType(model_number=s.model_number, k_c_nm_per_a=s.k_c_nm_per_a) for name, s in SERVOS.items()}


def _default_limits() -> dict[str, tuple[float, float]]:
    lo, hi = np.degrees(WEAVER.joint_lower_rad), np.degrees(WEAVER.joint_upper_rad)
    return {name: (float(lo[j]), float(hi[j])) for j, name in enumerate(JOINT_NAMES)}


class ImuConfig(StrictModel):
    """An IMU plug-in: ``"module:Class"`` constructed with ``options`` as keyword arguments."""

    plugin: str
    options: dict = Field(default_factory=dict)

    @field_validator("plugin")
    @classmethod
    def _module_colon_class(cls, v: str) -> str:
        module, sep, name = v.partition(":")
        if not (module and sep and name):
            raise ValueError(f"expected 'module:Class', got {v!r}")
        return v


class HardwareConfig(StrictModel):
    """Everything the Dynamixel backend needs; see the template ``weaver.yaml`` for each key."""

    port: str = "/dev/ttyUSB0"
    baud_rate: Literal[57600, 115200, 1000000, 2000000, 3000000, 4000000] = 1000000
    #: USB adapter latency (ms); dynamixel-sdk's packet timeout is 2 * latency + 2 ms + transfer time.
    latency_timer_ms: float = Field(16.0, gt=0.0, le=50.0)
    control_rate_hz: float = Field(WEAVER.servo_bus_rate_hz, gt=0.0, le=500.0)
    #: Return Delay Time written to every servo at start-up (us, even, 0..508).
    return_delay_us: int = Field(0, ge=0, le=508, multiple_of=2)
    legs: dict[str, dict[str, JointServo]] = Field(
        default_factory=lambda: {name: _default_leg(i + 1) for i, name in enumerate(LEG_NAMES)})
    #: Servo type of each joint (table III).
    joint_servos: dict[str, str] = Field(
        default_factory=lambda: dict(zip(JOINT_NAMES, WEAVER.joint_servos, strict=True)))
    servo_types: dict[str, ServoType] = Field(default_factory=_default_servo_types)
    joint_limits_deg: dict[str, FloatPair] = Field(default_factory=_default_limits)
    #: Largest change of a goal position from one tick to the next (deg). 10 deg at 38 Hz is 380 deg/s: above
    #: the MX-106 no-load speed (330 deg/s) and the tripod gait's swing peaks (~9 deg/tick), below a wild jump.
    max_goal_step_deg: float = Field(10.0, gt=0.0, le=30.0)
    imu: ImuConfig | None = None
    #: What a stop, Ctrl-C or fault leaves the servos in until exit (exit always turns torque off).
    safe_state: Literal["hold", "torque_off"] = "hold"
    #: Failed sync reads/writes retried this many times within a tick. Each failed attempt costs the packet
    #: timeout plus one latency period (~50 ms at latency_timer_ms 16, ~10 ms at 1).
    comm_retries: int = Field(1, ge=0, le=10)
    #: Ticks without a complete read tolerated for this long (s), then a safe stop.
    comm_failure_window_s: float = Field(0.2, ge=0.0, le=2.0)
    #: Warn above the first, safe stop above the second (deg C).
    temperature_limits_c: FloatPair = (65.0, 75.0)
    #: Safe stop outside [low, high] (V) of the Present Input Voltage.
    voltage_limits_v: FloatPair = (12.8, 16.8)
    #: A servo that receives no packet for this long (ms, multiple of 20, 0 = off) stops where it is, keeps
    #: torque ON and refuses goals until re-armed (MX 2.0 firmware, e-manual Bus Watchdog(98)); the adapter
    #: then sees Bus Watchdog = -1 and stops the run.
    bus_watchdog_ms: int = Field(100, ge=0, le=2540, multiple_of=20)
    #: Overrun policy (D-202): a late tick is skipped, never caught up; this many overruns in a row end the
    #: run with a safe stop (0 = never).
    overrun_stop_after: int = Field(0, ge=0, le=100000)

    @field_validator("legs")
    @classmethod
    def _all_legs_and_joints(cls, legs: dict[str, dict[str, JointServo]]) -> dict[str, dict[str, JointServo]]:
        if set(legs) != set(LEG_NAMES):
            raise ValueError(f"needs exactly the legs {list(LEG_NAMES)}, got {sorted(legs)}")
        for name, joints in legs.items():
            if set(joints) != set(JOINT_NAMES):
                raise ValueError(f"{name} needs exactly the joints {list(JOINT_NAMES)}, got {sorted(joints)}")
        return legs

    @field_validator("joint_servos")
    @classmethod
    def _joint_servo_names(cls, v: dict[str, str]) -> dict[str, str]:
        if set(v) != set(JOINT_NAMES):
            raise ValueError(f"needs exactly the joints {list(JOINT_NAMES)}")
        return v

    @field_validator("joint_limits_deg")
    @classmethod
    def _limits_ordered(cls, v: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
        if set(v) != set(JOINT_NAMES):
            raise ValueError(f"needs exactly the joints {list(JOINT_NAMES)}")
        for name, (lo, hi) in v.items():
            if not -180.0 < lo < hi < 180.0:
                raise ValueError(f"{name}: need -180 < lower < upper < 180 deg, got [{lo}, {hi}]")
        return v

    @field_validator("temperature_limits_c", "voltage_limits_v")
    @classmethod
    def _increasing_pair(cls, v: tuple[float, float]) -> tuple[float, float]:
        if not v[0] < v[1]:
            raise ValueError(f"first value must be below the second, got {list(v)}")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> HardwareConfig:
        ids = [s.id for joints in self.legs.values() for s in joints.values()]
        dupes = sorted({i for i in ids if ids.count(i) > 1})
        if dupes:
            raise ValueError(f"legs: servo IDs used twice: {dupes}")
        unknown = sorted(set(self.joint_servos.values()) - set(self.servo_types))
        if unknown:
            raise ValueError(f"joint_servos: no servo_types entry for {unknown}")
        unknown = sorted(set(self.joint_servos.values()) - set(SERVOS))
        if unknown:
            raise ValueError(f"joint_servos: the emulator and datasheet know only {sorted(SERVOS)}, not {unknown}")
        if self.bus_watchdog_ms and self.bus_watchdog_ms < 3000.0 * self.dt_s:
            raise ValueError(f"bus_watchdog_ms: {self.bus_watchdog_ms} ms is shorter than three control periods "
                             f"({3000.0 * self.dt_s:.0f} ms at {self.control_rate_hz} Hz); servos would stop mid-run")
        self._limits_reachable()
        return self

    def _limits_reachable(self) -> None:
        """Joint limits must map into the servo's 0..4095 position range for every joint."""
        for leg, joints in self.legs.items():
            for name, servo in joints.items():
                lo, hi = np.radians(self.joint_limits_deg[name])
                ticks = pr.rad_to_ticks(np.array([lo, hi]), servo.direction, servo.zero_offset_ticks)
                if ticks.min() < 0 or ticks.max() > TICKS_PER_REV - 1:
                    raise ValueError(f"legs.{leg}.{name}: joint limits map to ticks {ticks.tolist()} outside 0..4095 "
                                     "(check zero_offset_ticks)")

    # -- arrays in [leg, joint] order, SI units ---------------------------------------------------
    def _per_joint(self, attr: str) -> np.ndarray:
        return np.array([[getattr(self.legs[leg][j], attr) for j in JOINT_NAMES] for leg in LEG_NAMES])

    def id_array(self) -> np.ndarray:
        """(6, 5) servo IDs."""
        return self._per_joint("id").astype(int)

    def direction_array(self) -> np.ndarray:
        """(6, 5) mounting directions, +1 or -1."""
        return self._per_joint("direction").astype(int)

    def zero_offset_array(self) -> np.ndarray:
        """(6, 5) zero offsets in ticks."""
        return self._per_joint("zero_offset_ticks").astype(int)

    def servo_spec_array(self) -> list[list[ServoSpec]]:
        """[leg][joint] datasheet spec of each servo (the emulator's model)."""
        return [[SERVOS[self.joint_servos[j]] for j in JOINT_NAMES] for _ in LEG_NAMES]

    def model_number_array(self) -> np.ndarray:
        """(6, 5) model numbers expected at ping."""
        row = [self.servo_types[self.joint_servos[j]].model_number for j in JOINT_NAMES]
        return np.tile(row, (N_LEGS, 1)).astype(int)

    def k_c_array(self) -> np.ndarray:
        """(6, 5) torque gains k_C in Nm/A."""
        row = [self.servo_types[self.joint_servos[j]].k_c_nm_per_a for j in JOINT_NAMES]
        return np.tile(row, (N_LEGS, 1))

    def joint_limits_rad(self) -> tuple[np.ndarray, np.ndarray]:
        """(6, 5) lower and upper joint limits in rad."""
        lim = np.radians([self.joint_limits_deg[j] for j in JOINT_NAMES])  # (5, 2)
        return np.tile(lim[:, 0], (N_LEGS, 1)), np.tile(lim[:, 1], (N_LEGS, 1))

    @property
    def max_goal_step_rad(self) -> float:
        return float(np.radians(self.max_goal_step_deg))

    @property
    def dt_s(self) -> float:
        """Control period (s)."""
        return 1.0 / self.control_rate_hz

    def joint_name(self, dxl_id: int) -> str:
        """``"front_left.coxa"`` for a servo ID, or ``"id 99"`` if it is not configured."""
        for leg, joints in self.legs.items():
            for name, servo in joints.items():
                if servo.id == dxl_id:
                    return f"{leg}.{name}"
        return f"id {dxl_id}"
