"""How far a batch of runs is and how long the rest will take, from each run's expected work.

A run's work is its simulated duration (s): the runs of one batch differ in length far more than in
cost per simulated second, so the share of simulated seconds finished is an honest progress figure
where the share of runs finished is not (a reproduction's testbed runs are 30 times a flat one).
The runs are submitted longest first (:func:`longest_first`), which shortens the batch on a few
workers and leaves short runs for the end, where the estimate matters most.

The remaining time (:meth:`Eta.remaining_s`) counts worker-seconds: each finished run says how many
wall seconds it took in its worker (``RunRecord.wall_time_s``), giving the workers' speed in simulated
seconds per wall second; the runs in flight have used ``elapsed x workers - (time of the finished
runs)`` worker-seconds so far (every worker is busy while runs are left); what is left, divided by the
workers, is the estimate. Times in s on any monotonic clock (the caller's, so tests use a fake one).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


def expected_work_s(spec) -> float:
    """A run's expected work: the simulated seconds of its scenario (``spec.resolved``, else the scenario
    loaded from its name and overrides without importing plug-in files); 1 for a spec that does not load
    (its run reports the problem)."""
    from weaver_sandbox.config.scenario import load_scenario
    from weaver_sandbox.core.errors import InputError

    scenario = getattr(spec, "resolved", None)
    if scenario is None:
        try:
            scenario = load_scenario(spec.scenario, list(spec.overrides), import_files=False)
        except InputError:
            return 1.0
    duration = float(scenario.duration_s)
    return duration if duration > 0 else 1.0


def longest_first(work_s: Sequence[float]) -> list[int]:
    """Indices of the runs, longest expected work first (ties in their given order)."""
    return sorted(range(len(work_s)), key=lambda i: -work_s[i])


@dataclass
class Eta:
    """The progress and remaining time of a batch whose runs have ``work_s`` simulated seconds each,
    on ``workers`` parallel workers (None: unknown, e.g. a Dask cluster; then the batch's own
    throughput so far decides), started at ``t0_s``."""

    work_s: Sequence[float]
    workers: int | None
    t0_s: float
    _done_runs: int = 0
    _done_work_s: float = 0.0
    _done_wall_s: float = 0.0

    @property
    def total_work_s(self) -> float:
        return float(sum(self.work_s))

    @property
    def fraction(self) -> float:
        """Share of the simulated seconds finished (0..1)."""
        total = self.total_work_s
        return self._done_work_s / total if total > 0 else 1.0

    @property
    def runs_done(self) -> int:
        return self._done_runs

    def finish(self, work_s: float, run_wall_s: float) -> None:
        """A run of ``work_s`` simulated seconds finished after ``run_wall_s`` wall seconds in its worker."""
        self._done_runs += 1
        self._done_work_s += float(work_s)
        self._done_wall_s += max(0.0, float(run_wall_s))

    def remaining_s(self, now_s: float) -> float | None:
        """Estimated wall seconds until the last run finishes; None before any run has finished."""
        if not self._done_runs:
            return None
        left_work = self.total_work_s - self._done_work_s
        if left_work <= 0:
            return 0.0
        elapsed = max(0.0, now_s - self.t0_s)
        if self.workers is None or self._done_wall_s <= 0:
            return elapsed * left_work / self._done_work_s  # throughput of the batch so far
        speed = self._done_work_s / self._done_wall_s  # simulated s per wall s, per worker
        left_runs = max(1, len(self.work_s) - self._done_runs)
        busy = min(self.workers, left_runs)
        in_flight = max(0.0, elapsed * self.workers - self._done_wall_s)  # worker-s spent on unfinished runs
        return max(0.0, (left_work / speed - in_flight) / busy)


def format_duration(seconds: float | None) -> str:
    """``'?'``, ``'45 s'``, ``'3 min 20 s'`` or ``'1 h 05 min'``: a remaining time for people."""
    if seconds is None:
        return "?"
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"
