"""The sections of a scenario file other than the terrain: start pose, command, gait, simulation rates
and sensors, goal, termination, operator and run-to-run spread (pydantic models, strict).

Angles are given in degrees (the user's edge) in fields named ``*_deg``; ``*_rad`` properties give
them in radians. ``start`` is in the world frame 0, ``command`` a body-frame-1 velocity.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, ValidationInfo, field_validator, model_validator

from weaver_sandbox.config.loader import show_value
from weaver_sandbox.core import paper
from weaver_sandbox.core.gait.patterns import DEFAULT_STEP_HEIGHT_M, pattern_problems
from weaver_sandbox.core.params import StrictModel
from weaver_sandbox.sim.engine import REFERENCE_PHYSICS_RATE_HZ


def finite_tree(value: Any, path: str = "") -> None:
    """Raise ValueError if a nested mapping/list holds a NaN or infinite float."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"value at '{path or '.'}' must be a finite number (got {value})")
    if isinstance(value, Mapping):
        for k, v in value.items():
            finite_tree(v, f"{path}.{k}" if path else str(k))
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            finite_tree(v, f"{path}.{i}" if path else str(i))



class Start(StrictModel):
    """Start pose in the world frame 0: body centre above (x_m, y_m), heading yaw_deg about z0."""

    x_m: float = Field(0.0, ge=-100, le=100)
    y_m: float = Field(0.0, ge=-100, le=100)
    yaw_deg: float = Field(0.0, ge=-360, le=360)

    @property
    def yaw_rad(self) -> float:
        return math.radians(self.yaw_deg)


class Command(StrictModel):
    """Commanded body velocity in body frame 1, reached over ``ramp_s`` at start (and left over
    ``ramp_s`` before the end) for a smooth start and stop."""

    forward_mps: float = Field(0.1, ge=-0.5, le=0.5, description="along x1 (m/s)")
    lateral_mps: float = Field(0.0, ge=-0.5, le=0.5, description="along y1 (m/s)")
    yaw_rate_deg_s: float = Field(0.0, ge=-90, le=90, description="about z1 (deg/s)")
    ramp_s: float = Field(1.0, ge=0, le=60, description="smooth start/stop time (s)")

    @property
    def yaw_rate_rad_s(self) -> float:
        return math.radians(self.yaw_rate_deg_s)


class Gait(StrictModel):
    """Gait settings. ``duty_factor`` null means the pattern's own (tripod 1/2, ripple 2/3, wave 5/6);
    ``custom`` needs both ``duty_factor`` and six ``phase_offsets`` in [0, 1), legs in paper order."""

    pattern: Literal["tripod", "wave", "ripple", "custom"] = "tripod"
    stride_frequency_hz: float = Field(1.0, gt=0, le=5)
    step_height_m: float = Field(DEFAULT_STEP_HEIGHT_M, gt=0, le=0.15)
    duty_factor: float | None = Field(None, gt=0, lt=1)
    phase_offsets: list[Annotated[float, Field(ge=0, lt=1)]] | None = Field(None, min_length=6, max_length=6)

    @model_validator(mode="after")
    def _pattern_rule(self) -> Gait:
        from weaver_sandbox.config.controller import _error

        problems = pattern_problems(self.pattern, self.duty_factor, self.phase_offsets)
        if problems:
            raise ValidationError.from_exception_data(
                "gait", [_error((key,), getattr(self, key), problem) for key, problem in problems])
        return self


class Imu(StrictModel):
    """IMU model: roll and pitch at ``rate_hz`` with white noise and a constant bias."""

    rate_hz: float = Field(paper.IMU_RATE_HZ, gt=0, le=1000)
    noise_std_deg: float = Field(0.1, ge=0, le=10)
    bias_deg: list[Annotated[float, Field(ge=-10, le=10)]] = Field(
        default_factory=lambda: [0.0, 0.0], min_length=2, max_length=2, description="roll, pitch bias (deg)"
    )

    @property
    def noise_std_rad(self) -> float:
        return math.radians(self.noise_std_deg)

    @property
    def bias_rad(self) -> tuple[float, float]:
        return (math.radians(self.bias_deg[0]), math.radians(self.bias_deg[1]))


class Servo(StrictModel):
    """Dynamixel position PID gains in control-table units (0..16383) and current-reading noise."""

    p_gain: int = Field(850, ge=0, le=16383)
    i_gain: int = Field(0, ge=0, le=16383)
    d_gain: int = Field(0, ge=0, le=16383)
    current_noise_a: float = Field(0.01, ge=0, le=1, description="std of present current noise (A)")


class PhysicsUncertainty(StrictModel):
    """Scale factors (1 = the sourced value) on the servo parameters whose sources leave them
    uncertain, for sensitivity sweeps; values and uncertainty ranges: docs/parameters.md.

    ``thermal_resistance_scale`` multiplies both thermal resistances (winding-housing,
    housing-ambient), ``thermal_capacity_scale`` both heat capacities; ``gear_friction_scale`` every
    term of the identified gearbox friction budget (K_c, K_cs and the load terms K_m, K_e, K_ms, K_es,
    K_mq, K_eq), ``gear_viscous_scale`` its viscous K_v. The feet's friction coefficients are scaled
    by ``terrain.friction`` (Bullet multiplies it with each foot's mu_s / mu_k).
    """

    thermal_resistance_scale: float = Field(1.0, ge=0.25, le=4, description="x Rth of every motor (-)")
    thermal_capacity_scale: float = Field(1.0, ge=0.25, le=4, description="x heat capacity of every motor (-)")
    gear_friction_scale: float = Field(1.0, ge=0.25, le=4, description="x gearbox friction budget terms (-)")
    gear_viscous_scale: float = Field(1.0, ge=0.25, le=4, description="x gearbox viscous friction K_v (-)")

    def servo_scales(self) -> dict[str, float]:
        """The factors as keyword arguments of :func:`weaver_sandbox.core.dynamixel.identified.scaled_parameters`."""
        return {"thermal_resistance": self.thermal_resistance_scale, "thermal_capacity": self.thermal_capacity_scale,
                "gear_friction": self.gear_friction_scale, "gear_viscous": self.gear_viscous_scale}


class Sim(StrictModel):
    """Simulation rates and Bullet's solver. The physics rate must be an integer multiple of the control
    rate, so each control period is a whole number of physics steps (default 1140 Hz = 30 x the 38 Hz
    servo bus). ``solver_iterations``, ``erp``, ``contact_erp``, ``friction_erp`` and ``global_cfm`` are
    Bullet's (:class:`weaver_sandbox.sim.engine.EngineSettings`, defaults = PyBullet's own).

    ``profile`` names a preset (:data:`weaver_sandbox.sim.engine.PROFILES`): ``reference``
    (:data:`~weaver_sandbox.sim.engine.REFERENCE_PHYSICS_RATE_HZ`, Bullet's defaults) or ``fast``. A profile
    sets the physics rate and the solver keys and wins over
    the same keys written in the file or set by an override, so ``sim.profile=fast`` switches any
    scenario; ``null`` (default) uses the keys as written.
    """

    profile: str | None = Field(None, description="named preset: reference | fast; null = keys as written")
    physics_rate_hz: float = Field(REFERENCE_PHYSICS_RATE_HZ, ge=100, le=20000)
    control_rate_hz: float = Field(paper.SERVO_BUS_RATE_HZ, gt=0, le=1000, validate_default=True)
    solver_iterations: int = Field(50, ge=1, le=1000, description="Bullet numSolverIterations")
    erp: float = Field(0.2, ge=0, le=1, description="Bullet erp (joint constraints)")
    contact_erp: float = Field(0.08, ge=0, le=1, description="Bullet contactERP")
    friction_erp: float = Field(0.2, ge=0, le=1, description="Bullet frictionERP")
    global_cfm: float = Field(0.0, ge=0, le=1, description="Bullet globalCFM")
    imu: Imu = Field(default_factory=Imu, validate_default=True)
    servo: Servo = Field(default_factory=Servo)
    uncertainty: PhysicsUncertainty = Field(default_factory=PhysicsUncertainty)

    @model_validator(mode="before")
    @classmethod
    def _apply_profile(cls, data: Any) -> Any:
        from weaver_sandbox.sim.engine import PROFILES

        if not isinstance(data, Mapping) or data.get("profile") is None:
            return data
        name = data["profile"]
        if not isinstance(name, str) or name not in PROFILES:
            raise ValueError(f"profile {show_value(name)} is unknown (known: {', '.join(PROFILES)})")
        return {**data, **PROFILES[name]}

    @field_validator("control_rate_hz")
    @classmethod
    def _divides_physics(cls, v: float, info: ValidationInfo) -> float:
        physics = info.data.get("physics_rate_hz")
        if physics is not None:
            ratio = physics / v
            if ratio < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
                raise ValueError(
                    f"physics_rate_hz ({show_value(physics)}) must be an integer multiple of control_rate_hz "
                    f"({show_value(v)}); ratio is {ratio:.4g}"
                )
        return v

    @field_validator("imu")
    @classmethod
    def _imu_not_above_physics(cls, v: Imu, info: ValidationInfo) -> Imu:
        physics = info.data.get("physics_rate_hz")
        if physics is not None and v.rate_hz > physics:
            raise ValueError(f"rate_hz ({show_value(v.rate_hz)}) must be <= physics_rate_hz ({show_value(physics)})")
        return v

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return round(self.physics_rate_hz / self.control_rate_hz)

    @property
    def physics_dt_s(self) -> float:
        return 1.0 / self.physics_rate_hz

    @property
    def control_dt_s(self) -> float:
        return self.substeps / self.physics_rate_hz

    @property
    def engine(self):
        """The solver keys as :class:`weaver_sandbox.sim.engine.EngineSettings`."""
        from weaver_sandbox.sim.engine import EngineSettings

        return EngineSettings(self.solver_iterations, self.erp, self.contact_erp, self.friction_erp,
                              self.global_cfm)


class Goal(StrictModel):
    """Optional goal: travelling ``distance_m`` (horizontal, from the start) ends the run as goal_reached."""

    distance_m: float | None = Field(None, gt=0, le=1000)


class Termination(StrictModel):
    """When a run ends early: body tilt against gravity above ``max_tilt_deg`` (fell), or less than
    ``stuck_distance_m`` of progress over the last ``stuck_time_s`` (stuck)."""

    max_tilt_deg: float = Field(60.0, gt=0, le=90)
    stuck_time_s: float = Field(8.0, gt=0, le=36000)
    stuck_distance_m: float = Field(0.02, ge=0, le=10)

    @property
    def max_tilt_rad(self) -> float:
        return math.radians(self.max_tilt_deg)



class OperatorSelection(StrictModel):
    """The operator (command-layer plug-in, :mod:`weaver_sandbox.core.operators`): ``name`` from the
    operator registry (``none``, ``heading``, ``course``), ``params`` checked against its ``Params``."""

    name: str = Field("none", min_length=1, description="operator plug-in name")
    params: dict[str, Any] = Field(default_factory=dict)

    @field_validator("params")
    @classmethod
    def _finite(cls, v: dict[str, Any]) -> dict[str, Any]:
        finite_tree(v)
        return v

    @model_validator(mode="after")
    def _plugin_accepts_params(self) -> OperatorSelection:
        from weaver_sandbox.config.controller import _error, _param_errors
        from weaver_sandbox.core.operators import REGISTRY

        try:
            cls = REGISTRY.load(self.name)
        except ValueError as exc:
            raise ValidationError.from_exception_data("operator", [_error(("name",), self.name, str(exc))]) from None
        errors = _param_errors(cls.Params, self.params, "params", f"operator {self.name!r}")
        if errors:
            raise ValidationError.from_exception_data("operator", errors)
        return self


class Spread(StrictModel):
    """Run-to-run variation of a repetition, each drawn from the run's seed (uniform within +-):
    start pose (``start_xy_m`` on x0 and y0, ``start_yaw_deg``: a person setting the robot down on the
    start mark) and per-servo scale of torque constant and winding resistance (``servo_*_tolerance``,
    fraction). Zero switches a source off. Assumed values: D-041 (docs/design/studies.md)."""

    start_xy_m: float = Field(0.03, ge=0, le=0.5, description="start position jitter, +- (m)")
    start_yaw_deg: float = Field(3.0, ge=0, le=30, description="start heading jitter, +- (deg)")
    servo_kt_tolerance: float = Field(0.1, ge=0, le=0.5, description="torque constant spread, +- fraction")
    servo_resistance_tolerance: float = Field(0.1, ge=0, le=0.5, description="winding resistance spread, +- fraction")

    @property
    def start_yaw_rad(self) -> float:
        return math.radians(self.start_yaw_deg)
