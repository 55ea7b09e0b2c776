"""``weaver servo-bench``: the single-servo bench (torque-speed, hysteresis, shutdown under load)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import click

from weaver_sandbox.cli.common import UserInputError
from weaver_sandbox.cli.options import out_folder_option

#: Simulated time of the constant-load experiment (s): at least 10, at most two hours.
ENDURANCE_RANGE_S = (10.0, 7200.0)


@click.command("servo-bench")
@out_folder_option(required=True,
                   help="Results folder (new, empty, or an earlier servo-bench result with --overwrite) for "
                        "servo_torque_speed.png, servo_hysteresis.png, servo_endurance.png, summary.json.")
@click.option("--endurance-s", type=float, default=1800.0, show_default=True,
              help=f"Simulated time of the constant-load (shutdown) experiment ({ENDURANCE_RANGE_S[0]:g} to "
                   f"{ENDURANCE_RANGE_S[1]:g} s).")
def servo_bench(out_dir: Path, endurance_s: float) -> None:
    """Run the MX-64 / MX-106 servo model on a numpy bench and plot it next to the datasheet."""
    from weaver_sandbox.io.results import atomic_write_text, staged_directory
    from weaver_sandbox.studies.servo_bench import run_bench

    low, high = ENDURANCE_RANGE_S
    if not (math.isfinite(endurance_s) and low <= endurance_s <= high):
        raise UserInputError(f"--endurance-s must be a number of seconds from {low:g} to {high:g}, got {endurance_s:g}")
    with staged_directory(out_dir) as stage:
        result = run_bench(stage, endurance_s=endurance_s, progress=lambda s: click.echo(f"  {s}", err=True))
        atomic_write_text(stage / "summary.json", json.dumps(result, indent=2))
    for name, values in result.items():
        click.echo(f"{name}: {json.dumps(values)}")
    click.echo(f"figures in {out_dir}")
