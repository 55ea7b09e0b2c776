"""The comparison experiment (``weaver compare``): controller sets x scenarios x seeded runs, mean +- std
per group and S_roll / S_pitch (eq. 23) against a reference set, as CSV, JSON, Markdown and plots."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from weaver_sandbox.io.results import atomic_write_json, atomic_write_text
from weaver_sandbox.studies.batch import (
    ExperimentInputError,
    RunRecord,
    RunSpec,
    aggregate,
    derive_seeds,
    run_overrides,
    variance_reduction_table,
)
from weaver_sandbox.studies.batch.stats import group_records
from weaver_sandbox.studies.batch.tables import (
    fmt_num,
    fmt_stats,
    fmt_statuses,
    markdown_table,
    records_csv,
    summary_csv,
)
from weaver_sandbox.studies.experiments.sets import ControllerSet, reference_set, slug

#: Columns of the comparison's Markdown and terminal tables.
TABLE_METRICS = (("distance_m", "distance m"), ("mean_velocity_mps", "velocity m/s"),
                 ("mean_power_w", "power W"), ("cot", "CoT"), ("roll_var_rad2", "Var roll rad^2"),
                 ("pitch_var_rad2", "Var pitch rad^2"), ("roughness_ra_m", "R_a m"))


def plan_comparison(scenarios: Sequence[str], sets: Sequence[ControllerSet], runs: int, root_seed: int = 0,
                    duration_s: float | None = None, extra: Sequence[str] = (),
                    scenario_names: Sequence[str] | None = None, plots: bool = True) -> list[RunSpec]:
    """Specs of every scenario x controller set x run, seeds from :func:`derive_seeds`.

    Run folders are ``runs/<scenario>/<set>/run<k>_seed<seed>`` (relative; :func:`place_specs` roots them).
    ``scenario_names``: the scenarios' own names for the folders (default: the arguments, slugged).
    """
    if runs < 1:
        raise ExperimentInputError(f"--runs must be >= 1, got {runs}")
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0):
        raise ExperimentInputError(f"--duration must be a positive number of seconds, got {duration_s:g}")
    names = list(scenario_names) if scenario_names is not None else [slug(Path(s).stem) for s in scenarios]
    seeds = derive_seeds(root_seed, runs)
    specs = []
    for sc, name in zip(scenarios, names, strict=True):
        for cs in sets:
            for k, seed in enumerate(seeds):
                ov = tuple(run_overrides(cs.leg, cs.inclination, seed, duration_s, extra))
                specs.append(RunSpec(sc, ov, cs.label, k, seed, "", f"runs/{name}/{cs.slug}/run{k + 1}_seed{seed}",
                                     plots))
    return specs


def comparison_markdown(summary: Mapping, s_table: Mapping, reference_label: str, *, runs: int, root_seed: int,
                        seeds: Sequence[int]) -> str:
    """The comparison as Markdown: per scenario a mean +- std table and the S_i table."""
    lines = ["# Controller comparison", "",
             f"{runs} run(s) per scenario and controller set; run k uses seed k of "
             f"`SeedSequence({root_seed})` ({', '.join(str(s) for s in seeds)}), the same for every set "
             "(same terrain layout, paired runs). Values are mean +- sample std over runs; a CoT of a run "
             "without progress is infinite and counted as `+k inf`, not averaged.", "",
             f"Variance reduction S_i (eq. 23) = 100 (1 - Var(X_i, set) / Var(X_i, reference)) with the "
             f"reference (unstabilised) set **{reference_label}**; roll and pitch samples from the ground-truth "
             "body attitude, pooled over a set's runs; positive means the set moves the body less.", ""]
    for sc, by_label in summary.items():
        lines += [f"## {sc}", ""]
        rows = []
        for label, s in by_label.items():
            rows.append([label, str(s["n_runs"]), fmt_statuses(s["statuses"]),
                         *(fmt_stats(s["metrics"][m]) for m, _ in TABLE_METRICS)])
        lines.append(markdown_table(["controller", "runs", "status", *(h for _, h in TABLE_METRICS)], rows))
        if sc in s_table:
            rows = []
            for label, by_range in s_table[sc].items():
                for rng_name, s in by_range.items():
                    rows.append([label, rng_name, fmt_num(s["s_roll_pct"], 3), fmt_num(s["s_pitch_pct"], 3)])
            lines += [f"S_i against **{reference_label}**:", "",
                      markdown_table(["controller", "part", "S_roll %", "S_pitch %"], rows)]
        lines.append("")
    return "\n".join(lines)


def _saved(figure_or_path: object) -> Path:
    """A plot function's result when it was given a path: the PNG written."""
    assert isinstance(figure_or_path, Path), "a plot given a path returns the Path it wrote"
    return figure_or_path


def comparison_plots(records: Sequence[RunRecord], folder: Path, reference_label: str) -> list[Path]:
    """Per scenario: metric comparison with error bars, roll/pitch, phase planes, and along-x CoT for
    terrains with segments."""
    from weaver_sandbox.viz import plots

    written: list[Path] = []
    for sc, by_label in group_records(records).items():
        name = slug(sc)
        summaries = {label: [r.metrics for r in runs] for label, runs in by_label.items()}
        written.append(_saved(plots.plot_metric_comparison(
            summaries, folder / f"metrics_{name}.png",
            metrics=("mean_power_w", "mean_velocity_mps", "cot", "roll_var_rad2", "pitch_var_rad2"),
            title=f"{sc}: controllers compared (mean +- std over runs)")))
        groups = {label: [r.series for r in runs if len(r.series.get("t_s", ())) >= 2]
                  for label, runs in by_label.items()}
        groups = {k: v for k, v in groups.items() if v}
        if not groups:
            continue
        written.append(_saved(plots.plot_roll_pitch(groups, folder / f"roll_pitch_{name}.png",
                                             title=f"{sc}: body roll and pitch")))
        segments = next((r.segments for runs in by_label.values() for r in runs if r.segments), None)
        written.append(_saved(plots.plot_phase_planes(groups, folder / f"phase_planes_{name}.png", segments=segments,
                                               title=f"{sc}: roll and pitch phase planes")))
        if segments:
            band = next((lb for lb in groups if lb != reference_label), next(iter(groups)))
            written.append(_saved(plots.plot_testbed_cot(groups, folder / f"cot_along_x_{name}.png",
                                                  bin_edges_m=testbed_bins(segments), band=band, segments=segments,
                                                  title=f"{sc}: CoT and roughness along x")))
    return written


def testbed_bins(segments: Mapping[str, Sequence[float]], width_m: float = 0.1) -> np.ndarray:
    """Bin edges of world x0 from 0.6 m before the first segment to its end, ``width_m`` wide."""
    x0 = min(float(v[0]) for v in segments.values()) - 0.6
    x1 = max(float(v[1]) for v in segments.values())
    n = max(1, int(math.ceil((x1 - x0) / width_m - 1e-9)))
    return x0 + width_m * np.arange(n + 1)


def write_comparison(records: Sequence[RunRecord], folder: Path, *, sets: Sequence[ControllerSet], runs: int,
                     root_seed: int, plots: bool = True) -> dict:
    """Write comparison.csv, summary.csv, comparison.json, comparison.md and the plots into ``folder``;
    return the JSON content."""
    ref = reference_set(sets)
    summary = aggregate(records)
    s_table = variance_reduction_table(records, ref.label)
    seeds = derive_seeds(root_seed, runs)
    atomic_write_text(folder / "comparison.csv", records_csv(records))
    atomic_write_text(folder / "summary.csv", summary_csv(summary))
    data = {"reference": ref.label, "sets": [s.key for s in sets], "runs": runs, "root_seed": root_seed,
            "seeds": seeds, "summary": summary, "variance_reduction_pct": s_table}
    atomic_write_json(folder / "comparison.json", data)
    atomic_write_text(folder / "comparison.md",
                      comparison_markdown(summary, s_table, ref.label, runs=runs, root_seed=root_seed, seeds=seeds))
    if plots:
        comparison_plots(records, folder, ref.label)
    return data
