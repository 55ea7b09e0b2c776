"""``weaver compare``: controller sets on scenarios, N seeded runs each, mean +- std and S_roll/S_pitch."""

from __future__ import annotations

import click

from weaver_sandbox.cli.common import UserInputError, out_folder_option, workers_option

#: ``--scheduler`` of the batch commands (compare, incline, reproduce, sweep).
scheduler_option = click.option(
    "--scheduler", metavar="ADDRESS", default=None,
    help="Run on a Dask distributed cluster, e.g. tcp://head:8786 (needs the 'dask' extra); the cluster's "
         "workers run, not --workers.")




OUT_HELP = "Results folder (new, empty or an earlier result with --overwrite)."


def batch_options(set_example: str, no_plots_help: str):
    """The options every batch command shares: --set, --workers, --scheduler, --out/--overwrite, --no-plots."""
    def decorate(f):
        f = click.option("--no-plots", is_flag=True, help=no_plots_help)(f)
        f = out_folder_option(required=True, help=OUT_HELP)(f)
        f = scheduler_option(f)
        f = workers_option(f)
        return click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
                            help=f"Override a scenario key in every run, e.g. --set {set_example} (repeatable).")(f)
    return decorate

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


def leg_and_posture(controller: str | None, inclination: bool | None) -> tuple[str | None, bool | None]:
    """``--controller`` in the syntax of ``--controllers`` (``name`` or ``name+inclination``) with
    ``--inclination/--no-inclination``: the leg plug-in and the inclination switch (None: the scenario's).
    ``name+inclination`` with ``--no-inclination`` is a contradiction (exit 2)."""
    from weaver_sandbox.studies.experiments import parse_controller_set

    if controller is None:
        return None, inclination
    cs = parse_controller_set(controller)
    if cs.inclination and inclination is False:
        raise UserInputError(f"--controller {controller} switches inclination on, --no-inclination off: give one")
    return cs.leg, True if cs.inclination else inclination


def check_batch_options(workers: int, root_seed: int) -> None:
    """--workers and --seed of a batch command; ExperimentInputError if out of range."""
    from weaver_sandbox.studies.batch import ExperimentInputError

    if workers < 1:
        raise ExperimentInputError(f"--workers must be >= 1, got {workers}")
    if root_seed < 0:
        raise ExperimentInputError(f"--seed must be >= 0, got {root_seed}")


def _scenario_names(scenarios) -> list[str]:
    """The scenarios' own names (for folders and tables); a bad scenario is one clear error."""
    from weaver_sandbox.config.scenario import load_scenario
    from weaver_sandbox.studies.batch import ExperimentInputError

    names = [load_scenario(s).name for s in scenarios]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ExperimentInputError(f"scenario {sorted(dup)[0]!r} is listed twice")
    return names


def run_with_progress(specs, workers: int, label: str, scheduler: str | None = None):
    """Run ``specs`` (:func:`batch.run_many` on ``workers`` processes or the Dask cluster at ``scheduler``)
    under a tqdm bar over runs on stderr; a missing Dask extra or an unreachable scheduler is one line."""
    from tqdm import tqdm

    from weaver_sandbox.studies.batch import run_many

    finished = 0
    with tqdm(total=len(specs), desc=label, unit="run", disable=None, leave=False) as bar:
        def done(record) -> None:
            nonlocal finished
            finished += 1
            name = run_name(record)
            if bar.disable:  # not a terminal (CI, a log file): one plain line per finished run instead
                click.echo(f"{label}: {finished}/{len(specs)} {name}: {record.status}", err=True)
            bar.set_postfix_str(f"{name}: {record.status}", refresh=False)
            bar.update(1)

        return run_many(specs, workers=workers, scheduler=scheduler, on_done=done)


def run_name(record) -> str:
    """A finished run as progress lines name it: scenario, the experiment's variable (angle or tag),
    controller set, repetition and seed, e.g. ``incline_walk 20 deg / position run 1 (seed 7)``."""
    tag = record.spec.tag.split(":", 1)[-1] if record.spec.tag else ""
    try:
        tag = f"{float(tag):g} deg"
    except ValueError:  # not an angle: the tag is shown as it is
        pass
    where = record.scenario_name + (f" {tag}" if tag and tag != record.scenario_name else "")
    return f"{where} / {record.label} run {record.spec.run_index + 1} (seed {record.seed})"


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


def echo_table(rows) -> None:
    """Rows of strings as left-aligned columns."""
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        click.echo("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())
