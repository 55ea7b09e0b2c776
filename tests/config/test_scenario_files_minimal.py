"""The built-in scenario files state only what differs from the defaults (issue 25 item 2), and the
resolved scenario a results folder gets still writes out every key."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pytest
import yaml
from pydantic import BaseModel

from weaver_sandbox.config.loader import read_yaml_mapping
from weaver_sandbox.config.scenario import Scenario, load_scenario, scenario_files
from weaver_sandbox.sim.terrain import registry as terrains
from weaver_sandbox.sim.terrain.base import TerrainConfig

BUILTIN = scenario_files()


def _same(value: Any, default: Any) -> bool:
    """A value as written in YAML equals a field's default (a list for a tuple; a bool is no number)."""
    if isinstance(value, list) and isinstance(default, tuple):
        value = tuple(value)
    return isinstance(value, bool) == isinstance(default, bool) and value == default


def default_keys(data: Mapping[str, Any], model: type[BaseModel], prefix: str = "") -> list[str]:
    """Dotted keys of ``data`` (a section as written) whose value equals ``model``'s default for it.

    A section equal to its default as a whole is named once; a terrain section is compared with the
    ``Config`` of the type it names, whose ``type`` key is always needed."""
    found = []
    for key, value in data.items():
        default = model.model_fields[key].get_default(call_default_factory=True)
        dotted = prefix + key
        if isinstance(default, BaseModel) and isinstance(value, Mapping):
            terrain = isinstance(default, TerrainConfig)
            section = terrains.load(value["type"]).Config if terrain else type(default)
            if section.model_validate(dict(value)) == default:
                found.append(dotted)
                continue
            written = {k: v for k, v in value.items() if not (terrain and k == "type")}
            found += default_keys(written, section, dotted + ".")
        elif _same(value, default):
            found.append(dotted)
    return found


def _field_paths(model: BaseModel, prefix: str = "") -> set[str]:
    """Every dotted field name of a validated model, nested sections included."""
    out = set()
    for name in type(model).model_fields:
        value = getattr(model, name)
        out.add(prefix + name)
        if isinstance(value, BaseModel):
            out |= _field_paths(value, f"{prefix}{name}.")
    return out


def _yaml_paths(data: Mapping[str, Any], prefix: str = "") -> set[str]:
    out = set()
    for key, value in data.items():
        out.add(prefix + key)
        if isinstance(value, Mapping) and value and not key.endswith("params"):
            out |= _yaml_paths(value, f"{prefix}{key}.")
    return out


def test_the_checker_finds_defaults():
    data = {"seed": 0, "terrain": {"type": "slope", "angle_deg": 20.0, "width_m": 3.0},
            "sim": {"imu": {"bias_deg": [0.0, 0.0]}, "servo": {"p_gain": 900}},
            "controller": {"leg": "impedance", "inclination": False}}
    assert default_keys(data, Scenario) == ["seed", "terrain.angle_deg", "sim.imu", "controller.inclination"]
    assert default_keys({"terrain": {"type": "flat", "friction": 1.0}}, Scenario) == ["terrain"]


@pytest.mark.parametrize(("name", "path"), BUILTIN, ids=[n for n, _ in BUILTIN])
def test_builtin_file_writes_no_default(name, path):
    data = read_yaml_mapping(path, what="scenario sections", shown=str(path))
    assert default_keys(data, Scenario) == [], f"{path.name} repeats defaults; delete these keys"


@pytest.mark.parametrize(("name", "path"), BUILTIN, ids=[n for n, _ in BUILTIN])
def test_resolved_scenario_writes_every_key_and_loads_back_equal(name, path, tmp_path):
    scenario = load_scenario(name)
    resolved = scenario.dump_resolved(tmp_path / "scenario.yaml")
    written = yaml.safe_load(resolved.read_text(encoding="utf-8"))
    assert _yaml_paths(written) == _field_paths(scenario)
    assert load_scenario(resolved) == scenario
