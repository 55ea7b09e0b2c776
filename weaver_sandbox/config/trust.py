"""Where a plug-in named in a config may come from: code runs only where the user asked for it.

A scenario names plug-ins at three keys: ``controller.leg``, ``terrain.type`` and ``operator.name``.

* written in a file (a scenario file, or a sweep file's overrides): a registered or installed name
  (built-ins, run-time registrations, entry points, or the exact target one of them stands for), or
  a ``"file.py:Class"`` inside the file's own folder tree (``..``, absolute paths and symlinks that
  lead out are refused; extra folders only by the caller's ``plugin_roots``). A ``"module:Class"``
  target is refused there: module targets come only from the command line. Operators in a file must
  be names (their section is checked by importing the class);
* given on the command line (``--set``, ``--controller``): anything; a relative file is taken from
  the working directory.

File plug-ins are imported only when a run is to be built (``import_files``); validation only checks
where they are. Errors are ``(dotted key, problem)`` pairs for :class:`~weaver_sandbox.config.loader.ConfigError`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from weaver_sandbox.core.plugins import (
    PluginRegistry,
    absolute_target,
    confine_file_target,
    failure_text,
    file_target,
    quoted,
)

#: (section, key) of every plug-in a scenario names.
PLUGIN_KEYS = (("controller", "leg"), ("terrain", "type"), ("operator", "name"))


def registry_of(section: str) -> PluginRegistry[Any]:
    """The plug-in registry of a scenario section that names a plug-in."""
    if section == "controller":
        from weaver_sandbox.core.controllers.registry import REGISTRY as controllers
        return controllers
    if section == "terrain":
        from weaver_sandbox.sim.terrain.registry import REGISTRY as terrains
        return terrains
    from weaver_sandbox.core.operators import REGISTRY as operators
    return operators


def is_file_plugin(section: str, name: str) -> bool:
    """True if ``name`` (a name or a target) of ``section`` stands for a plug-in file."""
    return file_target(registry_of(section).target(name)) is not None


def _from_file(section: str, key: str, value: str, roots: Sequence[Path]) -> str:
    """``value`` written in a file, checked and made absolute; ValueError naming the problem."""
    registry = registry_of(section)
    if registry.installed(value):
        return value
    if file_target(value) is not None:
        if section == "operator":
            raise ValueError("operator plug-ins named in a file must be registered names "
                             f"({', '.join(sorted(registry.registered()))}); give {quoted(value)} on the command line")
        try:
            return confine_file_target(value, list(roots))
        except ValueError as exc:
            raise ValueError(f"{exc}; give it on the command line instead (--set {section}.{key}=PATH:Class)") from None
    if ":" in value:
        raise ValueError(f"module target {quoted(value)} in a file: a file may name only installed plug-ins "
                         f"({', '.join(sorted(registry.registered()))}) or plug-in files in its own folder; "
                         f"give module targets on the command line (e.g. --set {section}.{key}=module:Class)")
    return value  # an unknown plain name: validation says what is known


def place_plugins(data: dict, *, file_roots: Sequence[Path], applied: Mapping[str, str],
                  override_roots: Sequence[Path] | None = None) -> list[tuple[str, str]]:
    """Check and rewrite, in place, the plug-ins ``data`` names (see the module docstring).

    ``file_roots``: the folder of the file ``data`` was read from first, then any extra trusted folders.
    ``applied``: dotted key -> override text of the overrides applied to ``data``; a plug-in key an
    override set (itself or its whole section) came from the command line, unless ``override_roots``
    says the overrides were written in a file (a sweep file) and names its folder(s). Returns the
    problems; every plug-in that passes is left as an absolute file target or a name.
    """
    problems = []
    for section, key in PLUGIN_KEYS:
        sel = data.get(section)
        if not isinstance(sel, dict):
            continue
        value = sel.get(key)
        if not isinstance(value, str):
            continue
        overridden = section in applied or f"{section}.{key}" in applied
        roots = (override_roots if overridden else file_roots)
        try:
            sel[key] = absolute_target(value) if roots is None else _from_file(section, key, value, roots)
        except ValueError as exc:
            problems.append((f"{section}.{key}", str(exc)))
    return problems


def deferred(info: Any) -> bool:
    """True when a validation (pydantic ``info.context``) must not import file plug-ins."""
    context = getattr(info, "context", None) or {}
    return not context.get("import_files", True)


def _built(key: str, name: str, build) -> list[tuple[str, str]]:
    """``build()`` run; any exception -> ``[(key, "plug-in NAME failed to build: Type: message")]``."""
    try:
        build()
    except (Exception, SystemExit) as exc:  # noqa: BLE001 -- a user's plug-in may raise anything; one line
        return [(key, f"plug-in {quoted(name)} failed to build: {failure_text(exc)}")]
    return []


def build_plugins(scenario: Any) -> list[tuple[str, str]]:
    """Construct the scenario's controller plug-ins (and a terrain type that is not built in) once,
    without physics, as a run would; returns ``(key, problem)`` for each that fails."""
    import numpy as np

    from weaver_sandbox.core.controllers.registry import make

    sel, dt_s = scenario.controller, scenario.sim.control_dt_s
    problems = _built("controller.leg", sel.leg, lambda: make(
        sel.leg, dt_s=dt_s, rng=np.random.default_rng(0), kind="leg", **dict(sel.leg_params)))
    problems += _built("controller.inclination", sel.posture, lambda: make(
        sel.posture, dt_s=dt_s, rng=np.random.default_rng(0), kind="posture", **dict(sel.inclination_params)))
    kind = scenario.terrain.type
    if ":" in kind or is_file_plugin("terrain", kind):  # built-in types need no trial build
        problems += _built("terrain.type", kind, lambda: registry_of("terrain").load(kind).from_config(
            scenario.terrain, scenario.start))
    return problems
