"""The ``weaver`` command line. Each command lives in its own module and is imported lazily, so
``weaver --help`` stays fast and a command's heavy imports (PyBullet, python-control) load only
when it runs. To add a command, add one line to ``COMMANDS``: where it lives and its one-line summary.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence
from typing import Any, NamedTuple

import click

from weaver_sandbox import __version__


class Command(NamedTuple):
    """A top-level command as the group knows it without importing it."""

    #: "module:attribute" of the click command, relative to this package.
    target: str
    #: Its line in ``weaver --help`` (<= 60 characters, so it fits an 80-column terminal without click
    #: cutting it mid-sentence); ``weaver COMMAND --help`` shows the command's docstring instead.
    summary: str


#: command name -> where it lives and its one line; the one home of both (D-161). Command modules keep
#: heavy imports (PyBullet, python-control) inside the command function.
COMMANDS: dict[str, Command] = {
    "run": Command(".run:run", "Run one scenario headless: series, metrics, plots, video."),
    "analyze": Command(".analyze:analyze", "Bode/step/pole-zero of the impedance loop; load-step bridge."),
    "hardware": Command(".hardware:hardware", "Drive the 30 Dynamixel servos, or the built-in emulator."),
    "urdf": Command(".urdf:urdf", "Generate or check urdf/weaver.urdf from the robot model."),
    "compare": Command(".compare:compare", "Controller sets on scenarios: mean +- std, S_roll/S_pitch."),
    "incline": Command(".incline:incline", "Steepest incline each controller walks up and stands on."),
    "reproduce": Command(".reproduce:reproduce", "The paper's experiments beside its numbers -> report.md."),
    "scenarios": Command(".listing:scenarios", "List the built-in scenarios."),
    "controllers": Command(".listing:controllers", "List the controller plug-ins and their parameters."),
    "bench": Command(".bench:bench", "Real-time factor: bare physics vs the full control stack."),
    "sweep": Command(".sweep:sweep", "Resumable parameter sweeps (local processes or Dask)."),
    "servo-bench": Command(".servo:servo_bench", "One servo on the bench: torque-speed, friction, heating."),
    "readme": Command(".readme:readme", "Regenerate the README's reproduction table from records."),
    "converge": Command(".converge:converge", "Metrics vs physics rate, solver iterations, ERP/CFM."),
    "view": Command(".view:view", "Replay a results folder in 3D in the browser (HTML)."),
}


class LazyGroup(click.Group):
    """A click group that imports a subcommand's module only when it is used."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(COMMANDS)

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        entry = COMMANDS.get(name)
        if entry is None:
            return None
        module_name, attr = entry.target.split(":")
        command = getattr(importlib.import_module(module_name, __name__), attr)
        command.short_help = entry.summary  # wherever click lists it, the table's line
        return command

    def main(self, args: Sequence[str] | None = None, prog_name: str | None = None,
             complete_var: str | None = None, standalone_mode: bool = True, **kwargs: Any) -> Any:
        """click's ``main``; a Ctrl-C that lands between the guarded steps (parsing, loading and running
        the command, each under :func:`~weaver_sandbox.cli.common.interrupt_exit_status`) is one line
        and exit 130 too, instead of click's "Aborted!" and exit 1."""
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **kwargs)
        try:
            status = super().main(args, prog_name, complete_var, standalone_mode=False, **kwargs)
        except click.exceptions.Abort as exc:
            if not isinstance(exc.__cause__, KeyboardInterrupt):
                click.echo("Aborted!", err=True)
                sys.exit(1)
            from weaver_sandbox.cli.common import EXIT_SIGINT

            click.echo("interrupted (Ctrl-C)", err=True)
            sys.exit(EXIT_SIGINT)
        except click.ClickException as exc:
            exc.show()
            sys.exit(exc.exit_code)
        sys.exit(status if isinstance(status, int) else 0)  # an int is an Exit's code (click's own convention)

    def invoke(self, ctx: click.Context):
        """Run the command: Ctrl-C exits 130, SIGTERM 143; bad input (:class:`~weaver_sandbox.core.errors.
        InputError`, raised anywhere) is one line and exit 2 -- the one place that turns it so. Any other
        exception is a bug and leaves as one (a traceback, exit 1)."""
        from weaver_sandbox.cli.common import UserInputError, interrupt_exit_status

        with interrupt_exit_status():  # first, so a Ctrl-C while the command loads is handled too
            from weaver_sandbox.core.errors import InputError

            try:
                return super().invoke(ctx)
            except InputError as exc:
                raise UserInputError(str(exc)) from None

    def make_context(self, *args, **kwargs) -> click.Context:
        """Parse the command line; a Ctrl-C meanwhile exits 130 like one in the command (not click's exit 1)."""
        from weaver_sandbox.cli.common import interrupt_exit_status

        with interrupt_exit_status():
            return super().make_context(*args, **kwargs)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The command list from :data:`COMMANDS`, without importing any command module."""
        rows = [(name, COMMANDS[name].summary) for name in self.list_commands(ctx)]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=LazyGroup)
@click.version_option(__version__, prog_name="weaver")
def main() -> None:
    """weaver-sandbox: simulate, compare and drive the 30-DoF hexapod Weaver."""
