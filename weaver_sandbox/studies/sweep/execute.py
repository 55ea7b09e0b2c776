"""Running a sweep into its folder: one small JSON file per finished run, written atomically by this
process as each run finishes, so an interruption loses only the runs in flight and a re-run skips
every run whose file exists (the file name is the run id, a digest of the resolved scenario)."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from weaver_sandbox.core.errors import one_line
from weaver_sandbox.io.outdir import Report, claimed_folder
from weaver_sandbox.io.results import atomic_write_json
from weaver_sandbox.studies.batch import Pool, make_pool
from weaver_sandbox.studies.batch.pool import completed
from weaver_sandbox.studies.sweep.aggregate import aggregate
from weaver_sandbox.studies.sweep.design import Sweep, SweepRun
from weaver_sandbox.studies.sweep.model import SweepError
from weaver_sandbox.studies.sweep.records import (
    broken_files,
    count_stale,
    load_records,
    overwrite_problem,
    run_file,
    run_record,
    write_design,
)

Progress = Callable[[int, int, int], None]


@dataclass
class SweepOutcome:
    """What a call of :func:`run_sweep` did."""

    total: int
    skipped: int  #: finished before this call (their files existed)
    ran: int  #: finished by this call
    failed: list[tuple[str, str]]  #: (run_id, error) of runs whose execution raised (no file written)
    interrupted: bool = False
    stale_files: int = 0  #: run files in DIR/runs that belong to no run of this design
    broken: list[Path] = field(default_factory=list)  #: run files found truncated or corrupt (run again)
    done: set[str] = field(default_factory=set, repr=False)  #: run ids finished before this call

    @property
    def complete(self) -> bool:
        return self.skipped + self.ran == self.total


def run_sweep(sweep: Sweep, out_dir: str | os.PathLike, *, workers: int | None = None,
              scheduler: str | None = None, pool: Pool | None = None, progress: Progress | None = None,
              stop_after: int | None = None, aggregate_results: bool = True, plots: bool = True,
              report: Report | None = None) -> SweepOutcome:
    """Run every run of ``sweep`` that has no result file in ``out_dir/runs`` yet, then aggregate.

    ``pool``: use this one (not closed here) instead of ``batch.make_pool(workers, scheduler)``.
    ``progress(done, total, skipped)`` after every finished run. ``stop_after``: submit at most that
    many runs (tests of resumption). KeyboardInterrupt is caught: the outcome says ``interrupted``.
    The folder is held for this process while it runs (:func:`outdir.claimed_folder`: refused while
    another live weaver writes there; what a killed one left half-written is removed); ``report(line)``
    gets one line for that and one for run files found truncated or corrupt (they run again).
    """
    out = Path(out_dir)
    with claimed_folder(out, report):
        problem = overwrite_problem(sweep, out)
        if problem:
            raise SweepError(f"--out {out}: {problem}")
        (out / "runs").mkdir(parents=True, exist_ok=True)
        write_design(sweep, out)
        outcome = _plan(sweep, out, report)
        if progress is not None:
            progress(outcome.skipped, outcome.total, outcome.skipped)
        todo = [r for r in _unique(sweep.runs) if r.run_id not in outcome.done]
        if todo:
            run_pool = make_pool(workers, scheduler) if pool is None else pool
            try:
                _run_todo(sweep, out, todo, outcome, run_pool, progress, stop_after)
            finally:
                if pool is None:  # our own pool
                    run_pool.close()
        outcome.stale_files = count_stale(sweep, out)
        if aggregate_results:
            aggregate(sweep, out, plots=plots)
    return outcome


def _plan(sweep: Sweep, out: Path, report: Report | None) -> SweepOutcome:
    """What is done already: every valid run file (a truncated or corrupt one is not done: it runs again)."""
    done = load_records(sweep, out)
    total = len({r.run_id for r in sweep.runs})
    outcome = SweepOutcome(total=total, skipped=len(done), ran=0, failed=[], broken=broken_files(sweep, out, done),
                           done=set(done))
    if outcome.broken and report is not None:
        report(f"{len(outcome.broken)} run file(s) truncated or corrupt, run again: "
               f"{', '.join(p.name for p in outcome.broken[:3])}{' ...' if len(outcome.broken) > 3 else ''}")
    return outcome


def _run_todo(sweep: Sweep, out: Path, todo: list[SweepRun], outcome: SweepOutcome, pool: Pool,
              progress: Progress | None, stop_after: int | None) -> None:
    """Run ``todo`` on ``pool``, writing each finished run's file at once; failures are recorded."""
    try:
        for i, future in completed(pool, [r.batch_spec() for r in todo], limit=stop_after):
            run = todo[i]
            try:
                record = future.result()
            except Exception as exc:  # noqa: BLE001 -- reported, the run stays to do
                outcome.failed.append((run.run_id, f"{type(exc).__name__}: {one_line(str(exc))}"))
                continue
            atomic_write_json(run_file(out, run.run_id), run_record(run, sweep, record))
            outcome.ran += 1
            if progress is not None:
                progress(outcome.skipped + outcome.ran, outcome.total, outcome.skipped)
    except KeyboardInterrupt:
        outcome.interrupted = True
        pool.abort()


def _unique(runs: Iterable[SweepRun]) -> list[SweepRun]:
    seen: set[str] = set()
    out = []
    for r in runs:
        if r.run_id not in seen:
            seen.add(r.run_id)
            out.append(r)
    return out
