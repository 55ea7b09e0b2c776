"""Scenario files: one YAML file describes one repeatable run.

A scenario says which terrain to build, where the robot starts, what body velocity it is commanded,
which gait and controllers it uses, the simulation rates and sensor/servo settings, when the run ends
and the seed every random thing derives from. Files live in the repository's ``scenarios/`` folder;
``load_scenario("flat")`` finds ``scenarios/flat.yaml``, a path loads any other file.

Validation is strict and fast (no PyBullet import): unknown keys, wrong types, NaN/inf and values
out of range are rejected at load time with a one-line :class:`ScenarioError` naming the file, the
dotted key and the problem. The ``terrain`` section is validated by the config class of the terrain
type its ``type`` names (:mod:`weaver_sandbox.sim.terrain.registry`); controller plug-in parameters
by the plug-in's ``Params`` (:mod:`weaver_sandbox.config.controller`). Sections:
:mod:`weaver_sandbox.config.sections`; YAML reading: :mod:`weaver_sandbox.config.loader`; error
wording: :mod:`weaver_sandbox.config.errors`; listing: :mod:`weaver_sandbox.config.listing`.

Plug-ins a file names are confined by :mod:`weaver_sandbox.config.trust` (files only in the file's own
folder tree, module targets only from the command line). ``load_scenario(..., import_files=False)``
validates without importing any plug-in file: its terrain section stays an
:class:`UncheckedTerrainConfig` and its leg parameters unchecked until a run is built
(:func:`check_build`, or ``load_scenario`` with the default ``import_files=True``).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, SerializeAsAny, ValidationError, ValidationInfo, field_validator

from weaver_sandbox.config.controller import ControllerSelection
from weaver_sandbox.config.errors import allowed_hint, validation_problems
from weaver_sandbox.config.loader import ConfigError, read_yaml_mapping
from weaver_sandbox.config.overrides import apply_overrides, blame_overrides
from weaver_sandbox.config.sections import (
    Command,
    Gait,
    Goal,
    OperatorSelection,
    Sim,
    Spread,
    Start,
    Termination,
    finite_tree,
)
from weaver_sandbox.config.trust import deferred, is_file_plugin, place_plugins
from weaver_sandbox.core.errors import MAX_QUOTED_CHARS, MAX_SHOWN_PATH_CHARS, one_line
from weaver_sandbox.core.params import STRICT, StrictModel
from weaver_sandbox.sim.terrain import registry as terrains
from weaver_sandbox.sim.terrain.base import TerrainConfig
from weaver_sandbox.sim.terrain.flat import FlatTerrainConfig

#: The repository's folder of built-in scenarios.
SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"
#: Longest ``description`` of a scenario or sweep file (characters): a paragraph, not a document.
MAX_DESCRIPTION_CHARS = 4000
#: Longest scenario name or path taken (longer ones are refused before the file system is asked).
MAX_PATH_CHARS = 4096


class ScenarioError(ConfigError):
    """Bad scenario input. ``str()`` is one line: ``FILE: KEY: PROBLEM[; KEY: PROBLEM ...]``."""


class UncheckedTerrainConfig(TerrainConfig):
    """The terrain section of a plug-in file type, kept as written (finite values only) while the file is
    not imported; its own ``Config`` validates it when a run is built."""

    model_config = ConfigDict(**{**STRICT, "extra": "allow"})  # the strict settings, but extra keys kept

    def model_post_init(self, context: Any) -> None:
        finite_tree(self.model_extra or {})

    def __reduce__(self) -> tuple[Any, ...]:
        return (UncheckedTerrainConfig.model_validate, (self.model_dump(),))


class Scenario(StrictModel):
    """One run, fully specified. Equal models give bit-identical simulations."""

    name: str = Field(min_length=1, max_length=80, pattern=r"^[A-Za-z0-9_.\-]+$")
    description: str = Field("", max_length=MAX_DESCRIPTION_CHARS)
    seed: int = Field(0, ge=0, le=2**63 - 1)
    duration_s: float = Field(20.0, gt=0, le=36000)
    terrain: SerializeAsAny[TerrainConfig] = Field(default_factory=FlatTerrainConfig)
    start: Start = Field(default_factory=Start)
    command: Command = Field(default_factory=Command)
    gait: Gait = Field(default_factory=Gait)
    controller: ControllerSelection = Field(default_factory=ControllerSelection)
    sim: Sim = Field(default_factory=Sim)
    goal: Goal = Field(default_factory=Goal)
    termination: Termination = Field(default_factory=Termination)
    operator: OperatorSelection = Field(default_factory=OperatorSelection)
    spread: Spread = Field(default_factory=Spread)

    @field_validator("terrain", mode="plain")
    @classmethod
    def _terrain_of_its_type(cls, v: Any, info: ValidationInfo) -> TerrainConfig:
        kind = v.get("type") if isinstance(v, Mapping) else None
        if deferred(info) and isinstance(kind, str) and is_file_plugin("terrain", kind):
            return UncheckedTerrainConfig.model_validate(dict(v))
        return terrains.validate_config(v)

    def to_yaml(self) -> str:
        """The fully resolved scenario (every default written out) as YAML text."""
        return scenario_yaml(self.model_dump(mode="json"))

    def dump_resolved(self, path: str | Path) -> Path:
        """Write :meth:`to_yaml` to ``path`` (parent folders created); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.to_yaml(), encoding="utf-8")
        return path


def scenario_yaml(data: Mapping[str, Any]) -> str:
    """A resolved scenario's mapping (``Scenario.model_dump(mode="json")``) as the YAML text of a run folder."""
    body = yaml.safe_dump(dict(data), sort_keys=False, default_flow_style=False)
    return "# resolved scenario: load_scenario(this file) repeats the run exactly\n" + body


def _section_models(import_files: bool):
    """The terrain section's model class for 'allowed keys': the Config of the type it names (a plug-in
    file's only when files may be imported)."""
    def section_model(annotation: Any, node: Any) -> type[BaseModel] | None:
        if not (isinstance(annotation, type) and issubclass(annotation, TerrainConfig) and isinstance(node, Mapping)):
            return None
        kind = str(node.get("type"))
        try:
            if not import_files and is_file_plugin("terrain", kind):
                return UncheckedTerrainConfig
            return terrains.load(kind).Config
        except ValueError:
            return None

    return section_model


def _validate(data: dict, shown: str, applied: Mapping[str, str], import_files: bool) -> Scenario:
    try:
        return Scenario.model_validate(data, context={"import_files": import_files})
    except ValidationError as exc:
        problems = validation_problems(exc, data, Scenario, _section_models(import_files))
        raise ScenarioError(shown, blame_overrides(problems, dict(applied))) from None


def validate_scenario(data: Mapping[str, Any], file: str = "<scenario>", *, import_files: bool = False) -> Scenario:
    """Validate an already-parsed scenario mapping; errors as :class:`ScenarioError` naming ``file``.
    Validation only: a plug-in file it names is not imported unless ``import_files``."""
    return _validate(dict(data), file, {}, import_files)


def scenario_files() -> list[tuple[str, Path]]:
    """(name, path) of the built-in scenario files, sorted by name."""
    return sorted((p.stem, p) for p in SCENARIO_DIR.glob("*.yaml"))


def _resolve(path_or_name: str | Path) -> tuple[Path, str, bool]:
    """(file path, name shown in messages, was a bare name) for a scenario name or a path."""
    text = str(path_or_name)
    if len(text) > MAX_PATH_CHARS:
        raise ScenarioError(one_line(text, MAX_QUOTED_CHARS),
                            [("", f"name or path longer than {MAX_PATH_CHARS} characters")])
    bare = not isinstance(path_or_name, Path) and re.fullmatch(r"[A-Za-z0-9_\-]+", text) is not None
    path = SCENARIO_DIR / f"{text}.yaml" if bare else Path(path_or_name).expanduser()
    try:
        shown = str(path.resolve().relative_to(Path.cwd()))
    except (OSError, ValueError):
        shown = str(path)
    return path, one_line(shown, MAX_SHOWN_PATH_CHARS), bare


def _new_section(name: str) -> dict:
    """A new top-level section for an override; the terrain section gets its default ``type``."""
    field = Scenario.model_fields.get(name)
    default = field.get_default(call_default_factory=True) if field is not None else None
    kind = getattr(default, "type", None)
    return {"type": kind} if isinstance(kind, str) else {}


def load_scenario(path_or_name: str | Path, overrides: Sequence[str] = (), *, import_files: bool = True,
                  plugin_roots: Sequence[str | Path] = (), overrides_from: str | Path | None = None) -> Scenario:
    """Load, override and validate a scenario.

    ``path_or_name``: a bare name such as ``"flat"`` (the repository's ``scenarios/flat.yaml``) or a
    path to a YAML file. ``overrides``: ``"key.path=value"`` strings, value parsed as YAML
    (``"terrain.angle_deg=25"``, ``"goal.distance_m=null"``), applied before validation so they are
    checked like the file. A missing ``name`` defaults to the file's stem.

    Plug-ins (:mod:`weaver_sandbox.config.trust`): the file may name plug-in files only inside its own
    folder tree (or ``plugin_roots``), and module targets only if installed; overrides count as the
    command line (anything, relative files from the working directory) unless ``overrides_from``
    names the file they were written in (a sweep file: its folder tree). File targets are stored
    absolute. ``import_files=False`` validates without importing a plug-in file (its own checks wait
    for :func:`check_build`).

    Raises :class:`ScenarioError` (one line: file, dotted key, problem) for any bad input.
    """
    path, shown, bare = _resolve(path_or_name)
    if bare and not path.is_file():
        hint = allowed_hint(path.stem, [name for name, _ in scenario_files()])
        raise ScenarioError(shown, [("", f"no such built-in scenario ({hint})")])
    data = read_yaml_mapping(path, what="scenario sections", shown=shown, error=ScenarioError)
    applied = apply_overrides(data, overrides, shown=shown, new_section=_new_section, error=ScenarioError)
    data.setdefault("name", path.stem)
    extra = [Path(p).expanduser().resolve() for p in plugin_roots]
    override_roots = None if overrides_from is None else [Path(overrides_from).resolve().parent, *extra]
    problems = place_plugins(data, file_roots=[path.resolve().parent, *extra], applied=applied,
                             override_roots=override_roots)
    if problems:
        raise ScenarioError(shown, blame_overrides(problems, dict(applied)))
    return _validate(data, shown, applied, import_files)


def check_build(scenario: Scenario, shown: str = "<scenario>") -> Scenario:
    """The scenario as a run builds it: plug-in files imported, their sections and parameters validated
    and every plug-in constructed once (no physics). A plug-in that fails, by any exception, becomes a
    one-line :class:`ScenarioError` naming its key, the plug-in and the problem. Returns the scenario
    (with its terrain section validated by the type's own config if it was unchecked)."""
    from weaver_sandbox.config.trust import build_plugins

    if isinstance(scenario.terrain, UncheckedTerrainConfig) or is_file_plugin("controller", scenario.controller.leg):
        scenario = _validate(scenario.model_dump(mode="json"), shown, {}, import_files=True)
    problems = build_plugins(scenario)
    if problems:
        raise ScenarioError(shown, problems)
    return scenario
