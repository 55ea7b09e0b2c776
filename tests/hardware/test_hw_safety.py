"""The pure guard logic (no bus): goal limits and rate limit, non-finite goals, comm window, status checks."""

import numpy as np
import pytest

from weaver_sandbox.hardware.protocol import HardwareError
from weaver_sandbox.hardware.safety import (
    CommWatch,
    GoalLimits,
    NonFiniteGoal,
    StatusLimits,
    check_status,
    contains_unstuffed_header,
    guard_goal,
    ticks_within,
)

pytestmark = pytest.mark.realtime  # paced by the wall clock (select with -m realtime)

LOWER = np.full((6, 5), -1.0)
UPPER = np.full((6, 5), 1.0)
LIMITS = GoalLimits(LOWER, UPPER, max_step_rad=0.05)
STATUS = StatusLimits(65.0, 75.0, 12.8, 16.8)


def test_goal_inside_limits_and_small_step_passes_unchanged():
    prev = np.zeros((6, 5))
    q = prev + 0.01
    g = guard_goal(q, prev, LIMITS)
    np.testing.assert_array_equal(g.q_rad, q)
    assert not g.modified


def test_goal_clamped_to_limits_then_rate_limited():
    prev = np.full((6, 5), 0.98)
    q = np.full((6, 5), 3.0)
    q[0, 0] = 0.99
    g = guard_goal(q, prev, LIMITS)
    assert g.q_rad.max() <= 1.0
    assert g.clamped_to_limits.sum() == 29 and not g.clamped_to_limits[0, 0]
    big = guard_goal(np.full((6, 5), -1.0), np.zeros((6, 5)), LIMITS)
    np.testing.assert_allclose(big.q_rad, -0.05)
    assert big.rate_limited.all()


def test_random_requests_never_leave_the_envelope():
    rng = np.random.default_rng(0)
    prev = np.zeros((6, 5))
    for _ in range(300):
        q = rng.normal(0.0, 3.0, (6, 5))
        g = guard_goal(q, prev, LIMITS).q_rad
        assert np.all(g >= LOWER) and np.all(g <= UPPER)
        assert np.abs(g - prev).max() <= LIMITS.max_step_rad + 1e-12
        prev = g


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_goal_is_refused_not_repaired(bad):
    q = np.zeros((6, 5))
    q[2, 3] = bad
    with pytest.raises(NonFiniteGoal, match=r"\(2, 3\)"):
        guard_goal(q, np.zeros((6, 5)), LIMITS)


def test_wrong_shape_is_an_error():
    with pytest.raises(ValueError, match="shape"):
        guard_goal(np.zeros((5, 6)), np.zeros((6, 5)), LIMITS)


def test_tick_check_and_stuffing_check():
    assert ticks_within(np.array([10, 20]), 0, 4095)
    assert not ticks_within(np.array([10, 5000]), 0, 4095)
    assert contains_unstuffed_header(b"\x01\xff\xff\xfd\x00")
    assert not contains_unstuffed_header(b"\xff\x0f\x00\x00\xfd\x0f")


def test_comm_watch_tolerates_a_bounded_window():
    w = CommWatch(window_s=0.1)
    w.ok(1.0)
    assert w.failed(1.05)
    assert w.failed(1.09)
    assert not w.failed(1.11)
    w.ok(1.2)
    assert w.failed(1.25) and w.consecutive == 1 and w.failures == 4


def _status(**over):
    n = 3
    base = dict(hardware_error=np.zeros(n, int), temperature_c=np.full(n, 40.0), voltage_v=np.full(n, 14.8),
                torque_enabled=np.ones(n, bool), watchdog_expired=np.zeros(n, bool))
    base.update(over)
    return check_status(**base, limits=STATUS, names=["a", "b", "c"])


def test_status_all_good_gives_no_findings():
    assert _status() == []


def test_status_findings_name_servo_and_decode_error():
    err = np.array([0, int(HardwareError.OVERLOAD | HardwareError.ELECTRICAL_SHOCK), 0])
    (f,) = _status(hardware_error=err)
    assert f.severity == "stop" and f.where == "b"
    assert "overload" in f.message and "electrical shock" in f.message
    temp = _status(temperature_c=np.array([70.0, 40.0, 80.0]))
    assert [(f.where, f.severity) for f in temp] == [("a", "warning"), ("c", "stop")]
    volt = _status(voltage_v=np.array([14.8, 11.0, 17.5]))
    assert [f.where for f in volt] == ["b", "c"] and all(f.kind == "voltage" for f in volt)


def test_status_expired_watchdog_is_a_stop_with_torque_still_on():
    f = _status(torque_enabled=np.array([True, True, False]), watchdog_expired=np.array([False, True, False]))
    assert [(x.where, x.kind) for x in f] == [("b", "watchdog"), ("c", "torque")]
    assert "refuses goals" in f[0].message and "shutdown" in f[1].message
    assert check_status(np.zeros(1), [40.0], [14.8], [False], [False], STATUS, ["a"], expect_torque=False) == []
