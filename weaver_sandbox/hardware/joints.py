"""Servos to joints: IDs, directions, zero offsets and limits of a config, and the decoding of a tick.

:class:`JointMap` holds the (6, 5) arrays of a :class:`~weaver_sandbox.hardware.config.HardwareConfig`
in [leg, joint] order and the flat servo order (row-major) every bus exchange uses.
:func:`decode_block` turns one tick's indirect blocks into an
:class:`~weaver_sandbox.core.interface.Observation` (rad, A, Nm; joint frame) and a :class:`BusStatus`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from weaver_sandbox.core.dynamixel.units import CURRENT_UNIT_A, VOLTAGE_UNIT_V
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.bus import TICK_LAYOUT, tick_offsets
from weaver_sandbox.hardware.config import HardwareConfig
from weaver_sandbox.hardware.protocol import Addr
from weaver_sandbox.hardware.safety import GoalLimits, StatusLimits


@dataclass
class BusStatus:
    """Status of the last tick, (6, 5) arrays: error bits, deg C, V, torque on, watchdog expired."""

    t_s: float
    hardware_error: np.ndarray
    temperature_c: np.ndarray
    voltage_v: np.ndarray
    torque_enabled: np.ndarray
    watchdog_expired: np.ndarray
    stale: bool = False

    def flat(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The five status arrays flattened in joint order (``safety.check_status``'s arguments)."""
        return (self.hardware_error.ravel(), self.temperature_c.ravel(), self.voltage_v.ravel(),
                self.torque_enabled.ravel(), self.watchdog_expired.ravel())


class JointMap:
    """The servo <-> joint mapping and the limits of one config (arrays (6, 5); ``ids``/``names`` flat)."""

    def __init__(self, config: HardwareConfig) -> None:
        self.config = config
        self.id_grid = config.id_array()
        self.ids = [int(i) for i in self.id_grid.ravel()]
        self.names = [config.joint_name(i) for i in self.ids]
        self.direction = config.direction_array()
        self.zero = config.zero_offset_array()
        self.k_c = config.k_c_array()
        self.models = [int(m) for m in config.model_number_array().ravel()]
        lower, upper = config.joint_limits_rad()
        self.limits = GoalLimits(lower, upper, config.max_goal_step_rad)
        tick_a = pr.rad_to_ticks(lower, self.direction, self.zero)
        tick_b = pr.rad_to_ticks(upper, self.direction, self.zero)
        self.tick_low, self.tick_high = np.minimum(tick_a, tick_b), np.maximum(tick_a, tick_b)
        self.status_limits = StatusLimits(*config.temperature_limits_c, *config.voltage_limits_v)

    def label(self, dxl_id: int) -> str:
        """``"id 23 (middle_left.femur)"``."""
        return f"id {dxl_id} ({self.config.joint_name(dxl_id)})"

    def to_ticks(self, q_rad: np.ndarray) -> np.ndarray:
        """(6, 5) joint angles (rad) to goal ticks."""
        return pr.rad_to_ticks(q_rad, self.direction, self.zero)

    def to_rad(self, ticks, k: int | None = None):
        """Ticks to joint angles (rad): (6, 5) arrays, or one servo at flat index ``k``."""
        if k is None:
            return pr.ticks_to_rad(ticks, self.direction, self.zero)
        return pr.ticks_to_rad(ticks, self.direction.ravel()[k], self.zero.ravel()[k])

    def outside_limits(self, q_rad: np.ndarray) -> list[str]:
        """The joints of a (6, 5) pose outside their limits, as ``name at X deg``."""
        lim = self.limits
        outside = np.argwhere((q_rad < lim.lower_rad) | (q_rad > lim.upper_rad))
        return [f"{self.names[5 * a + b]} at {np.degrees(q_rad[a, b]):.1f} deg" for a, b in outside]


def decode_block(joints: JointMap, block: dict[int, bytes], t_s: float) -> tuple[Observation, BusStatus]:
    """One tick's indirect blocks (id -> bytes of :data:`TICK_LAYOUT`) as an observation and a status."""
    raw = np.array([list(block[i]) for i in joints.ids], dtype=np.int64)  # (30, 12)
    off = tick_offsets()

    def field_(addr: Addr, signed: bool = False) -> np.ndarray:
        size, k = dict(TICK_LAYOUT)[addr], off[addr]
        value = sum((raw[:, k + b] << (8 * b) for b in range(1, size)), start=raw[:, k])
        return (pr.to_signed(value, 8 * size) if signed else value).reshape(6, 5)

    q = joints.to_rad(field_(Addr.PRESENT_POSITION, True))
    current = joints.direction * field_(Addr.PRESENT_CURRENT, True) * CURRENT_UNIT_A
    obs = Observation(t_s=t_s, q_rad=q, current_a=current, torque_nm=joints.k_c * current)
    status = BusStatus(
        t_s, field_(Addr.HARDWARE_ERROR_STATUS), field_(Addr.PRESENT_TEMPERATURE).astype(float),
        field_(Addr.PRESENT_INPUT_VOLTAGE) * VOLTAGE_UNIT_V, field_(Addr.TORQUE_ENABLE) == 1,
        field_(Addr.BUS_WATCHDOG) == 0xFF)
    return obs, status
