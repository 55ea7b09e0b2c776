"""``weaver incline``: the steepest incline each controller set walks up and the steepest it stands on."""

from __future__ import annotations

import click

from weaver_sandbox.cli.options import batch_options, check_batch_options
from weaver_sandbox.cli.progress import run_with_progress
from weaver_sandbox.cli.tables import echo_table
from weaver_sandbox.studies import experiments as _ex

_HELP = f"""For each controller set, the steepest slope it walks up and the steepest it stands on.

\b
Walking: scenario {_ex.WALK_SCENARIO} (a plane incline, the robot starts on it) with terrain.angle_deg
set to each --angles value. Success: goal_reached, or the run completed (neither fell, stuck nor
diverged) after the body centre climbed >= {_ex.WALK_MIN_PROGRESS_M:g} m (horizontal) on the incline.
Standing: scenario {_ex.STATIC_SCENARIO} with each --static-angles value (the robot is set down
aligned with the incline). Success: the run neither fell nor diverged and no foot slid
{100 * _ex.STATIC_MAX_SLIP_M:g} cm or more (horizontal, from the first to the last tick; the body origin
is not used since the inclination controller moves it on purpose).

Writes into --out: incline.json, incline.md, incline_runs.csv, incline.png and every run's folder
under runs/. The folder is replaced only when everything is written.
"""


@click.command(help=_HELP)
@click.option("--controllers", default="position,impedance+inclination", show_default=True,
              help="Comma-separated controller sets ('name' or 'name+inclination').")
@click.option("--angles", default="10,15,20,25,30,35,40", show_default=True,
              help="Walking angles in deg, comma-separated.")
@click.option("--static-angles", default="20,30,40,45,50,55", show_default=True,
              help="Standing angles in deg, comma-separated.")
@click.option("--seed", "root_seed", type=int, default=0, show_default=True, help="Root seed (run 0 of it).")
@click.option("--walk-duration", type=float, default=None, help="Simulated time of a walking run in s "
              "(default: the scenario's 40 s).")
@click.option("--static-duration", type=float, default=None, help="Simulated time of a standing run in s "
              "(default: the scenario's 10 s).")
@batch_options("terrain.friction=1.3", "Skip all PNG plots.")
def incline(controllers, angles, static_angles, root_seed, walk_duration, static_duration, sets, workers, scheduler,
            out_dir, no_plots):
    from weaver_sandbox.io.results import staged_directory
    from weaver_sandbox.studies import batch

    ex = _ex
    check_batch_options(workers, root_seed)
    for name, d in (("--walk-duration", walk_duration), ("--static-duration", static_duration)):
        if d is not None and not d > 0:
            raise batch.ExperimentInputError(f"{name} must be a positive number of seconds, got {d:g}")
    fixed = [t for t in sets if t.partition("=")[0].strip() == "terrain.angle_deg"]
    if fixed:
        raise batch.ExperimentInputError(f"--set {fixed[0][:80]}: incline sets terrain.angle_deg itself "
                                         "(from --angles and --static-angles)")
    csets = ex.parse_controller_sets(controllers)
    walk = ex.parse_angles(angles, "--angles")
    static = ex.parse_angles(static_angles, "--static-angles")
    specs = ex.plan_incline(csets, walk, static, root_seed=root_seed, walk_duration_s=walk_duration,
                            static_duration_s=static_duration, extra=list(sets), plots=not no_plots)
    batch.check_specs(specs)
    click.echo(f"{len(specs)} runs: {len(csets)} controller set(s) x ({len(walk)} walking + {len(static)} standing "
               "angles)", err=True)
    with staged_directory(out_dir) as stage:
        records = run_with_progress(batch.place_specs(specs, stage), workers, "incline", scheduler)
        summary = ex.write_incline(records, stage, plots=not no_plots)
    print_incline(summary)
    click.echo(f"results in {out_dir}")


def print_incline(summary) -> None:
    rows = [["controller", "walks up to", "first walk failure", "stands up to", "first stand failure"]]
    for label, kinds in summary["controllers"].items():
        w, s = kinds.get("walk", {}), kinds.get("static", {})
        rows.append([label, _deg(w.get("steepest_success_deg")), _deg(w.get("first_failure_deg")),
                     _deg(s.get("steepest_success_deg")), _deg(s.get("first_failure_deg"))])
    echo_table(rows)


def _deg(v) -> str:
    return "-" if v is None else f"{v:g} deg"
