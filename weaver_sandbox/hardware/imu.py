"""The IMU plug-in of the hardware backend: a reading, the protocol a plug-in follows, and its loader."""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from weaver_sandbox.hardware.config import HardwareConfig, HardwareConfigError


@dataclass(frozen=True)
class ImuReading:
    """One IMU sample: roll and pitch of body frame 1 (rad), body angular rate (rad/s, (3,))."""

    roll_rad: float
    pitch_rad: float
    rate_rad_s: np.ndarray


@runtime_checkable
class ImuSource(Protocol):
    """An IMU plug-in (config ``imu.plugin: "module:Class"``)."""

    def read(self) -> ImuReading:
        """The latest sample; called once per control tick, must not block for long."""
        ...


def load_imu(config: HardwareConfig, source: str = "config") -> ImuSource | None:
    """Construct the configured IMU plug-in, or None. Raises :class:`HardwareConfigError` (one line
    ``SOURCE: imu.plugin: PROBLEM`` or ``SOURCE: imu.options: PROBLEM``; ``source``: the config file)."""
    from weaver_sandbox.core.errors import one_line

    if config.imu is None:
        return None
    plugin = config.imu.plugin
    module_name, _, class_name = plugin.partition(":")
    if module_name.endswith(".py") or "/" in module_name:
        raise HardwareConfigError(f"{source}: imu.plugin: {plugin!r} names a file; the IMU plug-in is an "
                                  "importable 'module:Class'")
    try:
        cls = getattr(importlib.import_module(module_name), class_name)
    except Exception as exc:  # noqa: BLE001 -- importing a user's module may raise anything: one line
        raise HardwareConfigError(f"{source}: imu.plugin: cannot load {plugin!r}: {one_line(exc, 300)}") from None
    if not isinstance(cls, type):
        raise HardwareConfigError(f"{source}: imu.plugin: {plugin} is not a class")
    try:
        imu = cls(**config.imu.options)
    except TypeError as exc:
        raise HardwareConfigError(f"{source}: imu.options: {plugin} rejected them: {one_line(exc, 300)}") from None
    except Exception as exc:  # noqa: BLE001 -- a user's plug-in may raise anything: one line, not a traceback
        raise HardwareConfigError(f"{source}: imu.options: {plugin} failed to start: "
                                  f"{type(exc).__name__}: {one_line(exc, 300)}") from None
    if not isinstance(imu, ImuSource):
        raise HardwareConfigError(f"{source}: imu.plugin: {plugin} has no read() method")
    return imu
