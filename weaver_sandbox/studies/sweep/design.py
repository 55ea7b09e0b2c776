"""The design of a sweep: the file read and validated, expanded into its runs (base, grid point, random
point, seed replicate, in that order), every run's scenario loaded and its controller stack built once.

Run ``i`` gets the seed :func:`batch.run_seed(root_seed, i) <weaver_sandbox.studies.batch.run_seed>`
(``run_seed(root_seed, replicate)`` with ``common_seeds``), the formula of every batch.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import ValidationError

from weaver_sandbox.assets import SWEEP_DIR, is_builtin_name
from weaver_sandbox.studies.batch import RunSpec, run_seed
from weaver_sandbox.studies.batch.spec import check_controller
from weaver_sandbox.studies.sweep.model import MAX_RUNS, SweepError, SweepFile, fail


@dataclass
class SweepRun:
    """One run of the design. ``params``: the swept keys and their values for this run; ``target``: the
    base scenario as :func:`scenario.load_scenario` takes it (a name, or an absolute file path)."""

    index: int
    point: int
    replicate: int
    base: str
    params: dict[str, Any]
    seed: int
    overrides: list[str]
    target: str = ""
    scenario: Any = field(repr=False, default=None)  #: the validated, resolved Scenario
    run_id: str = ""

    def batch_spec(self) -> RunSpec:
        """This run for the batch engine: simulated and summarised, no folder, no series kept."""
        return RunSpec(self.target, tuple(self.overrides), run_index=self.index, seed=self.seed, keep_series=(),
                       resolved=self.scenario)


@dataclass
class Sweep:
    """A loaded sweep: the file's model and its expanded, validated runs."""

    path: Path
    name: str
    spec: SweepFile
    runs: list[SweepRun]


def yaml_scalar(value) -> str:
    """``value`` as override text that parses back to the same value (``1e-05`` -> ``1.0e-05``)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=1_000_000).strip()
    return text[: -len("...")].strip() if text.endswith("...") else text


def _random_points(spec: SweepFile) -> list[dict[str, Any]]:
    if spec.random is None:
        return [{}]
    rng = np.random.default_rng(np.random.SeedSequence(spec.root_seed, spawn_key=(2**32,)))  # apart from run seeds
    return [{k: d.sample(rng) for k, d in spec.random.params.items()} for _ in range(spec.random.count)]


def _grid_points(spec: SweepFile) -> list[dict[str, Any]]:
    keys = list(spec.grid)
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(spec.grid[k] for k in keys))]



def _read_yaml(path: Path) -> dict:
    """The sweep file's mapping, read by the one strict loader (:mod:`weaver_sandbox.config.loader`)."""
    from weaver_sandbox.config.loader import read_yaml_mapping

    return read_yaml_mapping(path, what="sweep settings (base, grid, seeds, metrics, ...)",
                             error=lambda file, problems: fail(file, *problems[0]))


def _problem(path: Path, exc: ValidationError, data: dict) -> SweepError:
    """The first problem of a sweep file's validation error, by the one formatter (:mod:`config.errors`)."""
    from weaver_sandbox.config.errors import validation_problems

    return fail(str(path), *validation_problems(exc, data, SweepFile)[0])


def load_sweep(path: str | os.PathLike, *, check_controllers: bool = True, import_files: bool = True) -> Sweep:
    """Read, validate and expand a sweep file; every run's scenario is loaded and validated here.

    Plug-ins the sweep file names (in ``set``, ``grid``, ``random``) follow the rules of a file
    (:mod:`weaver_sandbox.config.trust`): plug-in files only in the sweep file's folder tree, module
    targets only if installed. ``import_files=False`` (``--dry-run``) imports no plug-in file: their
    own checks (and the trial build of their stacks) wait for a real run; the run ids of a design
    whose terrain type is a plug-in file are then computed from the section as written.

    Raises :class:`SweepError` (one line) for a bad file, a bad key or value, or a run whose
    scenario or controller parameters would be rejected.
    """
    path = builtin_sweep(path) if isinstance(path, str) and is_builtin_name(path) else Path(path)
    data = _read_yaml(path)
    try:
        spec = SweepFile.model_validate(data)
    except ValidationError as exc:
        raise _problem(path, exc, data) from None
    runs = _expand(path, spec, import_files)
    if check_controllers:
        _check_controllers(path, runs, import_files)
    return Sweep(path=path, name=spec.name or path.stem, spec=spec, runs=runs)


def builtin_sweep(name: str) -> Path:
    """The example sweep file ``name`` (``weaver sweep impedance_grid``); a name that is not one is a
    :class:`SweepError` listing the examples."""
    path = SWEEP_DIR / f"{name}.yaml"
    if not path.is_file():
        names = ", ".join(sorted(p.stem for p in SWEEP_DIR.glob("*.yaml"))) or "none"
        raise fail(path, "", f"no such example sweep (allowed: {names})")
    return path


def _expand(path: Path, spec: SweepFile, import_files: bool = True) -> list[SweepRun]:
    """The runs of the design in its fixed order, each scenario loaded (once per distinct overrides)."""
    from weaver_sandbox.config.scenario import ScenarioError, load_scenario

    n_grid = math.prod(len(values) for values in spec.grid.values())  # counted before anything is expanded
    n_runs = len(spec.bases) * n_grid * (spec.random.count if spec.random is not None else 1) * spec.seeds
    if n_runs > MAX_RUNS:
        raise fail(path, "", f"expands to {n_runs} runs (limit {MAX_RUNS})")
    grid, rand = _grid_points(spec), _random_points(spec)
    explicit_seed = "seed" in spec.swept_keys or any(t.partition("=")[0].strip() == "seed" for t in spec.set)
    targets = {base: str(_base_ref(base, path)) for base in spec.bases}
    points = [(base, {**g, **r}) for base in spec.bases for g in grid for r in rand]
    runs: list[SweepRun] = []
    cache: dict[tuple, Any] = {}
    for point, (base, params) in enumerate(points):
        for rep in range(spec.seeds):
            index = len(runs)
            overrides = list(spec.set) + [f"{k}={yaml_scalar(v)}" for k, v in params.items()]
            key = (targets[base], tuple(overrides))  # one validation per point, not per seed
            if key not in cache:
                try:
                    cache[key] = load_scenario(targets[base], overrides, import_files=import_files,
                                               overrides_from=path)
                except ScenarioError as exc:
                    raise fail(path, _where(index, base, params), str(exc)) from None
            sc = cache[key]
            if not explicit_seed:  # a run seed (in range by construction) on the validated point
                seed = run_seed(spec.root_seed, rep if spec.common_seeds else index)
                overrides.append(f"seed={seed}")
                sc = sc.model_copy(update={"seed": seed})
            runs.append(SweepRun(index=index, point=point, replicate=rep, base=base, params=params, seed=int(sc.seed),
                                 overrides=overrides, target=targets[base], scenario=sc, run_id=run_id(sc)))
    return runs


def _where(index: int, base: str, params: dict[str, Any]) -> str:
    """``run 3 (flat: key=value, ...)``: a run of the design, for error messages."""
    where = ", ".join(f"{k}={yaml_scalar(v)}" for k, v in params.items())
    return f"run {index} ({base}{': ' + where if where else ''})"


def _base_ref(base: str, sweep_path: Path) -> str | Path:
    """A bare name is a built-in scenario; anything else a path, relative to the sweep file's folder."""
    if is_builtin_name(base):
        return base
    p = Path(base).expanduser()
    return p if p.is_absolute() else (sweep_path.parent / p).resolve()


def _check_controllers(path: Path, runs: Sequence[SweepRun], import_files: bool = True) -> None:
    """Build each distinct plug-in set and controller stack once (no physics): plug-in parameters are
    only checked there, and a typo should fail before hours of runs, not in every one of them. Without
    ``import_files`` a stack with a plug-in file is left for the run."""
    import json

    from weaver_sandbox.config.scenario import ScenarioError, check_build
    from weaver_sandbox.config.trust import is_file_plugin

    seen: set[str] = set()
    for run in runs:
        sc = run.scenario
        key = json.dumps([sc.controller.model_dump(mode="json"), sc.gait.model_dump(mode="json"),
                          sc.terrain.type], sort_keys=True)
        if key in seen or (not import_files and is_file_plugin("controller", sc.controller.leg)):
            continue
        seen.add(key)
        where = _where(run.index, run.base, run.params)
        try:
            if import_files:
                check_build(sc, run.base)
            check_controller(sc)
        except ScenarioError as exc:
            raise fail(path, where, str(exc)) from None
        except Exception as exc:  # noqa: BLE001 -- a plug-in may raise anything: one line, not a traceback
            raise fail(path, where, f"{type(exc).__name__}: {exc}") from None


def run_id(scenario) -> str:
    """Digest of the resolved scenario: equal ids mean the same simulation."""
    return hashlib.sha1(scenario.to_yaml().encode("utf-8")).hexdigest()[:16]
