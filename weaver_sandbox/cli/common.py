"""Helpers shared by CLI commands: one clear message and exit code 2 for bad input, the --out folder
checked before anything runs, and the exit status of an interrupted command."""

from __future__ import annotations

import contextlib
import functools
import os
import signal
from collections.abc import Iterator

import click

#: Exit status after Ctrl-C (SIGINT) and after SIGTERM: 128 + the signal number, as a shell reports it.
EXIT_SIGINT = 128 + signal.SIGINT
EXIT_SIGTERM = 128 + signal.SIGTERM

#: ``--workers`` of the experiment commands: the CPUs (at most 4) by default; results do not depend on it.
workers_option = click.option(
    "--workers", type=int, default=lambda: min(4, os.cpu_count() or 1),
    help="Parallel simulation processes (default: the CPUs, at most 4; results do not depend on it).")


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


OVERWRITE_HELP = ("Replace an earlier weaver result in --out (only one the sandbox wrote, with nothing added "
                  "or changed since).")
overwrite_option = click.option("--overwrite", is_flag=True, help=OVERWRITE_HELP)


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


def out_folder_option(*, dest: str = "out_dir", **kwargs):
    """``--out`` (passed to the command as ``dest``) and ``--overwrite`` of a command that writes one results
    folder; the folder is checked with :func:`checked_out_dir` before the command's body runs and the
    body gets it as a :class:`pathlib.Path`. ``kwargs`` go to the ``--out`` option (help, default...)."""
    def decorate(fn):
        @functools.wraps(fn)
        def checked(*args, **params):
            params[dest] = checked_out_dir(params[dest], params.pop("overwrite"))
            with kept_on_interrupt(params[dest]):
                return fn(*args, **params)

        return click.option("--out", dest, type=click.Path(), **kwargs)(overwrite_option(checked))

    return decorate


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
    except ValueError:  # not the main thread: leave signals alone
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


@contextlib.contextmanager
def lazy_progress(**bar_kwargs):
    """A tqdm bar (on stderr, hidden when not a terminal) made at the first ``update(done, total,
    initial=0)`` call, when the total is known; yields ``update``."""
    from tqdm import tqdm

    bar = None

    def update(done: int, total: int, initial: int = 0) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, initial=initial, disable=None, **bar_kwargs)
        bar.update(done - bar.n)

    try:
        yield update
    finally:
        if bar is not None:
            bar.close()


def tick_progress(label: str):
    """A progress bar over control ticks; yields on_tick(i, n)."""
    return lazy_progress(desc=label, unit="tick", leave=False, mininterval=0.5)


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return "-" if value is None else str(value)


def print_metrics_table(rows: dict[str, dict], keys=None) -> None:
    """A plain table: one row per run (or controller), headline metrics as columns."""
    keys = keys or ("distance_m", "mean_velocity_mps", "mean_power_w", "cot", "roll_var_rad2", "pitch_var_rad2",
                    "roughness_ra_m")
    header = ["run", *keys]
    table = [header] + [[name, *(_fmt(m.get(k)) for k in keys)] for name, m in rows.items()]
    widths = [max(len(r[i]) for r in table) for i in range(len(header))]
    for r in table:
        click.echo("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))
