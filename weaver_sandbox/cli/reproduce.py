"""``weaver reproduce``: the paper's experiments with a Markdown report beside the paper's numbers."""

from __future__ import annotations

import shutil
import textwrap

import click

from weaver_sandbox.cli.common import UserInputError
from weaver_sandbox.cli.options import check_batch_options, out_folder_option, scheduler_option, workers_option
from weaver_sandbox.cli.progress import run_with_progress


@click.command()
@click.option("--full", is_flag=True, help="The paper's repetition counts (3 flat and incline runs per controller, "
              "15 impedance runs on the testbed) and finer angle sweeps; 71 runs (the recorded wall time: "
              "docs/reproduction/full/reproduce.json, wall_time_s).")
@click.option("--runs", type=int, default=None, help="Runs per controller for the flat and table V experiments and "
              "impedance runs on the testbed (default: quick 1 / 1 / 3, full 3 / 3 / 15).")
@click.option("--seed", "root_seed", type=int, default=0, show_default=True,
              help="Root seed: run k of every experiment uses child k of numpy SeedSequence(seed).")
@workers_option
@scheduler_option
@out_folder_option(default="results/reproduce", show_default=True,
              help="Results folder (replaced only when the report is complete).")
@click.option("--max-duration", "max_duration_s", type=float, default=None,
              help="Cap every run's simulated time in s (smoke tests only: the report then says so).")
@click.option("--profile", type=click.Choice(["reference", "fast"]), default="reference", show_default=True,
              help="Engine profile of every run (sim.profile; reproduce.json names it). fast (228 Hz) is not "
              "validated for the static incline limits and the testbed: D-103 (docs/design/performance.md).")
@click.option("--no-run-plots", is_flag=True, help="Skip the per-run PNGs under runs/ (the report's figures stay).")
@click.option("--record", is_flag=True, help="Also store reproduce.json (with the commit) as "
              "docs/reproduction/<quick|full>/reproduce.json and regenerate the README's table from it.")
def reproduce(full, runs, root_seed, workers, scheduler, out_dir, max_duration_s, profile, no_run_plots, record):
    """Run the paper's experiments (section IV) and write report.md with its figures.

    \b
    Table IV (flat: power, velocity, CoT), table V (CoT walking up 10/20/30 deg), the walking and
    static incline limits, and the multi-terrain testbed (S_roll/S_pitch in segments A and B-D,
    CoT reduction in A, CoT and R_a along x like fig. 12, phase planes like fig. 13), every number
    beside the paper's, with the evidence wherever the simulation differs. Also writes
    reproduce.json, runs.csv and every run's folder under runs/. Progress is shown in simulated
    seconds with the time left (the runs start longest first); the recorded wall times are in
    docs/reproduction/*/reproduce.json. Each claim gets a verdict: 'yes' only within the tolerance
    report.md states.
    """
    import time
    from dataclasses import replace

    from weaver_sandbox.io.results import staged_directory
    from weaver_sandbox.studies import batch
    from weaver_sandbox.studies import reproduce as report
    from weaver_sandbox.studies.reproduce.readme import git_commit

    check_batch_options(workers, root_seed)
    if runs is not None:
        batch.check_repeats("--runs", runs)
    if max_duration_s is not None and not max_duration_s > 0:
        raise batch.ExperimentInputError(f"--max-duration must be > 0 s, got {max_duration_s}")
    if record and max_duration_s is not None:
        raise batch.ExperimentInputError("--record stores the README's numbers: not with --max-duration")
    cfg = (report.ReproduceConfig.full_counts if full else report.ReproduceConfig.quick)(runs, root_seed)
    cfg = replace(cfg, max_duration_s=max_duration_s, profile=profile)
    specs = report.plan_reproduction(cfg)
    if no_run_plots:
        specs = [replace(s, plots=False) for s in specs]
    batch.check_specs(specs)
    click.echo(f"{'full' if full else 'quick'} reproduction: {len(specs)} runs, {workers} worker(s), "
               f"profile {profile}", err=True)
    t0, commit = time.perf_counter(), git_commit()  # the code the runs use: read before they start
    with staged_directory(out_dir) as stage:
        records = run_with_progress(batch.place_specs(specs, stage), workers, "reproduce", scheduler)
        a = report.write_report(records, cfg, stage, wall_time_s=time.perf_counter() - t0, commit=commit)
    if max_duration_s is not None:  # the same warning report.md opens with
        click.echo(f"smoke test: every run capped at {max_duration_s:g} s of simulated time; these verdicts are "
                   "not the paper's experiments", err=True)
    echo_claims(a["checks"])
    click.echo(f"report: {out_dir}/report.md ({a['wall_time_s']:.0f} s): every number, its tolerance and evidence")
    if record:
        _record(a)


def echo_claims(checks, width: int | None = None) -> None:
    """Verdict and claim per check, the claim wrapped at word boundaries to the terminal width."""
    width = width or shutil.get_terminal_size((100, 24)).columns
    vw = max(len("verdict"), *(len(c["verdict"]) for c in checks)) if checks else len("verdict")
    click.echo(f"{'verdict'.ljust(vw)}  paper's claim")
    for c in checks:
        lines = textwrap.wrap(c["claim"], width=max(30, width - vw - 2)) or [""]
        click.echo(f"{c['verdict'].ljust(vw)}  {lines[0]}")
        for line in lines[1:]:
            click.echo(f"{' ' * vw}  {line}")


def _record(a) -> None:
    from weaver_sandbox.studies.reproduce import readme

    try:
        path = readme.write_record(a)
        changed = readme.update_readme()
    except OSError as exc:  # the record or the README cannot be written: one line, not a traceback
        raise UserInputError(str(exc)) from None
    click.echo(f"record: {path}; README.md {'updated' if changed else 'unchanged'}")
