"""``weaver hardware``: ping, stand, run on the 30 Dynamixel servos, or emulate them on a pty.

Every subcommand reads the hardware config (``--config``, default the packaged Weaver template)
with ``--port`` / ``--baud`` overriding it. Bad config -> exit 2; a refused start, a safety stop,
a lost port or an error -> exit 1 with the reason; SIGINT -> 130, SIGTERM / SIGHUP -> 128 + signum.
Every exit of ``stand`` / ``run`` attempts torque off on every servo and prints what they confirmed.
Ctrl-C stops a run into the configured safe state; with ``safe_state: hold`` the servos hold until
a second Ctrl-C (or ``--hold-s``), then torque goes off; SIGTERM and SIGHUP switch torque off at once.
"""

from __future__ import annotations

from pathlib import Path

import click

from weaver_sandbox.cli.hardware.connection import BAUD_OPTION, CONFIG_OPTION, PORT_OPTION, load_config
from weaver_sandbox.cli.hardware.drive import run, stand
from weaver_sandbox.cli.hardware.emulate import emulate


@click.group("hardware")
def hardware() -> None:
    """Drive Weaver's 30 Dynamixel servos (Protocol 2.0), or emulate them for a dry run."""


# --- the bus tools: ping, torque-off, reboot (stand, run: drive.py; emulate: emulate.py) ------------


@click.command("ping")
@PORT_OPTION
@BAUD_OPTION
@CONFIG_OPTION
def ping(port: str | None, baud: int | None, config_path: Path | None) -> None:
    """Ping every configured servo: ID, joint, model, position, voltage, temperature, errors. Exit 1 on a problem."""
    from weaver_sandbox.hardware.report import probe_table
    from weaver_sandbox.hardware.safety import StartRefused
    from weaver_sandbox.hardware.tools import probe_bus

    cfg = load_config(config_path, port, baud)
    try:
        probes = probe_bus(cfg)
    except StartRefused as exc:
        raise click.ClickException(str(exc)) from None
    for line in probe_table(probes):
        click.echo(line)
    bad = [p for p in probes if p.problem]
    click.echo(f"{len(probes) - len(bad)} of {len(probes)} servos ok on {cfg.port}")
    if bad:
        raise SystemExit(1)


@click.command("torque-off")
@PORT_OPTION
@BAUD_OPTION
@CONFIG_OPTION
def torque_off(port, baud, config_path) -> None:
    """Switch torque off on every configured servo (verified); exit 1 if one did not confirm."""
    from weaver_sandbox.hardware.safety import StartRefused
    from weaver_sandbox.hardware.tools import torque_off_servos

    cfg = load_config(config_path, port, baud)
    try:
        failed = torque_off_servos(cfg)
    except StartRefused as exc:
        raise click.ClickException(str(exc)) from None
    if failed:
        raise click.ClickException(f"no confirmation from ids {failed}")
    click.echo("torque off on all servos")


@click.command("reboot")
@PORT_OPTION
@BAUD_OPTION
@CONFIG_OPTION
@click.option("--id", "ids", type=int, multiple=True, help="Servo ID to reboot (repeatable; default all).")
def reboot(port, baud, config_path, ids: tuple[int, ...]) -> None:
    """REBOOT servos to clear their Hardware Error Status (torque is off afterwards)."""
    from weaver_sandbox.hardware.safety import StartRefused
    from weaver_sandbox.hardware.tools import reboot_servos

    cfg = load_config(config_path, port, baud)
    try:
        done = reboot_servos(cfg, list(ids) or None)
    except StartRefused as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(f"rebooted {len(done)} servo(s): {done}")


for _command in (ping, stand, run, torque_off, reboot, emulate):
    hardware.add_command(_command)
