"""``weaver converge``: the physics convergence study (rate, solver iterations, ERP/CFM)."""

from __future__ import annotations

import click

from weaver_sandbox.cli.options import check_batch_options, out_folder_option, scheduler_option, workers_option
from weaver_sandbox.cli.progress import run_with_progress


@click.command()
@click.option("--quick", is_flag=True, help="A small grid (380 Hz, 20 iterations, both; 4-8 s runs).")
@click.option("--reps", type=int, default=3, show_default=True,
              help="Repetitions of the reference (seeds 0..reps-1 of --seed) for the run-to-run spread.")
@click.option("--seed", "root_seed", type=int, default=0, show_default=True, help="Root seed of the repetitions.")
@workers_option
@scheduler_option
@out_folder_option(default="results/converge", show_default=True, help="Results folder.")
@click.option("--max-duration", "max_duration_s", type=float, default=None,
              help="Cap every run's simulated time in s (smoke tests only).")
@click.option("--validate", is_flag=True, help="Instead of the grid: the quick reproduction with sim.profile "
              "reference and fast side by side in one batch -> validation.json (verdicts, CoT/velocity, wall).")
def converge(quick, reps, root_seed, workers, scheduler, out_dir, max_duration_s, validate):
    """Every metric the reproduction uses against the physics engine's settings.

    \b
    Physics rate 1140 / 570 / 380 / 228 Hz (the control rate stays 38 Hz: 30 / 15 / 10 / 6 physics
    steps per tick), solver iterations 10, contactERP 0.04, globalCFM 1e-4 (one axis at a time;
    --quick: 380 Hz, 20 iterations and both), each against the reference (1140 Hz, 50 iterations, Bullet's
    defaults) on the same seed: CoT, velocity, foot slip on flat ground and on the testbed (plus its
    progress and S_roll / S_pitch in segment A), incline verdicts either side of each limit. The
    reference runs --reps times to show the run-to-run spread. Writes converge.json and
    converge_*.png, and names the coarsest setting that keeps every metric within 3 % (or the spread)
    and every verdict: the candidate for sim.profile fast. --validate checks the chosen profile.
    """
    import time

    from weaver_sandbox.io.results import staged_directory
    from weaver_sandbox.studies import batch
    from weaver_sandbox.studies import converge as study

    if validate:
        return _validate(root_seed, workers, scheduler, out_dir, max_duration_s)
    check_batch_options(workers, root_seed)
    batch.check_repeats("--reps", reps, minimum=2, why=" (the spread needs two runs)")
    _check_duration(max_duration_s)
    grid, study_cases = study.settings(quick), study.cases(quick)
    specs = study.plan_study(grid, study_cases, reps=reps, root_seed=root_seed, max_duration_s=max_duration_s)
    batch.check_specs(specs)
    click.echo(f"convergence study: {len(grid)} settings x {len(study_cases)} cases, {len(specs)} runs", err=True)
    t0 = time.perf_counter()
    config = {"quick": quick, "reps": reps, "root_seed": root_seed, "max_duration_s": max_duration_s,
              "workers": workers}
    with staged_directory(out_dir) as stage:
        records = run_with_progress(specs, workers, "converge", scheduler)
        config["wall_time_s"] = time.perf_counter() - t0
        a = study.write_study(records, grid, study_cases, config, stage)
    _echo(a)
    click.echo(f"results: {out_dir}/converge.json and {len(a['figures'])} figures")


def _echo(a) -> None:
    click.echo(f"{'setting':<18} {'holds':<6} {'worst':>7} {'speed-up':>8}")
    for r in a["settings"]:
        worst = "-" if r["worst_rel"] is None else f"{100 * r['worst_rel']:.1f}%"
        sp = "-" if r["speedup"] is None else f"x{r['speedup']:.2f}"
        click.echo(f"{r['name']:<18} {'yes' if r['holds'] else 'no':<6} {worst:>7} {sp:>8}")
    fast = a.get("fast")
    click.echo(f"fast candidate: {fast['setting']} (x{fast['speedup']:.2f})" if fast else
               "fast candidate: none holds")


def _check_duration(max_duration_s) -> None:
    from weaver_sandbox.studies.batch import ExperimentInputError

    if max_duration_s is not None and not max_duration_s > 0:
        raise ExperimentInputError(f"--max-duration must be > 0 s, got {max_duration_s}")


def _validate(root_seed, workers, scheduler, out_dir, max_duration_s) -> None:
    """The side-by-side reproduction (reference vs fast) into ``out_dir``/validation.json."""
    import json
    import time

    from weaver_sandbox.io.results import staged_directory
    from weaver_sandbox.studies import batch
    from weaver_sandbox.studies.converge import json_ready
    from weaver_sandbox.studies.converge.validate import compare, plan_validation

    check_batch_options(workers, root_seed)
    _check_duration(max_duration_s)
    specs = plan_validation(root_seed, max_duration_s)
    batch.check_specs(specs)
    click.echo(f"fast profile validation: {len(specs)} runs (quick reproduction x reference, fast)", err=True)
    t0 = time.perf_counter()
    with staged_directory(out_dir) as stage:
        records = run_with_progress(specs, workers, "validate", scheduler)
        v = json_ready(compare(records) | {"batch_wall_s": time.perf_counter() - t0, "root_seed": root_seed,
                                           "max_duration_s": max_duration_s})
        (stage / "validation.json").write_text(json.dumps(v, indent=1, allow_nan=False) + "\n")
    click.echo(f"verdicts {v['verdicts']}; CoT/velocity within 3 %: {v['all_within_tolerance']}; "
               f"wall ratio {v['wall_ratio']:.2f}x")
    for d in v["deltas"]:
        rel = "-" if d["rel"] is None else f"{100 * d['rel']:+.1f} %"
        click.echo(f"  {d['what']}: {rel}")
