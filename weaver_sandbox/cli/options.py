"""The command-line options more than one command shares, and their checks: ``--workers``,
``--scheduler``, ``--out``/``--overwrite``, ``--set`` and ``--no-plots`` of the batch commands (compare,
incline, reproduce, converge, sweep), ``--controller``/``--inclination`` of ``run``, and the range checks
of numeric options. A bad value is refused in one line, exit 2, before anything runs."""

from __future__ import annotations

import functools
import math
import os

import click

from weaver_sandbox.cli.common import UserInputError, checked_out_dir, kept_on_interrupt

#: ``--workers`` of the experiment commands: the CPUs (at most 4) by default; results do not depend on it.
workers_option = click.option(
    "--workers", type=int, default=lambda: min(4, os.cpu_count() or 1),
    help="Parallel simulation processes (default: the CPUs, at most 4; results do not depend on it).")

#: ``--scheduler`` of the batch commands (compare, incline, reproduce, converge, sweep).
scheduler_option = click.option(
    "--scheduler", metavar="ADDRESS", default=None,
    help="Run on a Dask distributed cluster, e.g. tcp://head:8786 (needs the 'dask' extra); the cluster's "
         "workers run, not --workers.")

OVERWRITE_HELP = ("Replace an earlier weaver result in --out (only one the sandbox wrote, with nothing added "
                  "or changed since).")
overwrite_option = click.option("--overwrite", is_flag=True, help=OVERWRITE_HELP)

#: ``--out`` help of a batch command.
OUT_HELP = "Results folder (new, empty or an earlier result with --overwrite)."


def out_folder_option(*, dest: str = "out_dir", **kwargs):
    """``--out`` (passed to the command as ``dest``) and ``--overwrite`` of a command that writes one results
    folder; the folder is checked with :func:`~weaver_sandbox.cli.common.checked_out_dir` before the
    command's body runs and the body gets it as a :class:`pathlib.Path`. ``kwargs`` go to the ``--out``
    option (help, default...)."""
    def decorate(fn):
        @functools.wraps(fn)
        def checked(*args, **params):
            params[dest] = checked_out_dir(params[dest], params.pop("overwrite"))
            with kept_on_interrupt(params[dest]):
                return fn(*args, **params)

        return click.option("--out", dest, type=click.Path(), **kwargs)(overwrite_option(checked))

    return decorate


def batch_options(set_example: str, no_plots_help: str):
    """The options every batch command shares: --set, --workers, --scheduler, --out/--overwrite, --no-plots."""
    def decorate(f):
        f = click.option("--no-plots", is_flag=True, help=no_plots_help)(f)
        f = out_folder_option(required=True, help=OUT_HELP)(f)
        f = scheduler_option(f)
        f = workers_option(f)
        return click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
                            help=f"Override a scenario key in every run, e.g. --set {set_example} (repeatable).")(f)
    return decorate


def check_batch_options(workers: int, root_seed: int) -> None:
    """--workers and --seed of a batch command; ExperimentInputError if out of range."""
    from weaver_sandbox.studies.batch import ExperimentInputError

    if workers < 1:
        raise ExperimentInputError(f"--workers must be >= 1, got {workers}")
    if root_seed < 0:
        raise ExperimentInputError(f"--seed must be >= 0, got {root_seed}")


def leg_and_posture(controller: str | None, inclination: bool | None) -> tuple[str | None, bool | None]:
    """``--controller`` in the syntax of ``--controllers`` (``name`` or ``name+inclination``) with
    ``--inclination/--no-inclination``: the leg plug-in and the inclination switch (None: the scenario's).
    ``name+inclination`` with ``--no-inclination`` is a contradiction (exit 2)."""
    from weaver_sandbox.studies.experiments import parse_controller_set

    if controller is None:
        return None, inclination
    cs = parse_controller_set(controller)
    if cs.inclination and inclination is False:
        raise UserInputError(f"--controller {controller} switches inclination on, --no-inclination off: give one")
    return cs.leg, True if cs.inclination else inclination


def check_number(name: str, value: float | None, *, minimum: float = 0.0, allow_equal: bool = False,
                 unit: str = "", why: str = "") -> None:
    """Raise UserInputError unless value is finite and > minimum (>= with allow_equal); None passes."""
    if value is None:
        return
    ok = math.isfinite(value) and (value >= minimum if allow_equal else value > minimum)
    if not ok:
        rel = ">=" if allow_equal else ">"
        unit_text = f" {unit}" if unit else ""
        raise UserInputError(f"{name} must be a finite number {rel} {minimum:g}{unit_text}, got {value:g}{why}")


def check_range(name: str, value: float | None, bounds: tuple[float, float], *, unit: str = "", why: str = "",
                open_low: bool = False) -> None:
    """Raise UserInputError unless value is finite and within bounds (lower bound excluded with open_low)."""
    if value is None:
        return
    lo, hi = bounds
    ok = math.isfinite(value) and (value > lo if open_low else value >= lo) and value <= hi
    if not ok:
        unit_text = f" {unit}" if unit else ""
        low = "(" if open_low else "["
        raise UserInputError(f"{name} must be in {low}{lo:g}, {hi:g}]{unit_text}, got {value:g}"
                             f"{f' ({why})' if why else ''}")


def check_seconds(option: str, value: float | None, *, zero_ok: bool = False) -> None:
    """A duration option: a finite number of seconds, > 0 (>= 0 with ``zero_ok``); None (not given) passes."""
    if value is None:
        return
    if not (math.isfinite(value) and (value >= 0.0 if zero_ok else value > 0.0)):
        raise UserInputError(f"{option} must be a finite number of seconds {'>= 0' if zero_ok else '> 0'}, "
                             f"got {value:g}")
