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
    under a tqdm bar over runs on stderr; a missing Dask extra or an unreachable scheduler is one line."""
    from tqdm import tqdm

    from weaver_sandbox.studies.batch import run_many

    finished = 0
    with tqdm(total=len(specs), desc=label, unit="run", disable=None, leave=False) as bar:
        def done(record) -> None:
            nonlocal finished
            finished += 1
            name = run_name(record)
            if bar.disable:  # not a terminal (CI, a log file): one plain line per finished run instead
                click.echo(f"{label}: {finished}/{len(specs)} {name}: {record.status}", err=True)
            bar.set_postfix_str(f"{name}: {record.status}", refresh=False)
            bar.update(1)

        return run_many(specs, workers=workers, scheduler=scheduler, on_done=done)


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
