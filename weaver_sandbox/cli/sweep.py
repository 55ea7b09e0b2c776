"""``weaver sweep``: a grid or random sample of scenario variants on local processes or a Dask cluster."""

from __future__ import annotations

import contextlib

import click

from weaver_sandbox.cli.common import UserInputError, checked_sweep_dir, note_kept
from weaver_sandbox.cli.options import scheduler_option
from weaver_sandbox.cli.progress import lazy_progress


@click.command()
@click.argument("sweep_file", metavar="SWEEP.yaml")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="Results folder; re-running with the same folder continues a sweep where it stopped.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Local worker processes (default: one per CPU; 1 runs serially in this process).")
@scheduler_option
@click.option("--dry-run", is_flag=True, help="Validate the sweep and list its design; run nothing.")
@click.option("--no-plots", is_flag=True, help="Skip the PNG plots.")
def sweep(sweep_file, out_dir, workers, scheduler, dry_run, no_plots):
    """Run every scenario variant of SWEEP.yaml (see weaver_sandbox/studies/sweep/ for the format; a bare
    name such as impedance_grid is one of the example sweeps shipped with the package) and
    aggregate the results into OUT/sweep.csv, OUT/summary.csv and plots. Finished runs are kept in
    OUT/runs/, so an interrupted sweep continues where it stopped when run again."""
    from weaver_sandbox.studies import batch
    from weaver_sandbox.studies import sweep as sw

    if workers is not None and scheduler is not None:
        raise UserInputError("--workers applies to local processes; with --scheduler the Dask cluster's workers run")
    design = sw.load_sweep(sweep_file, import_files=not dry_run)  # a dry run imports no plug-in file
    out_dir = checked_sweep_dir(out_dir, design.name)
    problem = sw.overwrite_problem(design, out_dir)
    if problem:
        raise UserInputError(f"--out {out_dir}: {problem}")
    n_runs = len(design.runs)
    n_points = len({r.point for r in design.runs})
    click.echo(f"{design.name}: {n_runs} runs = {n_points} design points x {design.spec.seeds} seed(s), "
               f"bases {', '.join(design.spec.bases)}; swept {', '.join(design.spec.swept_keys) or 'nothing'}")
    if dry_run:
        for r in design.runs[:50]:
            params = ", ".join(f"{k}={sw.yaml_scalar(v)}" for k, v in r.params.items())
            click.echo(f"  {r.index:5d} {r.run_id} {r.base} seed={r.seed} {params}")
        if n_runs > 50:
            click.echo(f"  ... {n_runs - 50} more")
        return
    pool = batch.make_pool(workers, scheduler)
    click.echo(f"running on {pool.description}")
    with _progress(design.name) as on_progress:
        try:
            outcome = sw.run_sweep(design, out_dir, pool=pool, progress=on_progress, plots=not no_plots,
                                   report=lambda line: click.echo(f"note: {line}", err=True))
        finally:
            with contextlib.suppress(KeyboardInterrupt):
                pool.close()
    click.echo(f"{outcome.total} runs: {outcome.skipped} done before, {outcome.ran} run now, "
               f"{len(outcome.failed)} failed; results in {out_dir} (sweep.csv, summary.csv, plots)")
    if outcome.stale_files:
        click.echo(f"note: {outcome.stale_files} run file(s) in {out_dir}/runs belong to no run of this sweep "
                   "(an earlier version of the file); they are not aggregated")
    if outcome.interrupted:
        raise _interrupted(outcome, out_dir)
    if outcome.failed:
        for rid, err in outcome.failed[:5]:
            click.echo(f"failed {rid}: {err}", err=True)
        raise SystemExit(1)


def _interrupted(outcome, out_dir) -> KeyboardInterrupt:
    """The interrupt again, after aggregating, so the exit-status wrapper prints one line: the signal and
    what was kept."""
    stop = KeyboardInterrupt()
    note_kept(stop, f"{outcome.skipped + outcome.ran} of {outcome.total} runs kept in {out_dir}/runs; "
                    "run the same command again to continue")
    return stop


def _progress(label: str):
    """A progress bar over runs with the time left; yields on_progress(done, total, skipped)."""
    return lazy_progress(desc=label, unit="run", smoothing=0.1, dynamic_ncols=True)
