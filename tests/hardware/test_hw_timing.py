"""The tick schedule's overrun policy (D-202): a late tick is skipped, never caught up; N in a row stop the run.

A fake clock makes the schedule exact; one run on the emulated bus injects a stall into the controller.
"""

import time

import numpy as np
import pytest

from weaver_sandbox.hardware.loop import StanceRamp, run_loop
from weaver_sandbox.hardware.robot import DynamixelRobot
from weaver_sandbox.hardware.timing import OverrunStop, TickClock

from support.rig import rig


class FakeTime:
    """A clock that only moves when slept on or stalled."""

    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t

    def sleep(self, s):
        self.t += s


def _tick(clock, fake, work_s):
    fake.t += work_s  # the loop's own work (or a stall) before it waits
    clock.step()


def test_a_stall_is_skipped_not_caught_up_and_reported_in_the_percentiles():
    fake = FakeTime()
    clock = TickClock(0.01, fake, fake.sleep)
    for _ in range(50):
        _tick(clock, fake, 0.002)
    _tick(clock, fake, 0.035)  # injected stall: 3.5 periods late
    after = fake.t
    for _ in range(49):
        _tick(clock, fake, 0.002)
    periods = np.diff(clock.times_s)
    assert clock.overruns == 1 and clock.longest_in_row == 1
    assert clock.times_s[51] == pytest.approx(after + 0.01)  # the schedule restarts from the stall: no burst
    assert periods.min() == pytest.approx(0.01)  # never two ticks closer than one period
    stats = clock.stats(100.0, 0, 0)
    assert stats.p50_period_s == pytest.approx(0.01) and stats.max_period_s == pytest.approx(0.035)
    assert stats.p99_period_s > 0.01 and "p50 10.0 / p99" in stats.summary() and "1 overruns" in stats.summary()


def test_overruns_in_a_row_stop_after_the_configured_number():
    fake = FakeTime()
    clock = TickClock(0.01, fake, fake.sleep, stop_after=3)
    for _ in range(5):
        _tick(clock, fake, 0.002)
    _tick(clock, fake, 0.025)
    _tick(clock, fake, 0.002)  # on time again: the count starts over
    _tick(clock, fake, 0.025)
    _tick(clock, fake, 0.025)
    with pytest.raises(OverrunStop, match="3 ticks in a row"):
        _tick(clock, fake, 0.025)
    assert clock.overruns == 4


class Stalling(StanceRamp):
    """Holds the start pose; from tick ``start`` on every step takes ``stall_s`` (an injected stall)."""

    def __init__(self, q, start, stall_s):
        super().__init__(q, 1.0)
        self.k, self.start, self.stall_s = 0, start, stall_s

    def step(self, obs):
        self.k += 1
        if self.k > self.start:
            time.sleep(self.stall_s)
        return super().step(obs)


def test_the_adapter_stops_safely_after_the_overruns_in_a_row():
    with rig(control_rate_hz=50.0, overrun_stop_after=3, comm_failure_window_s=2.0) as (emu, cfg):
        with DynamixelRobot(cfg) as robot:
            result = run_loop(robot, Stalling(robot.read().q_rad, 10, 0.06), duration_s=np.inf, max_ticks=200)
            stats = robot.tick_stats()
        assert robot.torque_report is not None and robot.torque_report.complete
    assert result.stop_reason is not None and "3 ticks in a row" in result.stop_reason
    assert 13 <= len(result.t_s) <= 20 and stats.longest_overrun_run == 3
    assert stats.max_period_s >= 0.06
