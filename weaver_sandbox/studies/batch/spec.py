"""One run of a batch: :class:`RunSpec` -> :func:`execute_run` -> :class:`RunRecord`.

A spec is a picklable description of one run (scenario name or file, overrides, where to save it); the
top-level :func:`execute_run` performs it in any process (a pool pickles it); the record is what comes
back: metrics and the time series the analyses need. :func:`check_specs` validates a batch before it
starts.
"""

from __future__ import annotations

import os
import socket
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from weaver_sandbox.core.errors import InputError, one_line
from weaver_sandbox.studies.batch.run_folder import controller_label, save_run

if TYPE_CHECKING:
    from weaver_sandbox.config.scenario import Scenario

#: The time series a :class:`RunRecord` keeps for analyses and plots (the full series is in the run's CSV).
KEPT_SERIES = ("t_s", "body_pos_m", "body_rpy_rad", "imu_roll_rad", "imu_pitch_rad", "servo_power_w",
               "foot_body_fk_m", "foot_world_m", "contact")


class ExperimentInputError(InputError):
    """Bad batch input (controller set, scenario, override, angle): one clear line."""


class BatchGone(RuntimeError):
    """The folder a run was to be saved under no longer exists: its batch was interrupted and cleaned up
    (a worker the parent could not stop, e.g. on a Dask cluster, must not recreate it)."""


def _check_root(spec: RunSpec) -> None:
    if spec.save_path is not None and spec.root is not None and not Path(spec.root).is_dir():
        raise BatchGone(f"{spec.root} is gone (its batch was interrupted): run {spec.out_dir} not saved")


@dataclass(frozen=True)
class RunSpec:
    """One run, picklable: a scenario (built-in name or file) with overrides and where to save it.

    ``label`` groups runs of one controller set, ``tag`` names the experiment's variable (e.g.
    ``"walk:30"`` for an angle), ``out_dir`` is the run's own folder (``None``: not saved), relative to
    ``root`` if that is given (so tables can name it relative to the experiment's folder).
    ``keep_series``: the series the record carries back (``()`` for none: a sweep keeps metrics only).
    ``resolved``: the scenario already loaded and validated (then ``scenario`` and ``overrides`` only
    describe it), so a worker with another working directory runs exactly what the parent checked.
    """

    scenario: str
    overrides: tuple[str, ...] = ()
    label: str = ""
    run_index: int = 0
    seed: int | None = None
    tag: str = ""
    out_dir: str | None = None
    plots: bool = True
    root: str | None = None
    keep_series: tuple[str, ...] = KEPT_SERIES
    resolved: Scenario | None = None

    @property
    def save_path(self) -> Path | None:
        if self.out_dir is None:
            return None
        return Path(self.root) / self.out_dir if self.root is not None else Path(self.out_dir)

    def placed(self, root: str | Path | None) -> RunSpec:
        """This spec with its ``out_dir`` taken relative to ``root``."""
        return replace(self, root=None if root is None else str(root))


def place_specs(specs: Sequence[RunSpec], root: str | Path) -> list[RunSpec]:
    """``specs`` with their relative ``out_dir`` placed under ``root``."""
    return [s.placed(root) for s in specs]


@dataclass
class RunRecord:
    """What :func:`execute_run` returns: the resolved scenario, metrics, the kept time series and where
    the run ran (``host``, ``pid``)."""

    spec: RunSpec
    scenario: Scenario  # resolved
    status: str
    message: str
    metrics: dict
    segments: dict[str, tuple[float, float]] = field(default_factory=dict)
    segment_metrics: dict[str, dict] = field(default_factory=dict)
    series: dict[str, np.ndarray] = field(default_factory=dict)
    wall_time_s: float = 0.0
    run_dir: str | None = None
    host: str = ""
    pid: int = 0

    @property
    def scenario_name(self) -> str:
        return self.scenario.name

    @property
    def label(self) -> str:
        return self.spec.label or controller_label(self.scenario)

    @property
    def seed(self) -> int:
        return self.scenario.seed


def execute_run(spec: RunSpec) -> RunRecord:
    """Load, simulate, save (if ``spec.out_dir``) and summarise one run. Top level, so a process pool
    can pickle it; raises :class:`scenario.ScenarioError` on a bad scenario and :class:`BatchGone`
    (before simulating and before saving) when ``spec.root`` was removed."""
    from weaver_sandbox.config.scenario import load_scenario
    from weaver_sandbox.core import metrics as mt
    from weaver_sandbox.studies.runner import run_scenario

    _check_root(spec)
    sc = spec.resolved if spec.resolved is not None else load_scenario(spec.scenario, list(spec.overrides))
    result = run_scenario(sc)
    if spec.save_path is not None:
        _check_root(spec)  # (a batch removed while the run's own staging folder is written is not caught)
        save_run(result, spec.save_path, plots=spec.plots)
    seg = {}
    if result.segments and len(result.series["t_s"]) >= 2:
        seg = mt.summarize_segments(result.series, result.segments)
    kept = {k: result.series[k] for k in spec.keep_series if k in result.series}
    return RunRecord(spec, sc, result.status, result.message, dict(result.metrics), dict(result.segments), seg, kept,
                     result.wall_time_s, spec.out_dir, socket.gethostname(), os.getpid())


def check_controller(scenario) -> None:
    """Build the scenario's controller stack once, without physics: plug-in names and parameters are
    checked only there (after config.scenario.check_build has built each plug-in)."""
    from weaver_sandbox.core.controllers import stack_from_scenario

    stack_from_scenario(scenario, dt_s=scenario.sim.control_dt_s, rng=np.random.default_rng(0))


#: Most seeded repetitions of one setting a batch command accepts (as many as a sweep file's ``seeds``).
MAX_REPEATS = 10_000


def check_repeats(option: str, n: int, minimum: int = 1, why: str = "") -> None:
    """:class:`ExperimentInputError` unless ``minimum <= n <=`` :data:`MAX_REPEATS`; checked before any
    run is planned (planning 10**20 repetitions would never end)."""
    if not minimum <= n <= MAX_REPEATS:
        raise ExperimentInputError(f"{option} must be {minimum}..{MAX_REPEATS}{why}, got {one_line(n, 30)}")


def check_specs(specs: Iterable[RunSpec]) -> None:
    """Validate every distinct scenario + overrides and build its controller stack, without simulating.

    Raises :class:`ExperimentInputError` naming the scenario and the problem (unknown scenario, bad
    override, unknown controller plug-in, bad plug-in parameter).
    """
    from weaver_sandbox.config.scenario import ScenarioError, check_build, load_scenario

    seen: set[tuple[str, tuple[str, ...]]] = set()
    for spec in specs:
        key = (spec.scenario, tuple(o for o in spec.overrides if not o.startswith("seed=")))
        if key in seen:
            continue
        seen.add(key)
        try:
            check_controller(check_build(load_scenario(spec.scenario, list(spec.overrides)), spec.scenario))
        except ScenarioError as exc:
            raise ExperimentInputError(str(exc)) from None
        except Exception as exc:  # noqa: BLE001 -- the stack may raise anything: one line, not a traceback
            raise ExperimentInputError(f"{spec.scenario}: {type(exc).__name__}: {exc}") from None
