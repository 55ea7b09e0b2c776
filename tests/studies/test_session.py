"""The steppable simulation session (issue 28 item 1, D-170): ``Simulation`` is the one control loop.

Stepped by the scenario's stack it records what ``run_scenario`` records, array for array; a seed gives
the same run twice and another seed another run; the caller's own joint goals drive the robot; bad goals
are bad input; a plug-in's bug surfaces unchanged; the physics client is closed on every way out.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pybullet
import pytest

from weaver_sandbox.config.scenario import load_scenario
from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.kinematics import nominal_stance_q
from weaver_sandbox.core.termination import COMPLETED, DIVERGED
from weaver_sandbox.studies.runner import build_scenario_controller, run_scenario
from weaver_sandbox.studies.session import Simulation

from support.paths import REPO_ROOT

pytestmark = pytest.mark.sim
ROOT = REPO_ROOT


def _scenario(seconds: float = 1.0, *overrides: str):
    return load_scenario("flat", [f"duration_s={seconds}", *overrides])


def _run_to_end(sim: Simulation, goals=None) -> list:
    steps = []
    while not sim.done:
        steps.append(sim.step(goals))
    return steps


def test_a_session_stepped_to_its_end_records_exactly_what_run_scenario_does():
    sc = _scenario(1.5, "controller.leg=impedance", "controller.inclination=true")
    ref = run_scenario(sc)
    with Simulation(sc) as sim:
        obs = sim.reset()
        assert sim.tick == 0 and not sim.done and sim.n_ticks == 57 and obs.q_rad.shape == (6, 5)
        steps = _run_to_end(sim)
    res = sim.result()  # readable after close
    assert [s.tick for s in steps] == list(range(57)) and steps[-1].status == COMPLETED == res.status
    assert all(s.status is None for s in steps[:-1]) and steps[-1].t_s == pytest.approx(57 * sim.dt_s)
    assert sorted(res.series) == sorted(ref.series)
    for key, arr in ref.series.items():
        assert np.array_equal(res.series[key], arr, equal_nan=True), key
    assert res.metrics == ref.metrics and res.segments == ref.segments
    assert np.array_equal(res.series["q_goal_rad"][10], steps[10].q_goal_rad)
    assert np.array_equal(res.series["q_rad"][-1], steps[-1].observation.q_rad)
    assert sim.result() is res  # computed once
    cols = res.columns()
    assert np.array_equal(cols["q_rad_l3_tarsus"], res.series["q_rad"][:, 2, 4]) and cols["t_s"].ndim == 1


def _observations(sim: Simulation, seed, ticks: int = 5) -> list[np.ndarray]:
    obs = [sim.reset(seed)]
    obs += [sim.step().observation for _ in range(ticks)]
    return [np.concatenate([o.q_rad.ravel(), o.current_a.ravel(), [o.imu_roll_rad, o.imu_pitch_rad, o.t_s]])
            for o in obs]


def test_reset_with_a_seed_repeats_the_run_and_another_seed_gives_another():
    with Simulation(_scenario()) as sim:
        first = _observations(sim, 7)
        old = sim.robot
        again = _observations(sim, 7)
        assert old.closed and sim.robot is not old  # the old world was closed, a new one built
        assert sim.scenario.seed == 7 and sim.base_scenario.seed == 0
        other = _observations(sim, 8)
        default = _observations(sim, None)
        assert sim.scenario.seed == 0
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert not any(np.array_equal(a, b) for a, b in zip(first[1:], other[1:], strict=True))
    assert not np.array_equal(first[-1], default[-1])


@pytest.mark.parametrize("seed", [-1, 2**63, 1.5, "3", True])
def test_a_bad_seed_is_bad_input(seed):
    with Simulation(_scenario()) as sim, pytest.raises(InputError, match="seed"):
        sim.reset(seed)


def test_the_callers_own_joint_goals_hold_the_robot_standing():
    q = nominal_stance_q()
    with Simulation(_scenario(1.5)) as sim:
        sim.reset()
        z0 = float(sim.truth.body_pos_m[2])
        steps = _run_to_end(sim, q.ravel())  # (30,) is accepted as well as (6, 5)
    res = sim.result()
    assert res.status == COMPLETED and len(steps) == sim.n_ticks
    assert np.array_equal(res.series["q_goal_rad"], np.broadcast_to(q, res.series["q_goal_rad"].shape))
    z, rpy = res.series["body_pos_m"][:, 2], res.series["body_rpy_rad"]
    assert z.min() > 0.8 * z0 and np.abs(rpy[:, :2]).max() < np.radians(5.0)  # stands, level
    assert res.series["contact"][-1].all()
    assert np.abs(res.series["q_rad"][-1] - q).max() < np.radians(3.0)  # the servos hold the goals


@pytest.mark.parametrize("goals, words", [(np.zeros((6, 4)), "shape"), (np.zeros(29), "shape"),
                                          (np.full((6, 5), np.nan), "finite"), ([[0.0, "x"]], "numbers")])
def test_bad_joint_goals_are_bad_input_and_leave_the_run_going(goals, words):
    with Simulation(_scenario()) as sim:
        sim.reset()
        with pytest.raises(InputError, match=words):
            sim.step(goals)
        assert sim.tick == 0
        assert sim.step().tick == 0  # the run goes on


def test_stepping_before_reset_after_the_end_or_after_close_is_a_clear_error():
    sim = Simulation(_scenario(0.1))
    with pytest.raises(RuntimeError, match="reset"):
        sim.step()
    with pytest.raises(RuntimeError, match="reset"):
        sim.observation  # noqa: B018
    with sim:
        sim.reset()
        with pytest.raises(RuntimeError, match="not ended"):
            sim.result()
        _run_to_end(sim)
        with pytest.raises(RuntimeError, match="ended"):
            sim.step()
        sim.reset()
    with pytest.raises(RuntimeError, match="closed"):
        sim.step()
    sim.close()  # twice is fine


def test_the_context_manager_closes_the_physics_client_when_the_body_raises():
    with pytest.raises(KeyError, match="the body's own error"), Simulation(_scenario()) as sim:
        sim.reset()
        client = sim.robot.client._client
        sim.step()
        raise KeyError("the body's own error")
    assert sim.robot.closed and not pybullet.isConnected(physicsClientId=client)


class _Failing:
    """A controller: ``stack``, raising ``error`` at its ``at``-th step."""

    def __init__(self, stack, error: BaseException, at: int = 3) -> None:
        self.stack, self.error, self.at, self.steps = stack, error, at, 0

    def set_command(self, command) -> None:
        self.stack.set_command(command)

    def reset(self, obs) -> None:
        self.stack.reset(obs)

    def step(self, obs):
        self.steps += 1
        if self.steps == self.at:
            raise self.error
        return self.stack.step(obs)


def _failing(error: BaseException, at: int = 3):
    """A controller factory: the scenario's stack in a :class:`_Failing`."""
    return lambda scenario, dt_s, rng, params: _Failing(build_scenario_controller(scenario, dt_s, rng, params),
                                                        error, at)


@pytest.mark.parametrize("error", [ValueError("injected bug"), KeyError("injected bug")])
def test_a_plugin_bug_surfaces_as_itself_and_stops_the_run(error):
    with Simulation(_scenario(), controller=_failing(error)) as sim:
        sim.reset()
        with pytest.raises(type(error), match="injected bug"):
            _run_to_end(sim)
        assert sim.tick == 2 and not sim.done
        with pytest.raises(RuntimeError, match="injected bug"):
            sim.step()


def test_numerical_failure_in_the_controller_ends_the_run_as_diverged():
    with Simulation(_scenario(), controller=_failing(FloatingPointError("overflow"))) as sim:
        sim.reset()
        steps = _run_to_end(sim)
    assert steps[-1].status == DIVERGED and "FloatingPointError: overflow" in steps[-1].message
    assert steps[-1].tick == 2 and np.isnan(steps[-1].q_goal_rad).all()  # tick 2 never happened
    res = sim.result()
    assert res.status == DIVERGED and len(res.series["t_s"]) == 2


def test_a_controller_instance_is_reused_and_reset_on_every_reset():
    sc = _scenario(0.3)
    own = _Failing(build_scenario_controller(sc, sc.sim.control_dt_s, np.random.default_rng(0)), ValueError(), 0)
    with Simulation(sc, controller=own) as sim:
        sim.reset()
        assert sim.controller is own
        _run_to_end(sim)
        sim.reset()
        _run_to_end(sim)
    assert own.steps == 2 * sim.n_ticks and sim.result().status == COMPLETED


def test_the_package_exports_the_api_lazily_and_help_shows_a_quick_start():
    code = ("import sys, weaver_sandbox as ws, weaver_sandbox.core, weaver_sandbox.core.kinematics\n"
            "assert 'pybullet' not in sys.modules and 'pydantic' not in sys.modules\n"
            "assert {'Simulation', 'run_scenario', 'load_scenario', 'RunResult'} <= set(dir(ws))\n"
            "from weaver_sandbox.studies.session import Simulation\n"
            "assert ws.Simulation is Simulation and 'Quick start' in ws.__doc__\n"
            "try:\n    ws.no_such_name\nexcept AttributeError:\n    pass\nelse:\n    raise SystemExit(1)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}, timeout=120)
    assert done.returncode == 0, done.stderr
