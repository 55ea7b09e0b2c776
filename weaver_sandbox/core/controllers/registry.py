"""The controller plug-in registry (:class:`weaver_sandbox.core.plugins.PluginRegistry`, entry-point group
``weaver_sandbox.controllers``). :func:`weaver_sandbox.config.scenario.load_scenario` makes a relative
file target absolute when it loads a scenario (one written in the scenario file against that file's
folder, one given as an override against the working directory).

A plug-in class has ``kind`` (``"leg"`` or ``"posture"``) and ``Params`` (a dataclass of its
parameters with defaults) and is built as ``cls(params, robot=..., dt_s=..., rng=...)``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from weaver_sandbox.core.controllers.protocol import KINDS, ControllerClass
from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.params import param_defaults, parse_params
from weaver_sandbox.core.plugins import PluginRegistry
from weaver_sandbox.core.robot import WEAVER, WeaverParams

ENTRY_POINT_GROUP = "weaver_sandbox.controllers"


def _check_class(cls: type, shown: str) -> None:
    kind = getattr(cls, "kind", None)
    if kind not in KINDS:
        raise InputError(f"controller plug-in {shown!r}: class {cls.__name__} must set kind to one of {KINDS}, "
                         f"got {kind!r}")
    params = getattr(cls, "Params", None)
    if not (isinstance(params, type) and dataclasses.is_dataclass(params)):
        got = "none" if params is None else repr(params)[:80]
        raise InputError(f"controller plug-in {shown!r}: class {cls.__name__} must define a Params dataclass "
                         f"(got {got})")


#: The controller plug-ins of this process: built-ins, plus whatever is registered at import time.
REGISTRY: PluginRegistry[ControllerClass] = PluginRegistry(
    "controller plug-in",
    ENTRY_POINT_GROUP,
    {
        "position": "weaver_sandbox.core.controllers.position:PositionLegController",
        "impedance": "weaver_sandbox.core.controllers.impedance:ImpedanceLegController",
        "adaptive_impedance": "weaver_sandbox.core.controllers.adaptive_impedance:AdaptiveImpedanceLegController",
        "none": "weaver_sandbox.core.controllers.posture:BodyFixedPosture",
        "inclination": "weaver_sandbox.core.controllers.inclination:InclinationPosture",
    },
    _check_class,
)
register = REGISTRY.register
registered = REGISTRY.registered
specs = REGISTRY.specs
load = REGISTRY.load


def available(kind: str | None = None) -> list[str]:
    """Sorted names of the known plug-ins, optionally only those of one ``kind``."""
    names = sorted(registered())
    if kind is None:
        return names
    if kind not in KINDS:
        raise ValueError(f"unknown plug-in kind {kind!r}; choose one of {KINDS}")
    return [n for n in names if getattr(load(n), "kind", None) == kind]


def parameters(name: str, base_dir: str | Path | None = None) -> dict[str, Any]:
    """``{parameter: default}`` of a plug-in."""
    return param_defaults(load(name, base_dir).Params)


def make(name: str, *, robot: WeaverParams = WEAVER, dt_s: float | None = None,
         rng: np.random.Generator | None = None, base_dir: str | Path | None = None,
         kind: str | None = None, **params: Any) -> Any:
    """Build plug-in ``name`` with validated ``params`` (unknown key -> ValueError naming it).

    ``dt_s`` defaults to the servo bus period (1/38 s); ``rng`` to a generator seeded 0 (the built-ins
    use none). ``kind`` checks the plug-in is a leg or a posture plug-in.
    """
    cls = load(name, base_dir)
    if kind is not None and cls.kind != kind:
        raise InputError(f"controller plug-in {name!r} is a {cls.kind} plug-in, expected a {kind} plug-in")
    p = parse_params(cls.Params, params, owner=f"controller plug-in {name!r}")
    dt = 1.0 / robot.servo_bus_rate_hz if dt_s is None else float(dt_s)
    if not dt > 0:
        raise ValueError(f"dt_s must be > 0, got {dt_s}")
    return cls(p, robot=robot, dt_s=dt, rng=rng if rng is not None else np.random.default_rng(0))


