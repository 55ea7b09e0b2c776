"""The terrain-type registry (:class:`weaver_sandbox.core.plugins.PluginRegistry`, entry-point group
``weaver_sandbox.terrains``): a scenario's ``terrain.type`` names a built-in type, a registered or
installed one, or a ``"module:Class"`` / ``"file.py:Class"`` target. The class derives from
:class:`~weaver_sandbox.sim.terrain.base.LayeredTerrain` (or provides the same API) and carries its
validated config class as ``Config``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from pydantic import ValidationError
from pydantic_core import InitErrorDetails

from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.plugins import PluginRegistry
from weaver_sandbox.sim.terrain.base import TerrainClass, TerrainConfig

ENTRY_POINT_GROUP = "weaver_sandbox.terrains"
_API = ("from_config", "regenerate", "build", "height_at")


def _check_class(cls: type, shown: str) -> None:
    config = getattr(cls, "Config", None)
    if not (isinstance(config, type) and issubclass(config, TerrainConfig)):
        raise InputError(f"terrain type {shown!r}: class {getattr(cls, '__name__', cls)!r} must set Config to a "
                         "subclass of weaver_sandbox.sim.terrain.base.TerrainConfig")
    missing = [name for name in _API if not callable(getattr(cls, name, None))]
    if missing:
        raise InputError(f"terrain type {shown!r}: class {cls.__name__} lacks {', '.join(missing)}")


#: The built-in types: module ``weaver_sandbox.sim.terrain.<name>``, class ``<Name>Terrain``.
BUILTINS = ("flat", "slope", "blocks", "rubble", "heightfield", "testbed")
#: The terrain types of this process: built-ins, plus whatever is registered at import time.
REGISTRY: PluginRegistry[TerrainClass] = PluginRegistry("terrain type", ENTRY_POINT_GROUP,
                          {name: f"weaver_sandbox.sim.terrain.{name}:{name.title()}Terrain" for name in BUILTINS},
                          _check_class)
register = REGISTRY.register
registered = REGISTRY.registered
load = REGISTRY.load


def available() -> list[str]:
    """Sorted names of the known terrain types (built-ins, registrations, installed entry points)."""
    return sorted(registered())


def _fail(kind: str, loc: tuple[str, ...], value: Any, message: str = "") -> ValidationError:
    detail: InitErrorDetails = {"type": kind, "loc": loc, "input": value}
    if message:
        detail["ctx"] = {"error": ValueError(message)}
    return ValidationError.from_exception_data("terrain", [detail])


def validate_config(value: Any) -> TerrainConfig:
    """A scenario's ``terrain`` mapping validated by the ``Config`` of the type its ``type`` names.

    Raises pydantic's ValidationError (locations inside the section, e.g. ``("angle_deg",)``), so a
    model field validated by this function reports ``terrain.angle_deg``."""
    if isinstance(value, TerrainConfig):
        return value
    if not isinstance(value, Mapping):
        raise _fail("dict_type", (), value)
    kind = value.get("type")
    if kind is None:
        raise _fail("value_error", ("type",), None, f"required key missing (one of {', '.join(available())})")
    if not isinstance(kind, str):
        raise _fail("string_type", ("type",), kind)
    try:
        cls = load(kind)
    except ValueError as exc:
        raise _fail("value_error", ("type",), kind, str(exc)) from None
    return cls.Config.model_validate(dict(value))


def make_terrain(config: Any, rng: np.random.Generator, start: Any = None) -> Any:
    """Terrain for a scenario terrain config (``config.type`` selects the class), layout drawn from
    ``rng``. ``start`` (``x_m``, ``y_m``, ``yaw_rad``, e.g. ``Scenario.start``) places the slope;
    other built-in types are fixed in the world frame."""
    terrain = load(config.type).from_config(config, start)
    terrain.regenerate(rng)
    return terrain
