"""Fault injection for the servo emulator: what a :class:`Fault` does, and its ``KIND:ID[=VALUE][@AFTER_S]`` syntax."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from weaver_sandbox.core.dynamixel.units import VOLTAGE_UNIT_V
from weaver_sandbox.core.errors import InputError
from weaver_sandbox.hardware.protocol import MAX_ID, HardwareError


class FaultKind(str, Enum):
    """What an injected :class:`Fault` does to a servo."""

    MISSING = "missing"  #: not on the bus: ignores every packet
    NO_REPLY = "no_reply"  #: executes instructions but drops its status packets (probability ``value``)
    CORRUPT_CRC = "crc"  #: status packets carry a wrong CRC (probability ``value``)
    SLOW = "slow"  #: each status packet delayed by ``value`` ms
    HW_ERROR = "hw_error"  #: Hardware Error Status bits ``value`` set (shutdown bits drop torque)
    OVERHEAT = "overheat"  #: Present Temperature forced to ``value`` deg C (default 85)
    VOLTAGE = "voltage"  #: Present Input Voltage forced to ``value`` V
    WRONG_MODEL = "wrong_model"  #: Model Number reads ``value``


_FAULT_DEFAULT = {
    FaultKind.NO_REPLY: 1.0, FaultKind.CORRUPT_CRC: 1.0, FaultKind.SLOW: 20.0,
    FaultKind.HW_ERROR: float(HardwareError.OVERLOAD), FaultKind.OVERHEAT: 85.0, FaultKind.VOLTAGE: 10.0,
    FaultKind.WRONG_MODEL: 1020.0,
}

#: The values a kind accepts: (low, high, integer only, what), from the control-table item it forces
#: (e-manual: Present Temperature 1 byte in deg C, Present Input Voltage 2 bytes in 0.1 V, Hardware Error
#: Status 1 byte, Model Number 2 bytes) or its meaning (a probability, a delay).
_FAULT_RANGE = {
    FaultKind.NO_REPLY: (0.0, 1.0, False, "a probability"),
    FaultKind.CORRUPT_CRC: (0.0, 1.0, False, "a probability"),
    FaultKind.SLOW: (0.0, math.inf, False, "a delay in ms"),
    FaultKind.HW_ERROR: (0.0, 255.0, True, "error bits"),
    FaultKind.OVERHEAT: (0.0, 255.0, False, "a temperature in deg C"),
    FaultKind.VOLTAGE: (0.0, 0xFFFF * VOLTAGE_UNIT_V, False, "a voltage in V"),
    FaultKind.WRONG_MODEL: (0.0, float(0xFFFF), True, "a model number"),
}

_HW_BIT_NAMES = {
    "voltage": HardwareError.INPUT_VOLTAGE, "overheating": HardwareError.OVERHEATING,
    "encoder": HardwareError.MOTOR_ENCODER, "shock": HardwareError.ELECTRICAL_SHOCK,
    "overload": HardwareError.OVERLOAD,
}


@dataclass(frozen=True)
class Fault:
    """One injected fault on servo ``servo_id`` (``None``: every servo), active ``after_s`` after injection.

    ``value`` depends on ``kind`` (see :class:`FaultKind`); ``None`` takes the kind's default.
    """

    kind: FaultKind
    servo_id: int | None = None
    value: float | None = None
    after_s: float = 0.0

    @property
    def amount(self) -> float:
        """``value`` or the kind's default."""
        return self.value if self.value is not None else _FAULT_DEFAULT.get(self.kind, 0.0)


def parse_fault(spec: str) -> Fault:
    """Parse ``KIND:ID[=VALUE][@AFTER_S]``, e.g. ``no_reply:23@2``, ``hw_error:11=overload``, ``slow:all=5``.

    ``ID`` is a servo ID or ``all``; a ``hw_error`` value may be a bit name (voltage, overheating,
    encoder, shock, overload) or an integer. Raises :class:`~weaver_sandbox.core.errors.InputError`
    (key ``--fault``) with the problem.
    """
    body, _, after = spec.partition("@")
    kind_text, sep, rest = body.partition(":")
    try:
        kind = FaultKind(kind_text.strip())
    except ValueError:
        names = ", ".join(k.value for k in FaultKind)
        raise InputError(f"fault {spec!r}: unknown kind {kind_text!r} (one of {names})", key="--fault") from None
    if not sep:
        raise InputError(f"fault {spec!r}: expected KIND:ID[=VALUE][@AFTER_S]", key="--fault")
    id_text, _, value_text = rest.partition("=")
    try:
        servo_id = None if id_text.strip() == "all" else int(id_text)
        if servo_id is not None and not 0 <= servo_id <= MAX_ID:
            raise ValueError(f"servo ID {servo_id} outside 0..{MAX_ID}")
        value = _parse_fault_value(kind, value_text.strip()) if value_text.strip() else None
        after_s = float(after) if after else 0.0
        if not (math.isfinite(after_s) and after_s >= 0.0):
            raise ValueError(f"@AFTER_S must be a finite number of seconds >= 0, got {after.strip()!r}")
    except ValueError as exc:  # the ID, value or time of this one spec (raised just above or by int/float)
        raise InputError(f"fault {spec!r}: {exc}", key="--fault") from None
    return Fault(kind, servo_id, value, after_s)


def _parse_fault_value(kind: FaultKind, text: str) -> float:
    if kind is FaultKind.HW_ERROR and not text.lstrip("-").isdigit():
        bits = 0
        for name in text.split("+"):
            if name not in _HW_BIT_NAMES:
                raise ValueError(f"unknown hardware error bit {name!r} (one of {', '.join(_HW_BIT_NAMES)})")
            bits |= _HW_BIT_NAMES[name]
        return float(bits)
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"the value must be a finite number, got {text!r}")
    if kind not in _FAULT_RANGE:
        raise ValueError(f"{kind.value} takes no value")
    low, high, integer, what = _FAULT_RANGE[kind]
    if not low <= value <= high or (integer and value != int(value)):
        bound = f">= {low:g}" if math.isinf(high) else f"{low:g}..{high:g}"
        raise ValueError(f"the value is {what}: {'an integer ' if integer else ''}{bound}, got {text!r}")
    return value

