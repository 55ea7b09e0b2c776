"""``weaver run``: one scenario, headless, into a results folder."""

from __future__ import annotations

import click

from weaver_sandbox.cli.common import UserInputError, checked_out_dir, kept_on_interrupt, load_scenario_or_exit
from weaver_sandbox.cli.options import leg_and_posture, overwrite_option
from weaver_sandbox.cli.progress import tick_progress
from weaver_sandbox.cli.tables import print_metrics_table


@click.command()
@click.argument("scenario")
@click.option("--controller", "controller", default=None,
              help="Leg controller plug-in, optionally '+inclination' (e.g. position, impedance+inclination, "
                   "module:Class or file.py:Class). Default: the scenario's.")
@click.option("--inclination/--no-inclination", default=None, help="Inclination controller on/off. Default: the "
              "scenario's.")
@click.option("--seed", type=int, default=None, help="Random seed (terrain, noise). Default: the scenario's.")
@click.option("--duration", "duration_s", type=float, default=None, help="Simulated time in s.")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="Override any scenario key, e.g. "
              "--set terrain.angle_deg=25 (repeatable).")
@click.option("--out", "out_dir", type=click.Path(), default=None,
              help="Results folder (default results/run/<scenario>); a folder holding anything else is refused.")
@overwrite_option
@click.option("--gui", is_flag=True, help="Show the PyBullet window (needs a display).")
@click.option("--video", type=click.Path(dir_okay=False), default=None,
              help="Render the run to an MP4 or GIF file, outside --out, in an existing folder. An existing file "
                   "is kept unless --overwrite is given, which then also replaces an earlier video (a file of "
                   "the same format) at this path.")
@click.option("--no-plots", is_flag=True, help="Skip the PNG plots.")
def run(scenario, controller, inclination, seed, duration_s, sets, out_dir, overwrite, gui, video, no_plots):
    """Run SCENARIO (a built-in name like 'flat' or a YAML file) and write the resolved scenario,
    series.csv, metrics.json and plots into --out."""
    from weaver_sandbox.io.video import VideoPathError
    from weaver_sandbox.studies.batch import run_overrides, save_run
    from weaver_sandbox.studies.runner import run_scenario

    controller, inclination = leg_and_posture(controller, inclination)
    sc = load_scenario_or_exit(scenario, run_overrides(controller, inclination, seed, duration_s, sets))
    out_dir = checked_out_dir(f"results/run/{sc.name}" if out_dir is None else out_dir, overwrite)
    recorder = _video_recorder(video, overwrite, out_dir) if video else None
    with kept_on_interrupt(out_dir):
        with tick_progress(f"{sc.name}") as on_tick:
            result = run_scenario(sc, gui=gui, on_tick=on_tick, frame_hook=recorder)  # a plug-in's error: a bug
        save_run(result, out_dir, plots=not no_plots)
        if recorder is not None:
            try:
                recorder.save()
            except VideoPathError as exc:  # a file appeared at --video during the run: kept; say where results are
                raise UserInputError(f"--video: {exc}; results in {out_dir}") from None
    print_metrics_table({f"{sc.name} [{result.status}]": result.metrics})
    click.echo(f"results in {out_dir}")


def _video_recorder(path: str, overwrite: bool, out_dir):
    """The --video recorder, its path checked before the run (:func:`weaver_sandbox.io.video.check_video_path`)."""
    from weaver_sandbox.io.video import VideoRecorder, check_video_path

    return VideoRecorder(check_video_path(path, overwrite=overwrite, out_dir=out_dir), overwrite=overwrite)
