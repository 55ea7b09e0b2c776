"""Gait patterns (duty factor, per-leg phase offsets), the gait parameters and the velocity command.

Phases are fractions of a stride: a leg's phase ``phi = (phi_global + offset) mod 1``, in stance for
``phi < duty`` and in swing for ``duty <= phi < 1``; duty factor = T_stance / T_stride. SI units.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from weaver_sandbox.core.robot import N_LEGS


@dataclass(frozen=True)
class GaitPattern:
    """Duty factor and per-leg phase offsets (legs in paper order 1..6, fractions of a stride)."""

    duty_factor: float
    phase_offsets: tuple[float, ...]

    def __post_init__(self) -> None:
        if not 0.0 < self.duty_factor < 1.0:
            raise ValueError(f"duty_factor must be in (0, 1), got {self.duty_factor}")
        if len(self.phase_offsets) != N_LEGS:
            raise ValueError(f"phase_offsets needs {N_LEGS} values (one per leg), got {len(self.phase_offsets)}")
        if not all(np.isfinite(o) for o in self.phase_offsets):
            raise ValueError(f"phase_offsets must be finite, got {self.phase_offsets}")


# Legs: 1 front-left, 2 middle-left, 3 rear-left, 4 front-right, 5 middle-right, 6 rear-right.
# Swing starts at the global phase (duty - offset) mod 1.
GAIT_PATTERNS: Mapping[str, GaitPattern] = MappingProxyType(
    {
        # two alternating tripods {1, 3, 5} and {2, 4, 6}
        "tripod": GaitPattern(1 / 2, (0.0, 1 / 2, 0.0, 1 / 2, 0.0, 1 / 2)),
        # one leg at a time, back to front on the left, then on the right: 3, 2, 1, 6, 5, 4
        "wave": GaitPattern(5 / 6, (3 / 6, 4 / 6, 5 / 6, 0.0, 1 / 6, 2 / 6)),
        # OpenSHC's ripple, stance:swing:offset = 4:2:1: each side a back-to-front wave, the sides half
        # a stride apart; swing starts 3, 4, 2, 6, 1, 5 every sixth of a stride, two legs in the air
        "ripple": GaitPattern(2 / 3, (0.0, 1 / 3, 2 / 3, 1 / 2, 5 / 6, 1 / 6)),
    }
)


def pattern_problems(pattern: str, duty_factor: float | None,
                     phase_offsets: tuple[float, ...] | list[float] | None) -> list[tuple[str, str]]:
    """The custom-pattern rule, the one check of it (``GaitParams`` and the scenario's ``gait`` section
    both call it): ``(key, problem)`` for each part broken, empty if it holds.

    ``custom`` needs both ``duty_factor`` and ``phase_offsets``; a named pattern (:data:`GAIT_PATTERNS`)
    fixes its offsets (its duty factor may be overridden); any other name is unknown. Values are checked
    elsewhere (:class:`GaitPattern`, the file's bounds).
    """
    if pattern == "custom":
        missing = (("duty_factor", duty_factor, ""), ("phase_offsets", phase_offsets, f" ({N_LEGS} values in [0, 1))"))
        return [(key, f"required when pattern is custom{hint}") for key, value, hint in missing if value is None]
    if pattern in GAIT_PATTERNS:
        if phase_offsets is not None:
            return [("phase_offsets", f"only allowed with pattern custom (pattern is {pattern})")]
        return []
    return [("pattern", f"unknown gait pattern {pattern!r}; choose one of {sorted(GAIT_PATTERNS)} or 'custom'")]


#: Step height: the swing apex above the chord, m. No source gives Weaver's (the paper states none;
#: OpenSHC makes it a run-time setting), so the scenarios' documented 0.05 m is the one value (D-151);
#: ``config/sections.py`` imports it.
DEFAULT_STEP_HEIGHT_M = 0.05


@dataclass(frozen=True)
class GaitParams:
    """Gait parameters (SI units).

    ``pattern`` is a key of :data:`GAIT_PATTERNS` or ``"custom"``; a custom gait needs both
    ``duty_factor`` and ``phase_offsets`` (six fractions of a stride); a named one fixes the offsets
    and takes its own duty factor unless ``duty_factor`` overrides it.
    """

    pattern: str = "tripod"
    stride_frequency_hz: float = 1.0
    step_height_m: float = DEFAULT_STEP_HEIGHT_M
    #: ASSUMPTION: the leg's reach is small (femur 0.1065 m, tibia 0.088 m); 0.06 m keeps every foot of
    #: a tripod stance reachable with the tarsus vertical (tests/core/gait/test_gait.py checks it with the IK).
    max_stride_length_m: float = 0.06
    duty_factor: float | None = None
    phase_offsets: tuple[float, ...] | None = None
    max_accel_mps2: float = 0.15
    max_yaw_accel_rad_s2: float = 0.8
    #: Rate at which a leg's step height follows a change (obstacle reflex), m/s: keeps z continuous.
    step_height_rate_mps: float = 0.3
    late_liftoff_max: float = 0.5

    def __post_init__(self) -> None:
        problems = pattern_problems(self.pattern, self.duty_factor, self.phase_offsets)
        if problems:
            raise ValueError("; ".join(f"{key}: {problem}" for key, problem in problems))
        duty, offsets = self.duty_factor, self.phase_offsets
        if duty is not None:  # the values (custom: both are given, the rule above holds)
            named = GAIT_PATTERNS.get(self.pattern)
            GaitPattern(float(duty), named.phase_offsets if named else tuple(float(o) for o in offsets or ()))
        for name in ("stride_frequency_hz", "max_stride_length_m", "max_accel_mps2", "max_yaw_accel_rad_s2",
                     "step_height_rate_mps"):
            if not getattr(self, name) > 0:
                raise ValueError(f"gait parameter {name} must be > 0, got {getattr(self, name)}")
        if not self.step_height_m >= 0:
            raise ValueError(f"gait parameter step_height_m must be >= 0, got {self.step_height_m}")
        if not 0.0 <= self.late_liftoff_max < 1.0:
            raise ValueError(f"gait parameter late_liftoff_max must be in [0, 1), got {self.late_liftoff_max}")

    @property
    def gait_pattern(self) -> GaitPattern:
        if self.pattern == "custom":
            assert self.duty_factor is not None and self.phase_offsets is not None  # __post_init__ checked
            return GaitPattern(float(self.duty_factor), tuple(float(o) % 1.0 for o in self.phase_offsets))
        named = GAIT_PATTERNS[self.pattern]
        if self.duty_factor is not None:
            return GaitPattern(float(self.duty_factor), named.phase_offsets)
        return named

    @property
    def stride_period_s(self) -> float:
        return 1.0 / self.stride_frequency_hz

    @property
    def stance_duration_s(self) -> float:
        return self.gait_pattern.duty_factor / self.stride_frequency_hz

    @property
    def swing_duration_s(self) -> float:
        return (1.0 - self.gait_pattern.duty_factor) / self.stride_frequency_hz


@dataclass(frozen=True)
class VelocityCommand:
    """Body velocity command in the gait frame: forward (x1) and lateral (y1, left) in m/s, yaw rate
    about z1 in rad/s (counter-clockwise seen from above)."""

    forward_mps: float = 0.0
    lateral_mps: float = 0.0
    yaw_rate_rad_s: float = 0.0

    def as_array(self) -> np.ndarray:
        return np.array([self.forward_mps, self.lateral_mps, self.yaw_rate_rad_s], dtype=float)
