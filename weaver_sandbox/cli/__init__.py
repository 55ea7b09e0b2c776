"""The ``weaver`` command line. Each command lives in its own module and is imported lazily, so
``weaver --help`` stays fast and a command's heavy imports (PyBullet, python-control) load only
when it runs. To add a command, add one line to ``COMMANDS``.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence
from typing import Any

import click

from weaver_sandbox import __version__

#: command name -> "module:attribute" of a click command, relative to this package.
#: Command modules keep heavy imports (PyBullet, python-control) inside the command function.
COMMANDS: dict[str, str] = {
    "run": ".run:run",
    "analyze": ".analyze:analyze",
    "hardware": ".hardware:hardware",
    "urdf": ".urdf:urdf",
    "compare": ".compare:compare",
    "incline": ".incline:incline",
    "reproduce": ".reproduce:reproduce",
    "scenarios": ".listing:scenarios",
    "controllers": ".listing:controllers",
    "bench": ".bench:bench",
    "sweep": ".sweep:sweep",
    "servo-bench": ".servo:servo_bench",
    "readme": ".readme:readme",
    "converge": ".converge:converge",
}

#: One line per command for ``weaver --help`` (<= 60 characters, so it fits an 80-column terminal
#: without click cutting it mid-sentence); ``weaver COMMAND --help`` has the full text.
SHORT_HELP: dict[str, str] = {
    "run": "Run one scenario headless: series, metrics, plots, video.",
    "analyze": "Bode/step/pole-zero of the impedance loop; load-step bridge.",
    "hardware": "Drive the 30 Dynamixel servos, or the built-in emulator.",
    "urdf": "Generate or check urdf/weaver.urdf from the robot model.",
    "compare": "Controller sets on scenarios: mean +- std, S_roll/S_pitch.",
    "incline": "Steepest incline each controller walks up and stands on.",
    "reproduce": "The paper's experiments beside its numbers -> report.md.",
    "scenarios": "List the built-in scenarios.",
    "controllers": "List the controller plug-ins and their parameters.",
    "bench": "Real-time factor: bare physics vs the full control stack.",
    "sweep": "Resumable parameter sweeps (local processes or Dask).",
    "readme": "Regenerate the README's reproduction table from records.",
    "servo-bench": "One servo on the bench: torque-speed, friction, heating.",
    "converge": "Metrics vs physics rate, solver iterations, ERP/CFM.",
}


class LazyGroup(click.Group):
    """A click group that imports a subcommand's module only when it is used."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(COMMANDS)

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        target = COMMANDS.get(name)
        if target is None:
            return None
        module_name, attr = target.split(":")
        module = importlib.import_module(module_name, __name__)
        return getattr(module, attr)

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

    def _short_help(self, ctx: click.Context, name: str) -> str:
        """The command's own short help (imports its module); empty for an unknown name."""
        command = self.get_command(ctx, name)
        return "" if command is None else command.get_short_help_str(60)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The command list from :data:`SHORT_HELP`, without importing every command module."""
        rows = [(name, SHORT_HELP.get(name) or self._short_help(ctx, name)) for name in self.list_commands(ctx)]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=LazyGroup)
@click.version_option(__version__, prog_name="weaver")
def main() -> None:
    """weaver-sandbox: simulate, compare and drive the 30-DoF hexapod Weaver."""
