"""Short simulations: the operator and the spread keep a run bit-identical per seed, differ between
seeds, and a robot steered off the testbed's side ends as left_terrain with no tick counted on a segment."""

import numpy as np
import pytest

from weaver_sandbox.config.scenario import load_scenario
from weaver_sandbox.studies.runner import run_scenario

pytestmark = pytest.mark.slow


def test_same_seed_bit_identical_other_seed_differs():
    sc = load_scenario("testbed", ["duration_s=2.0"])
    a, b = run_scenario(sc), run_scenario(sc)
    assert set(a.series) == set(b.series) and {"operator_cmd", "on_terrain"} <= set(a.series)
    for k in a.series:
        assert np.array_equal(a.series[k], b.series[k]), k
    c = run_scenario(load_scenario("testbed", ["duration_s=2.0", "seed=1"]))
    assert not np.array_equal(a.series["body_pos_m"], c.series["body_pos_m"])
    assert a.series["operator_cmd"].shape == (len(a.series["t_s"]), 3)


def test_walking_off_the_side_ends_as_left_terrain():
    # start on the testbed's side edge, commanded sideways off it, no operator
    sc = load_scenario("testbed", ["duration_s=15.0", "start.x_m=0.9", "start.y_m=0.55", "command.forward_mps=0.0",
                                   "command.lateral_mps=0.1", "operator.name=none"])
    r = run_scenario(sc)
    assert r.status == "left_terrain", (r.status, r.series["body_pos_m"][-1])
    assert r.series["body_pos_m"][-1, 1] > 0.675
    assert not r.series["on_terrain"][-1]
