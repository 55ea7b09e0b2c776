"""The control tick's schedule, its overrun policy and its statistics (period percentiles, overruns).

Overrun policy (D-202): a tick whose wait finds its due time already past is an *overrun*; it runs at
once, and missed ticks are skipped, never caught up: less than a period late, the next tick keeps its
place on the schedule; more, the schedule restarts from now, so a stall never becomes a burst of
back-to-back ticks that would send goals faster than the control period. Optionally (``overrun_stop_after`` in the
hardware config, 0 = never) that many overruns in a row end the run with a safe stop
(:class:`OverrunStop`): a loop that cannot hold its period for that long is not controlling the robot.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from weaver_sandbox.hardware.safety import SafetyStop


class OverrunStop(SafetyStop):
    """The control loop overran its period ``overrun_stop_after`` ticks in a row."""


@dataclass(frozen=True)
class TickStats:
    """Achieved control timing: ticks, mean rate (Hz), worst period (s), overruns; ``failed_reads``: reads
    that failed after all retries (stale ticks), ``retried_reads``: sync read attempts that failed;
    ``p50_period_s`` / ``p99_period_s``: median and 99th percentile of the tick periods (s);
    ``longest_overrun_run``: most overruns in a row."""

    ticks: int
    target_rate_hz: float
    mean_rate_hz: float
    max_period_s: float
    overruns: int
    failed_reads: int
    retried_reads: int
    p50_period_s: float = 0.0
    p99_period_s: float = 0.0
    longest_overrun_run: int = 0

    def summary(self) -> str:
        return (f"{self.ticks} ticks at {self.mean_rate_hz:.1f} Hz (target {self.target_rate_hz:.1f}), "
                f"period p50 {1e3 * self.p50_period_s:.1f} / p99 {1e3 * self.p99_period_s:.1f} / "
                f"max {1e3 * self.max_period_s:.1f} ms, {self.overruns} overruns "
                f"(at most {self.longest_overrun_run} in a row), "
                f"{self.failed_reads} failed reads ({self.retried_reads} failed attempts)")


@dataclass
class TickClock:
    """Waits for the next tick every ``dt_s`` (s); a late tick resets the schedule (no catch-up burst).

    ``stop_after``: raise :class:`OverrunStop` from :meth:`step` at that many overruns in a row (0: never)."""

    dt_s: float
    clock: Callable[[], float]
    sleep: Callable[[float], None]
    next_s: float | None = None
    times_s: list[float] = field(default_factory=list)
    overruns: int = 0
    stop_after: int = 0
    in_row: int = 0
    longest_in_row: int = 0

    def step(self) -> None:
        """Sleep until the next tick is due and record its time; apply the overrun policy."""
        now = self.clock()
        if self.next_s is None:
            self.next_s = now + self.dt_s
        if self.next_s > now:
            self.sleep(self.next_s - now)
            self.in_row = 0
        else:
            self.overruns += 1
            self.in_row += 1
            self.longest_in_row = max(self.longest_in_row, self.in_row)
        t = self.clock()
        self.times_s.append(t)
        self.next_s += self.dt_s
        if self.next_s < t:
            self.next_s = t + self.dt_s
        if self.stop_after and self.in_row >= self.stop_after:
            raise OverrunStop(f"the control loop overran its {1e3 * self.dt_s:.1f} ms period {self.in_row} ticks "
                              f"in a row (overrun_stop_after: {self.stop_after})")

    def stats(self, target_rate_hz: float, failed_reads: int, retried_reads: int) -> TickStats:
        """Timing of the ticks so far."""
        periods = np.diff(np.asarray(self.times_s))
        if not len(periods):
            return TickStats(len(self.times_s), target_rate_hz, 0.0, 0.0, self.overruns, failed_reads, retried_reads)
        p50, p99 = np.percentile(periods, [50.0, 99.0])
        return TickStats(len(self.times_s), target_rate_hz, float(1.0 / periods.mean()), float(periods.max()),
                         self.overruns, failed_reads, retried_reads, float(p50), float(p99), self.longest_in_row)
