"""Progress of a long command on stderr: a tqdm bar over control ticks (``run``) or over runs (the
batch commands, sweep), hidden when stderr is not a terminal; a batch then prints one plain line per
finished run instead."""

from __future__ import annotations

import contextlib

import click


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


def run_with_progress(specs, workers: int, label: str, scheduler: str | None = None):
    """Run ``specs`` (:func:`batch.run_many` on ``workers`` processes or the Dask cluster at ``scheduler``)
    under a bar on stderr weighted by each run's simulated seconds, with the remaining time of
    :class:`~weaver_sandbox.studies.batch.eta.Eta`; without a terminal one plain line per finished run.
    A missing Dask extra or an unreachable scheduler is one line."""
    import time

    from tqdm import tqdm

    from weaver_sandbox.studies.batch import run_many
    from weaver_sandbox.studies.batch.eta import Eta, expected_work_s, format_duration

    work = [expected_work_s(s) for s in specs]
    eta = Eta(work, None if scheduler else workers, time.monotonic())
    bar_format = "{desc}: {percentage:3.0f}% of {total:.0f} sim s |{bar}| {elapsed} elapsed, {postfix}"
    with tqdm(total=eta.total_work_s, desc=label, disable=None, leave=False, bar_format=bar_format) as bar:
        def done(record) -> None:
            run_work = float(record.scenario.duration_s)  # the resolved scenario the run ran
            eta.finish(run_work, record.wall_time_s)
            left = f"about {format_duration(eta.remaining_s(time.monotonic()))} left"
            if bar.disable:  # not a terminal (CI, a log file): one plain line per finished run instead
                click.echo(f"{label}: {eta.runs_done}/{len(specs)} runs, {100 * eta.fraction:.0f} % of the "
                           f"simulated time, {left}: {run_name(record)}: {record.status}", err=True)
            bar.set_postfix_str(f"{left}; {run_name(record)}: {record.status}", refresh=False)
            bar.update(run_work)

        return run_many(specs, workers=workers, scheduler=scheduler, on_done=done, work_s=work)


def run_name(record) -> str:
    """A finished run as progress lines name it: scenario, the experiment's variable (angle or tag),
    controller set, repetition and seed, e.g. ``incline_walk 20 deg / position run 1 (seed 7)``."""
    tag = record.spec.tag.split(":", 1)[-1] if record.spec.tag else ""
    try:
        tag = f"{float(tag):g} deg"
    except ValueError:  # not an angle: the tag is shown as it is
        pass
    where = record.scenario_name + (f" {tag}" if tag and tag != record.scenario_name else "")
    return f"{where} / {record.label} run {record.spec.run_index + 1} (seed {record.seed})"
