"""The runs of the reproduction: controller sets, repetition counts and angles, and the plan of runs.

Experiments (tags of the specs):

* ``flat``: table IV, scenario ``flat``, position vs impedance + inclination.
* ``walk:<deg>``: table V and the walking limit, scenario ``incline_walk`` (a plane incline with the
  robot starting on it) at each angle; table V uses 10, 20 and 30 deg.
* ``static:<deg>``: the static limit, scenario ``incline_static``.
* ``edge:<deg>``: the ``slope_<deg>`` scenarios, which start on the flat floor 0.6 m before the incline
  (the concave edge at its foot is part of the test there).
* ``testbed``: the multi-terrain testbed, impedance + inclination runs from the start, and -- as in the
  paper -- two position-control runs: one from the start, one "repositioned" into segment B.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from weaver_sandbox.core import paper
from weaver_sandbox.studies import batch as bx
from weaver_sandbox.studies import experiments as ex

POSITION = ex.ControllerSet("position", False)
IMPEDANCE = ex.ControllerSet("impedance", True)
SETS = (POSITION, IMPEDANCE)
assert {POSITION.label, IMPEDANCE.label} == set(paper.TABLE_IV), "controller labels must match core.paper's"

TABLE_V_ANGLES = (10.0, 20.0, 30.0)
#: The position run "repositioned" into segment B starts with its rear feet this far inside B (m).
REPOSITION_MARGIN_M = 0.02


@dataclass(frozen=True)
class ReproduceConfig:
    """Repetitions and angles. :meth:`quick` has fewer runs (21), :meth:`full` the paper's counts (71)."""

    full: bool = False
    runs_flat: int = 1
    runs_incline: int = 1
    runs_testbed: int = 3
    walk_angles: tuple[float, ...] = (10.0, 20.0, 30.0)
    static_angles: tuple[float, ...] = (30.0, 45.0, 50.0)
    edge_angles: tuple[float, ...] = (30.0,)
    root_seed: int = 0
    #: Cap on every run's simulated time (s), for smoke tests only: capped runs are not the experiments.
    max_duration_s: float | None = None
    #: The engine profile every run uses (``sim.profile``, :data:`weaver_sandbox.sim.engine.PROFILES`).
    profile: str = "reference"

    @classmethod
    def quick(cls, runs: int | None = None, root_seed: int = 0) -> ReproduceConfig:
        n = runs
        return cls(False, n or 1, n or 1, max(2, n or 3), root_seed=root_seed)

    @classmethod
    def full_counts(cls, runs: int | None = None, root_seed: int = 0) -> ReproduceConfig:
        n = runs
        return cls(True, n or 3, n or 3, n or paper.TESTBED["impedance_runs"],
                   (10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0), (20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0, 55.0),
                   (10.0, 20.0, 30.0), root_seed)

    def as_dict(self) -> dict:
        return {"full": self.full, "runs_flat": self.runs_flat, "runs_incline": self.runs_incline,
                "runs_testbed_impedance": self.runs_testbed, "runs_testbed_position": 2,
                "walk_angles_deg": list(self.walk_angles), "static_angles_deg": list(self.static_angles),
                "edge_angles_deg": list(self.edge_angles), "root_seed": self.root_seed,
                "max_duration_s": self.max_duration_s, "profile": self.profile}


def testbed_segments(scenario: str = "testbed") -> dict[str, tuple[float, float]]:
    """Segments A-D (world x0 ranges, m) of the testbed scenario's terrain (layout only, no PyBullet)."""
    from weaver_sandbox.config.scenario import load_scenario
    from weaver_sandbox.sim.terrain import make_terrain

    sc = load_scenario(scenario)
    terrain = make_terrain(sc.terrain, np.random.default_rng(0), start=sc.start)
    return dict(terrain.segments_x_m)


def reposition_overrides(segments: Mapping[str, Sequence[float]], goal_x_m: float) -> list[str]:
    """Start pose with the rear feet just inside the second segment (B), goal at the same world x."""
    from weaver_sandbox.core.kinematics import feet_in_body, nominal_stance_q

    rear = float(-feet_in_body(nominal_stance_q())[:, 0].min())
    b0 = float(list(segments.values())[1][0])
    x = round(b0 + rear + REPOSITION_MARGIN_M, 3)
    return [f"start.x_m={x:g}", f"goal.distance_m={round(goal_x_m - x, 3):g}"]


class _Plan:
    """The growing list of run specs; :meth:`add` derives one spec's overrides from the config."""

    def __init__(self, cfg: ReproduceConfig):
        self.cfg = cfg
        self.specs: list[bx.RunSpec] = []

    def add(self, scenario, cs, k, seed, tag, folder, extra=()) -> None:
        ov = tuple(bx.run_overrides(cs.leg, cs.inclination, seed, self.cfg.max_duration_s,
                                    [*extra, f"sim.profile={self.cfg.profile}"]))
        self.specs.append(bx.RunSpec(scenario, ov, cs.label, k, seed, tag, folder))


def _plan_inclines(plan: _Plan, cs: ex.ControllerSet) -> None:
    cfg, root = plan.cfg, plan.cfg.root_seed
    for a in sorted(set(cfg.walk_angles) | set(TABLE_V_ANGLES)):
        n = cfg.runs_incline if a in TABLE_V_ANGLES else 1
        for k, seed in enumerate(bx.derive_seeds(root, n)):
            plan.add(ex.WALK_SCENARIO, cs, k, seed, f"walk:{a:g}", f"runs/walk/{cs.slug}/{a:g}deg_run{k + 1}",
                     [f"terrain.angle_deg={a:g}"])
    seed = bx.derive_seeds(root, 1)[0]
    for a in cfg.static_angles:
        plan.add(ex.STATIC_SCENARIO, cs, 0, seed, f"static:{a:g}", f"runs/static/{cs.slug}/{a:g}deg",
                 [f"terrain.angle_deg={a:g}"])
    for a in cfg.edge_angles:
        plan.add(f"slope_{a:g}", cs, 0, seed, f"edge:{a:g}", f"runs/edge/{cs.slug}/{a:g}deg")


def _plan_testbed(plan: _Plan) -> None:
    from weaver_sandbox.config.scenario import load_scenario

    segments = testbed_segments()
    goal_x = load_scenario("testbed").goal.distance_m
    if goal_x is None:  # the repositioned run ends at the same world x as the others
        raise ValueError("the testbed scenario must set goal.distance_m")
    seeds = bx.derive_seeds(plan.cfg.root_seed, plan.cfg.runs_testbed)
    for k, seed in enumerate(seeds):
        plan.add("testbed", IMPEDANCE, k, seed, "testbed", f"runs/testbed/{IMPEDANCE.slug}/run{k + 1}")
    plan.add("testbed", POSITION, 0, seeds[0], "testbed", f"runs/testbed/{POSITION.slug}/run1_from_start")
    plan.add("testbed", POSITION, 1, seeds[0], "testbed:repositioned", f"runs/testbed/{POSITION.slug}/run2_from_B",
             reposition_overrides(segments, goal_x))


def plan_reproduction(cfg: ReproduceConfig) -> list[bx.RunSpec]:
    """Every run of the reproduction, each once (a walking run at a table V angle serves both)."""
    plan = _Plan(cfg)
    for cs in SETS:
        for k, seed in enumerate(bx.derive_seeds(cfg.root_seed, cfg.runs_flat)):
            plan.add("flat", cs, k, seed, "flat", f"runs/flat/{cs.slug}/run{k + 1}")
    for cs in SETS:
        _plan_inclines(plan, cs)
    _plan_testbed(plan)
    return plan.specs
