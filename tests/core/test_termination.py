"""End conditions of a run, judged the same for every controller."""

import numpy as np
import pytest

from weaver_sandbox.core.termination import (
    DIVERGED,
    FELL,
    GOAL_REACHED,
    STUCK,
    TerminationMonitor,
    TerminationRules,
)

DT = 1 / 38


def _monitor(**kw):
    moving = kw.pop("moving", True)
    return TerminationMonitor(TerminationRules(**kw), DT, (0.0, 0.0), 0.0, moving=moving)


def _tick(m, x=0.0, rpy=(0.0, 0.0, 0.0), vel=(0.1, 0, 0), touch=False):
    return m.update(np.array([x, 0.0, 0.15]), np.array(rpy), np.array(vel), touch)


def test_walking_forward_is_not_ended():
    m = _monitor(stuck_time_s=1.0)
    assert all(_tick(m, x=0.1 * k * DT) is None for k in range(200))


def test_no_progress_while_commanded_is_stuck_after_window():
    m = _monitor(stuck_time_s=1.0, stuck_distance_m=0.02)
    results = [_tick(m, x=0.0) for _ in range(60)]
    first = results.index(STUCK)
    assert first == pytest.approx(38, abs=1)


def test_standing_still_without_command_is_never_stuck():
    m = _monitor(stuck_time_s=0.5, moving=False)
    assert all(_tick(m) is None for _ in range(100))


def test_tilt_beyond_limit_is_fell():
    m = _monitor(max_tilt_rad=np.radians(45))
    assert _tick(m, rpy=(np.radians(40), 0, 0)) is None
    assert _tick(m, rpy=(np.radians(35), np.radians(35), 0)) == FELL  # combined tilt ~49 deg


def test_brief_body_scrape_is_not_a_fall_but_resting_is():
    m = _monitor(body_contact_time_s=0.5)
    assert all(_tick(m, touch=True) is None for _ in range(10))
    assert _tick(m, touch=False) is None
    out = [_tick(m, touch=True) for _ in range(25)]
    assert out[-1] == FELL and out.index(FELL) == 18


def test_goal_and_divergence():
    m = _monitor(goal_distance_m=1.0)
    assert _tick(m, x=1.01) == GOAL_REACHED
    assert _tick(_monitor(), x=np.nan) == DIVERGED
    assert _tick(_monitor(), vel=(100.0, 0, 0)) == DIVERGED
