"""What every command owes its user: one clear line and exit code 2 for bad input, the --out folder
checked before anything runs, the exit status of an interrupted command and what it kept, and a
scenario loaded (its plug-ins built) before it runs. The options themselves: :mod:`.options`."""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator

import click

#: Exit status after Ctrl-C (SIGINT) and after SIGTERM: 128 + the signal number, as a shell reports it.
EXIT_SIGINT = 128 + signal.SIGINT
EXIT_SIGTERM = 128 + signal.SIGTERM

class UserInputError(click.ClickException):
    """Bad input as the command line reports it: one line (:func:`~weaver_sandbox.core.errors.one_line`,
    at most :data:`~weaver_sandbox.core.errors.MAX_LINE_CHARS` characters), exit code 2, no traceback.
    Raised by a command for its own options; an :class:`~weaver_sandbox.core.errors.InputError` from
    below becomes one in :meth:`weaver_sandbox.cli.LazyGroup.invoke`."""

    exit_code = 2

    def __init__(self, message: str) -> None:
        from weaver_sandbox.core.errors import one_line

        super().__init__(one_line(message))


class Terminated(KeyboardInterrupt):
    """SIGTERM (a batch system, ``kill``) raised in the command like Ctrl-C, so the same clean-up runs."""


def _note(text: str) -> None:
    click.echo(f"note: {text}", err=True)


def checked_out_dir(path, overwrite: bool):
    """``--out`` checked before anything runs (:func:`weaver_sandbox.io.outdir.check_out_dir`); a refusal
    is one line and exit code 2; stale staging folders found beside it are reported on stderr."""
    from weaver_sandbox.io import outdir

    _not_empty(path)
    return outdir.check_out_dir(path, overwrite=overwrite, report=_note)


def checked_sweep_dir(path, sweep_name: str):
    """A sweep's ``--out`` checked before anything runs: new, empty or this sweep's own folder."""
    from weaver_sandbox.io import outdir

    _not_empty(path)
    return outdir.check_sweep_dir(path, sweep_name, report=_note)


def _not_empty(path) -> None:
    """An empty ``--out`` (an unset shell variable: ``--out "$OUT"``) is refused, not read as the default."""
    if path is not None and not str(path).strip():
        raise UserInputError("--out is empty; give a folder (or leave --out out for the default)")


def note_kept(exc: BaseException, text: str) -> None:
    """Say, in the one line an interrupted command ends with, what it kept (the innermost note wins)."""
    if not getattr(exc, "kept", None):
        setattr(exc, "kept", text)  # noqa: B010 -- an ad-hoc attribute of any exception, read with getattr


@contextlib.contextmanager
def kept_on_interrupt(out) -> Iterator[None]:
    """A Ctrl-C or SIGTERM in the block ends with "...: nothing written; --out OUT left as it was" (a
    results folder appears complete or not at all)."""
    try:
        yield
    except KeyboardInterrupt as exc:
        note_kept(exc, f"nothing written; --out {out} left as it was")
        raise


@contextlib.contextmanager
def interrupt_exit_status():
    """Run a command so that Ctrl-C ends it with :data:`EXIT_SIGINT` (130) and SIGTERM with
    :data:`EXIT_SIGTERM` (143), with one line on stderr and no traceback.

    SIGTERM is raised in the command as :class:`Terminated` (a KeyboardInterrupt), once. The line says
    what was kept when the command noted it on the interrupt (:func:`note_kept`), e.g.
    ``interrupted (Ctrl-C): nothing written; --out results/x left as it was``. A command that exits 130
    itself gets 143 if it was SIGTERM.
    """
    received: list[int] = []

    def on_sigterm(signum, frame):
        first = not received
        received.append(signum)
        if first:
            raise Terminated

    try:
        old = signal.signal(signal.SIGTERM, on_sigterm)
    except ValueError:  # signal.signal outside the main thread: leave signals alone (D-164)
        old = None
    try:
        yield
    except KeyboardInterrupt as exc:
        kept = getattr(exc, "kept", None)
        word = "terminated (SIGTERM)" if received else "interrupted (Ctrl-C)"
        click.echo(f"{word}: {kept}" if kept else word, err=True)
        raise click.exceptions.Exit(EXIT_SIGTERM if received else EXIT_SIGINT) from None
    except SystemExit as exc:
        if exc.code == EXIT_SIGINT and received:
            raise click.exceptions.Exit(EXIT_SIGTERM) from None
        raise
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


def load_scenario_or_exit(name_or_path: str, overrides=()):
    """Load and validate a scenario to run it, its plug-ins built once (:func:`config.scenario.check_build`);
    a bad file or override, or a plug-in failing to build (any exception), becomes one line and exit code 2."""
    from weaver_sandbox.config.scenario import check_build, load_scenario

    return check_build(load_scenario(name_or_path, overrides), str(name_or_path))
