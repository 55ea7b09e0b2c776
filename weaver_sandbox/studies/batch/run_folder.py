"""One run's results folder (scenario.yaml, series.csv, metrics.json, run.json, PNGs) and the CLI options
of a run as scenario overrides.

``metrics.json`` holds what the run measured, so two runs of one seed write identical files;
``run.json`` beside it holds how and where it ran (:func:`run_environment`: wall time, peak memory,
host, interpreter and library versions)."""

from __future__ import annotations

import platform
import socket
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING

from weaver_sandbox.core.robot import JOINT_NAMES
from weaver_sandbox.io.results import atomic_write_json, atomic_write_text, staged_directory, write_series_csv
from weaver_sandbox.studies.batch.plugin_copy import copy_plugin_files

if TYPE_CHECKING:  # the runner (pydantic, kinematics) loads only when a run is made
    from weaver_sandbox.studies.runner import RunResult

#: Libraries whose installed version run.json records (absent ones are left out).
VERSIONED = ("weaver-sandbox", "numpy", "scipy", "pybullet", "pydantic")

#: The keys every metrics.json carries first (the rest of ``metrics.summarize`` follows).
HEADLINE_METRICS = ("status", "distance_m", "duration_s", "mean_velocity_mps", "mean_power_w", "cot",
                    "roll_var_rad2", "pitch_var_rad2", "roughness_ra_m")


def run_overrides(controller: str | None = None, inclination: bool | None = None, seed: int | None = None,
                  duration_s: float | None = None, sets: Sequence[str] = ()) -> list[str]:
    """The CLI's options as scenario overrides, so they are validated exactly like the file."""
    out: list[str] = []
    if controller is not None:
        out.append(f"controller.leg={controller}")
    if inclination is not None:
        out.append(f"controller.inclination={'true' if inclination else 'false'}")
    if seed is not None:
        out.append(f"seed={seed}")
    if duration_s is not None:
        out.append(f"duration_s={duration_s}")
    return out + list(sets)


def ordered_metrics(metrics: dict) -> dict:
    """``metrics`` with the headline keys first, in a fixed order."""
    head = {k: metrics.get(k) for k in HEADLINE_METRICS}
    return head | {k: v for k, v in metrics.items() if k not in head}


def controller_label(scenario) -> str:
    """Human label of a scenario's controller stack, e.g. "impedance + inclination"."""
    sel = scenario.controller
    return f"{sel.leg} + inclination" if sel.inclination else sel.leg


def run_environment(result: RunResult) -> dict:
    """How and where a run ran (the content of run.json): wall time (s), the process's peak resident
    memory (MiB), host name, platform, Python and the installed versions of :data:`VERSIONED`."""
    versions = {}
    for name in VERSIONED:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return {"wall_time_s": result.wall_time_s, "peak_rss_mib": result.peak_rss_mib, "host": socket.gethostname(),
            "platform": platform.platform(), "python": platform.python_version(), "versions": versions}


def save_run(result: RunResult, out_dir: str | Path, *, plots: bool = True) -> Path:
    """Write a run's folder: resolved scenario (with a copy of each plug-in file it names), time series CSV,
    metrics.json (what the run measured), run.json (:func:`run_environment`), PNG plots.

    The folder appears complete or not at all (an interrupted write leaves the old one).
    """
    from weaver_sandbox.config.scenario import scenario_yaml
    from weaver_sandbox.core import metrics as mt

    with staged_directory(out_dir) as stage:
        resolved = copy_plugin_files(result.scenario.model_dump(mode="json"), stage)
        atomic_write_text(stage / "scenario.yaml", scenario_yaml(resolved))
        write_series_csv(stage / "series.csv", result.series, list(JOINT_NAMES))
        metrics = ordered_metrics(result.metrics)
        if result.message:
            metrics["message"] = result.message
        if result.segments and len(result.series["t_s"]) >= 2:
            metrics["segments"] = mt.summarize_segments(result.series, result.segments)
        atomic_write_json(stage / "metrics.json", metrics)
        atomic_write_json(stage / "run.json", run_environment(result))
        if plots and len(result.series["t_s"]) >= 2:
            _run_plots(result, stage)
    return Path(out_dir)


def _run_plots(result: RunResult, folder: Path) -> None:
    from weaver_sandbox.viz import plots

    label = controller_label(result.scenario)
    groups = {label: [result.series]}
    plots.plot_roll_pitch(groups, folder / "roll_pitch.png", title=f"{result.scenario.name}: body attitude")
    plots.plot_phase_planes(groups, folder / "phase_planes.png", segments=result.segments or None)
    plots.plot_foot_trajectories(result.series, folder / "feet.png")
    plots.plot_joint_torques(result.series, folder / "torques.png")
