"""``weaver compare``: controller sets on scenarios, N seeded runs each, mean +- std and S_roll/S_pitch."""

from __future__ import annotations

import click

from weaver_sandbox.cli.options import batch_options, check_batch_options
from weaver_sandbox.cli.progress import run_with_progress
from weaver_sandbox.cli.tables import echo_table


@click.command()
@click.argument("scenarios", nargs=-1, required=True)
@click.option("--runs", type=int, default=3, show_default=True, help="Seeded runs per scenario and controller set.")
@click.option("--controllers", "controllers", default="position,impedance+inclination", show_default=True,
              help="Comma-separated controller sets: a leg plug-in name (position, impedance, module:Class, "
                   "file.py:Class), '+inclination' switches the inclination controller on.")
@click.option("--seed", "root_seed", type=int, default=0, show_default=True,
              help="Root seed: run k uses child k of numpy SeedSequence(seed), the same for every set.")
@click.option("--duration", "duration_s", type=float, default=None, help="Simulated time per run in s "
              "(default: each scenario's).")
@batch_options("terrain.friction=0.8", "Skip all PNG plots (runs and comparison).")
def compare(scenarios, runs, controllers, root_seed, duration_s, sets, workers, scheduler, out_dir, no_plots):
    """Compare controller sets on SCENARIO... (built-in names or YAML files).

    Writes into --out: comparison.csv (one row per run), summary.csv and comparison.json (mean +- std
    per scenario x controller, S_roll/S_pitch), comparison.md, plots, and each run's own folder under
    runs/. S_i (eq. 23) uses the first 'position' set without inclination as the reference
    (unstabilised) set, else the first set listed. The folder is replaced only when everything is
    written.
    """
    from weaver_sandbox.studies import batch
    from weaver_sandbox.studies import experiments as ex

    check_batch_options(workers, root_seed)
    batch.check_repeats("--runs", runs)
    csets = ex.parse_controller_sets(controllers)
    names = _scenario_names(scenarios)
    specs = ex.plan_comparison(list(scenarios), csets, runs, root_seed, duration_s, list(sets), names,
                               plots=not no_plots)
    batch.check_specs(specs)
    from weaver_sandbox.io.results import staged_directory

    click.echo(f"{len(specs)} runs: {len(scenarios)} scenario(s) x {len(csets)} controller set(s) x {runs} run(s); "
               f"reference for S_i: {ex.reference_set(csets).label}", err=True)
    with staged_directory(out_dir) as stage:
        records = run_with_progress(batch.place_specs(specs, stage), workers, "compare", scheduler)
        data = ex.write_comparison(records, stage, sets=csets, runs=runs, root_seed=root_seed, plots=not no_plots)
    print_summary(data["summary"], data["variance_reduction_pct"], data["reference"])
    click.echo(f"results in {out_dir}")


def _scenario_names(scenarios) -> list[str]:
    """The scenarios' own names (for folders and tables); a bad scenario is one clear error."""
    from weaver_sandbox.config.scenario import load_scenario
    from weaver_sandbox.studies.batch import ExperimentInputError

    names = [load_scenario(s).name for s in scenarios]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ExperimentInputError(f"scenario {sorted(dup)[0]!r} is listed twice")
    return names


def print_summary(summary, s_table, reference: str) -> None:
    """Mean +- std per scenario x controller, then S_i against the reference."""
    from weaver_sandbox.studies.batch.tables import fmt_num, fmt_stats, fmt_statuses
    from weaver_sandbox.studies.experiments import TABLE_METRICS

    header = ["scenario", "controller", "status", *(h for _, h in TABLE_METRICS)]
    rows = [header]
    for sc, by_label in summary.items():
        for label, s in by_label.items():
            rows.append([sc, label, fmt_statuses(s["statuses"]),
                         *(fmt_stats(s["metrics"][m], 3) for m, _ in TABLE_METRICS)])
    echo_table(rows)
    srows = [["scenario", "controller", "part", "S_roll %", "S_pitch %"]]
    for sc, by_label in s_table.items():
        for label, by_range in by_label.items():
            for part, s in by_range.items():
                srows.append([sc, label, part, fmt_num(s["s_roll_pct"], 3), fmt_num(s["s_pitch_pct"], 3)])
    if len(srows) > 1:
        click.echo(f"\nvariance reduction (eq. 23) against {reference}:")
        echo_table(srows)
