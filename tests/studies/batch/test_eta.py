"""Progress weighted by simulated seconds and the remaining time of a batch (studies/batch/eta.py), on a
fake clock: a batch is replayed as an event simulation of ``workers`` workers taking the runs in the
order run_many submits them, with the wall time each run took in a recorded reproduction."""

from __future__ import annotations

import heapq
import json
from types import SimpleNamespace

import pytest

from weaver_sandbox.studies.batch.eta import Eta, expected_work_s, format_duration, longest_first

from support.paths import REPO_ROOT

#: Two recorded quick reproductions on this 2-core machine while other work loaded it (292 s and 531 s).
PROFILES = [REPO_ROOT / "docs" / "performance" / f"reproduce_quick_runs{n}.json" for n in ("", "_2")]


def replay(work_s, wall_s, workers, order):
    """(finish time, index) of every run when ``workers`` workers take the runs in ``order`` (fake clock from 0)."""
    free = [(0.0, w) for w in range(workers)]
    finishes = []
    for i in order:
        t, w = heapq.heappop(free)
        heapq.heappush(free, (t + wall_s[i], w))
        finishes.append((t + wall_s[i], i))
    return sorted(finishes)


def estimates(work_s, wall_s, workers):
    """(runs finished, estimated remaining s, true remaining s) after each finish, longest first."""
    finishes = replay(work_s, wall_s, workers, longest_first(work_s))
    end = finishes[-1][0]
    eta = Eta(work_s, workers, 0.0)
    out = []
    for t, i in finishes:
        eta.finish(work_s[i], wall_s[i])
        out.append((eta.runs_done, eta.remaining_s(t), end - t))
    return out


def test_longest_first_and_weights():
    assert longest_first([4.0, 60.0, 4.0, 12.0]) == [1, 3, 0, 2]
    assert expected_work_s(SimpleNamespace(resolved=SimpleNamespace(duration_s=12.5))) == 12.5
    assert expected_work_s(SimpleNamespace(resolved=None, scenario="flat", overrides=("duration_s=7",))) == 7.0
    assert expected_work_s(SimpleNamespace(resolved=None, scenario="no_such_scenario", overrides=())) == 1.0


def test_fraction_counts_simulated_seconds_not_runs():
    eta = Eta([90.0, 10.0], 2, 0.0)
    assert eta.remaining_s(5.0) is None  # nothing finished: unknown, not a guess
    eta.finish(90.0, 45.0)
    assert eta.fraction == pytest.approx(0.9) and eta.runs_done == 1
    eta.finish(10.0, 5.0)
    assert eta.remaining_s(50.0) == 0.0


def test_exact_when_every_run_costs_the_same_per_simulated_second():
    work = [60.0, 60.0, 30.0, 20.0, 10.0, 10.0, 4.0, 4.0]
    wall = [0.5 * w for w in work]
    for done, est, true in estimates(work, wall, 2)[:-1]:
        assert est == pytest.approx(true, abs=0.5 * 4.0), done  # at most one short run's time off


@pytest.mark.parametrize("profile", PROFILES, ids=lambda p: p.name)
def test_eta_of_recorded_quick_reproductions_at_a_quarter_of_their_runs(profile):
    """Replayed on 2 workers, longest first: at the first finish with >= 25 % of the runs done the
    estimate was +20 % and +48 % off the true remaining time for the two recorded batches (docs/log.md).
    Not 30 %: whether the remaining testbed runs get stuck early (20 s) or walk to the end (120 s) is
    not known in advance. Asserted: within 60 %, and after 80 % of the runs within 15 s."""
    runs = json.loads(profile.read_text())["runs"]
    work = [r["sim_s"] for r in runs]
    wall = [r["wall_s"] for r in runs]
    rows = estimates(work, wall, 2)
    _, est, true = next(row for row in rows if row[0] >= len(runs) / 4)
    assert abs(est - true) <= 0.6 * true, (est, true)
    assert all(abs(e - t) <= 15.0 for n, e, t in rows if n >= 0.8 * len(runs)), rows


@pytest.mark.parametrize(("seconds", "text"), [(None, "?"), (44.6, "45 s"), (200, "3 min 20 s"), (3900, "1 h 05 min")])
def test_format_duration(seconds, text):
    assert format_duration(seconds) == text
