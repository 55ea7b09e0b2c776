"""The scenario-key reference, generated from the declarations (:func:`weaver_sandbox.core.params.param_specs`).

Every key a scenario file may set -- the sections of :class:`weaver_sandbox.config.scenario.Scenario`,
each built-in terrain type's ``Config``, each built-in controller and operator plug-in's ``Params`` --
with its type, default, bounds, unit and description. ``docs/scenario-keys.md`` is this module's output;
``python -m weaver_sandbox.config.keys`` rewrites it, ``--check`` exits 1 when it is stale (a test runs
the check). A unit not declared by a ``Param`` is read from the key's SI suffix (``_m``, ``_s``, ...).
"""

from __future__ import annotations

import argparse
import sys
import typing
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from weaver_sandbox.core.params import ParamSpec, param_specs

#: Where the committed reference lives (repository root / docs).
KEYS_DOC = Path(__file__).resolve().parents[2] / "docs" / "scenario-keys.md"

#: Unit of a key by its name's suffix (ARCHITECTURE.md: SI units in names), longest suffix first.
_SUFFIX_UNITS = (("_n_s_per_m", "N s/m"), ("_n_per_m", "N/m"), ("_deg_s2", "deg/s^2"), ("_deg_s", "deg/s"),
                 ("_rad_s2", "rad/s^2"), ("_rad_s", "rad/s"), ("_mps2", "m/s^2"), ("_mps", "m/s"),
                 ("_hz", "Hz"), ("_deg", "deg"), ("_rad", "rad"), ("_kg", "kg"), ("_nm", "N m"), ("_ms", "ms"),
                 ("_us", "us"), ("_m", "m"), ("_s", "s"), ("_n", "N"), ("_v", "V"), ("_a", "A"), ("_w", "W"),
                 ("_c", "degC"))


def unit_of(spec: ParamSpec) -> str:
    """The declared unit, else the one the key's suffix names, else ``""``."""
    if spec.unit:
        return spec.unit
    return next((unit for suffix, unit in _SUFFIX_UNITS if spec.name.endswith(suffix)), "")


def _builtins(registry: Any) -> dict[str, str]:
    """The registry's built-in plug-ins (``name -> target`` inside this package), so the reference
    does not depend on what else is installed."""
    return {n: t for n, t in sorted(registry.registered().items()) if t.startswith("weaver_sandbox.")}


def _model_rows(model: type[BaseModel], prefix: str) -> Iterator[tuple[str, ParamSpec]]:
    """(dotted key, spec) of every field of ``model``, nested models expanded."""
    for spec in param_specs(model):
        annotation = model.model_fields[spec.name].annotation
        args = typing.get_args(annotation) or (annotation,)
        nested = next((a for a in args if isinstance(a, type) and issubclass(a, BaseModel)), None)
        if nested is not None and spec.name != "terrain":
            yield from _model_rows(nested, f"{prefix}{spec.name}.")
        else:
            yield f"{prefix}{spec.name}", spec


def _sections() -> list[tuple[str, list[tuple[str, ParamSpec]]]]:
    """(heading, rows) of the reference, in the order a scenario file is read."""
    from weaver_sandbox.config.scenario import Scenario
    from weaver_sandbox.core.controllers import registry as controllers
    from weaver_sandbox.core.operators import REGISTRY as operators
    from weaver_sandbox.sim.terrain import registry as terrains

    skip = {"terrain", "controller.leg_params", "controller.inclination_params", "operator.params"}
    out = [("scenario", [(k, s) for k, s in _model_rows(Scenario, "") if k not in skip])]
    for name in _builtins(terrains):
        rows = [(f"terrain.{k}", s) for k, s in _model_rows(terrains.load(name).Config, "")]
        out.append((f"terrain (type: {name})", rows))
    for name in _builtins(controllers):
        cls = controllers.load(name)
        field = "leg_params" if cls.kind == "leg" else "inclination_params"
        rows = [(f"controller.{field}.{s.name}", s) for s in param_specs(cls.Params)]
        if rows:
            out.append((f"controller plug-in {name} ({cls.kind})", rows))
    for name in _builtins(operators):
        rows = [(f"operator.params.{s.name}", s) for s in param_specs(operators.load(name).Params)]
        out.append((f"operator {name}", rows))
    return out


def _cell(value: Any) -> str:
    text = "" if value is None else str(value)
    return text.replace("|", "\\|").replace("\n", " ")


def _default(spec: ParamSpec) -> str:
    if isinstance(spec.default, BaseModel):
        return ""
    if spec.default is ...:
        return "required"
    return "null" if spec.default is None else repr(spec.default)


def markdown() -> str:
    """The reference as Markdown (what ``docs/scenario-keys.md`` holds)."""
    lines = ["# Scenario keys", "",
             "Generated from the declarations by `python -m weaver_sandbox.config.keys` (do not edit; "
             "`tests/config/test_scenario_keys.py` fails when this file is stale). A scenario file states only "
             "what differs from these defaults; the resolved scenario (every key) is written into each "
             "results folder as `scenario.yaml`.", ""]
    for heading, rows in _sections():
        lines += [f"## {heading}", "", "| key | type | default | bounds | unit | description |",
                  "|---|---|---|---|---|---|"]
        lines += [f"| `{key}` | {_cell(s.type)} | {_cell(_default(s))} | {_cell(s.bounds)} | {_cell(unit_of(s))} "
                  f"| {_cell(s.description)} |" for key, s in rows]
        lines.append("")
    return "\n".join(lines)


def param_lines(specs: list[ParamSpec]) -> list[str]:
    """One line per parameter, ``name = default  [unit]  bounds  description``, for ``weaver controllers``."""
    width = max((len(s.name) for s in specs), default=0)
    shown = [(s, "null" if s.default is None else repr(s.default)) for s in specs]
    dwidth = max((len(d) for _, d in shown), default=0)
    out = []
    for s, default in shown:
        unit = unit_of(s)
        parts = [f"[{unit}]" if unit and unit != "-" else "", s.bounds, s.description]
        out.append(f"{s.name.ljust(width)} = {default.ljust(dwidth)}  " + "  ".join(p for p in parts if p))
    return [line.rstrip() for line in out]


def main(argv: list[str] | None = None) -> int:
    """Write the reference to ``docs/scenario-keys.md`` (``--check``: exit 1 if it differs, write nothing)."""
    parser = argparse.ArgumentParser(prog="python -m weaver_sandbox.config.keys", description=__doc__)
    parser.add_argument("--check", action="store_true", help="exit 1 if the committed file is stale")
    parser.add_argument("--out", type=Path, default=KEYS_DOC, help="file to write (default: %(default)s)")
    args = parser.parse_args(argv)
    text = markdown()
    if args.check:
        current = args.out.read_text(encoding="utf-8") if args.out.exists() else ""
        if current != text:
            print(f"{args.out} is stale: run python -m weaver_sandbox.config.keys", file=sys.stderr)
            return 1
        return 0
    args.out.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
