"""The shared parts of every terrain type: the strict pydantic base of the config classes and the
layered terrain body (components whose upper envelope is the ground).

A terrain type is one class deriving from :class:`LayeredTerrain` with a ``Config`` class deriving
from :class:`TerrainConfig`; see :mod:`weaver_sandbox.sim.terrain` for how types are registered.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
from pydantic import Field, ValidationError, model_validator
from pydantic_core import InitErrorDetails

from weaver_sandbox.core.params import StrictModel
from weaver_sandbox.sim.terrain.components import Client, Segment
from weaver_sandbox.sim.terrain.extent import SurfaceExtent

#: Most bodies a random terrain may create (stones, blocks), so contact handling stays fast.
MAX_TERRAIN_BODIES = 400
#: Most vertices of a heightfield grid.
MAX_HEIGHTFIELD_VERTICES = 250_000


class TerrainConfig(StrictModel):
    """Strict base of a terrain type's config: unknown keys rejected, no type coercion (an int is
    accepted for a float), NaN and inf rejected, immutable. ``type`` is the registry name (or
    ``"module:Class"`` / ``"file.py:Class"`` target) the scenario selected the type by."""

    #: Coulomb friction coefficient of every surface of the terrain. PyBullet multiplies the two
    #: bodies' coefficients, so with feet at 1.0 this is the foot-ground coefficient. 1.0 stands for
    #: the paper's rubber feet on carpet.
    friction: float = Field(1.0, gt=0, le=3, description="Coulomb friction coefficient (-)")
    type: str = Field("flat", min_length=1, description="terrain type name or target")

    def __reduce__(self) -> tuple[Any, ...]:
        # Pickled by type and values, so a worker process imports a file plug-in's module by its target.
        return (_rebuild_config, (self.model_dump(),))


def _rebuild_config(data: dict[str, Any]) -> TerrainConfig:
    from weaver_sandbox.sim.terrain.registry import load

    return load(data["type"]).Config.model_validate(data)


class FieldConfig(TerrainConfig):
    """A rectangular field x0 in [start_x_m, start_x_m + length_m], y0 in [-width_m/2, width_m/2]
    (world frame 0), flat ground around it."""

    #: (minimum field, maximum field) pairs: a maximum must not lie below its minimum.
    ORDERED: ClassVar[tuple[tuple[str, str], ...]] = ()
    #: (field blamed, count(config) -> bodies or vertices, message with {n} and {limit}, limit): a
    #: layout too big to simulate fast is rejected at load.
    LIMIT: ClassVar[tuple[str, Callable[[Any], int], str, int] | None] = None

    start_x_m: float = Field(0.6, ge=-50, le=50, description="world x where the field begins (m)")
    length_m: float = Field(2.0, gt=0, le=20, description="extent along x0 (m)")
    width_m: float = Field(1.5, gt=0, le=20, description="extent along y0, centred on y0 = 0 (m)")

    @model_validator(mode="after")
    def _buildable(self) -> FieldConfig:
        errors = [_value_error(high, getattr(self, high), f"must be >= {low} ({getattr(self, low)}) "
                               f"(got {getattr(self, high)})")
                  for low, high in self.ORDERED if getattr(self, high) < getattr(self, low)]
        if self.LIMIT is not None:
            field, count, message, limit = self.LIMIT
            n = count(self)
            if n > limit:
                errors.append(_value_error(field, getattr(self, field), message.format(n=n, limit=limit)))
        if errors:
            raise ValidationError.from_exception_data(type(self).__name__, errors)
        return self


def _value_error(field: str, value: Any, message: str) -> InitErrorDetails:
    return {"type": "value_error", "loc": (field,), "input": value, "ctx": {"error": ValueError(message)}}


@dataclass(frozen=True)
class FieldExtent:
    """A rectangle x0 in [start_x_m, start_x_m + length_m], |y0| <= width_m / 2 (world, m)."""

    start_x_m: float = 0.6
    length_m: float = 2.0
    width_m: float = 1.5

    @classmethod
    def of(cls, config: Any) -> FieldExtent:
        return cls(config.start_x_m, config.length_m, config.width_m)

    def surface(self) -> SurfaceExtent:
        """The field as a :class:`SurfaceExtent` (the flat floor around it is not the field)."""
        half = self.width_m / 2
        return SurfaceExtent.box((self.start_x_m, self.start_x_m + self.length_m), (-half, half))


class LayeredTerrain:
    """Shared body of the terrain types: a tuple of components, ground height = their maximum."""

    #: The validated config class of this type (the scenario's ``terrain`` section).
    Config: ClassVar[type[TerrainConfig]]
    segments: tuple[Segment, ...] = ()

    def __init__(self, friction: float) -> None:
        if not (math.isfinite(friction) and friction > 0):
            raise ValueError(f"friction must be a positive finite number, got {friction}")
        self.friction = float(friction)
        self._components: tuple[Any, ...] | None = None

    @property
    def segments_x_m(self) -> dict[str, tuple[float, float]]:
        """Segment name -> (x_min_m, x_max_m), world x0 (m)."""
        return {seg.name: (seg.x_min_m, seg.x_max_m) for seg in self.segments}

    def surface_extent(self) -> SurfaceExtent | None:
        """Where the terrain's surface is (world plane, m); None for an unbounded floor. The default is
        the field of types with a :class:`FieldExtent` ``extent`` attribute, else None."""
        field = getattr(self, "extent", None)
        return field.surface() if isinstance(field, FieldExtent) else None

    def extent_xy_m(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """((x_min, x_max), (y_min, y_max)) bounds of :meth:`surface_extent` (m), None if unbounded."""
        ext = self.surface_extent()
        return None if ext is None else ext.xy_bounds_m()

    def layout(self) -> tuple[Any, ...]:
        """The components drawn by the last :meth:`regenerate` (RuntimeError before it)."""
        if self._components is None:
            raise RuntimeError(f"{type(self).__name__}: call regenerate(rng) before build() or height_at()")
        return self._components

    @classmethod
    def from_config(cls, config: Any, start: Any = None) -> LayeredTerrain:
        """The terrain of a validated :attr:`Config`; ``start`` (``x_m``, ``y_m``, ``yaw_rad``) is the
        start pose, for types laid out relative to it."""
        raise NotImplementedError

    def regenerate(self, rng: np.random.Generator) -> None:
        """Draw the random layout from ``rng`` (deterministic types ignore it)."""
        raise NotImplementedError

    def build(self, client: Client) -> list[int]:
        """Create the bodies in ``client``; returns their ids in creation order."""
        ids: list[int] = []
        for component in self.layout():
            ids.extend(component.build(client, self.friction))
        return ids

    def height_at(self, x_m: float | np.ndarray, y_m: float | np.ndarray) -> float | np.ndarray:
        """Ground height (m, world z0) at world (x_m, y_m); floats for scalars, arrays broadcast."""
        x, y = np.broadcast_arrays(np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float))
        x, y = np.atleast_1d(x), np.atleast_1d(y)
        h = np.zeros(x.shape)
        for component in self.layout():
            np.maximum(h, component.heights(x, y), out=h)
        return float(h[0]) if np.ndim(x_m) == 0 and np.ndim(y_m) == 0 else h.reshape(np.broadcast(x_m, y_m).shape)


class TerrainClass(Protocol):
    """A terrain type as the registry hands it out (the class object): its ``Config`` class and the
    :meth:`LayeredTerrain.from_config` constructor (a type need not derive from :class:`LayeredTerrain`
    if it provides the same API)."""

    Config: type[TerrainConfig]
    __name__: str

    def from_config(self, config: Any, start: Any = None) -> LayeredTerrain: ...
