"""A steppable simulation session: the one control loop of a scenario run (D-170).

:class:`Simulation` holds one run of a scenario -- the PyBullet world, the controller stack, the series
recorder and the termination monitor -- and advances it one control tick per :meth:`Simulation.step`::

    with Simulation(load_scenario("flat", ["duration_s=2"])) as sim:
        obs = sim.reset(seed=0)              # what the robot senses (core.interface.Observation)
        while not sim.done:
            step = sim.step()                # the scenario's controller stack computes the joint goals
        result = sim.result()                # series, status, metrics: what run_scenario returns

``step(q_goal_rad)`` sends 30 joint goals (rad, (6, 5) or (30,)) of the caller's own instead (a scripted or
learned controller). :func:`weaver_sandbox.studies.runner.run_scenario` is this loop run to its end, so a
session driven by the scenario's stack gives the run ``weaver run`` records, bit for bit.

A tick is the runner's: the operator sees the body's planar pose, the controller reads the robot's own
sensors and computes joint goals, they are sent, one control period passes, ground truth is recorded next
to what the robot sensed, the termination monitor judges the tick. A bad physical state ends the run with
status ``diverged``; any other exception (a plug-in's bug) propagates unchanged.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from weaver_sandbox.config.scenario import Scenario
from weaver_sandbox.core.controllers.protocol import Controller, telemetry_columns
from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.interface import Observation
from weaver_sandbox.core.robot import N_JOINTS, N_LEGS, WEAVER, WeaverParams
from weaver_sandbox.core.termination import COMPLETED, DIVERGED, Status, TerminationMonitor
from weaver_sandbox.studies.runner import (
    RunResult,
    SeriesRecorder,
    TerrainBounds,
    build_scenario_controller,
    build_simulation,
    course_heading_rad,
    operated_command,
    peak_rss_mib,
    planar_pose,
    random_streams,
    termination_rules,
)

if TYPE_CHECKING:
    from weaver_sandbox.core.operators import OperatedCommand
    from weaver_sandbox.sim.ground_truth import GroundTruth
    from weaver_sandbox.sim.world import SimRobot

#: Largest seed :meth:`Simulation.reset` accepts (the scenario key ``seed``'s bound).
MAX_SEED = 2**63 - 1

#: ``controller(scenario, dt_s, rng, params) -> controller``: builds the stack a session drives.
ControllerFactory = Callable[[Scenario, float, np.random.Generator, WeaverParams], object]


@dataclass(frozen=True)
class Step:
    """What one :meth:`Simulation.step` produced.

    ``observation``: the robot's sensors after the tick; ``status``: how the run ended at this tick
    (None while it runs on); ``message``: why it diverged (else empty); ``tick``: the index of this tick
    (0-based; the run's ``tick``-th row of the series); ``t_s``: simulated time after it (s);
    ``q_goal_rad``: the (6, 5) joint goals sent (rad, before the servos' limit clipping).
    """

    observation: Observation
    status: Status | None
    message: str
    tick: int
    t_s: float
    q_goal_rad: np.ndarray


@dataclass
class _Run:
    """The state of one run between :meth:`Simulation.reset` and its end."""

    scenario: Scenario
    robot: SimRobot
    controller: Any  # a Controller; plug-in stacks add set_command / telemetry
    rec: SeriesRecorder
    monitor: TerminationMonitor
    command: OperatedCommand
    bounds: TerrainBounds
    obs: Observation
    truth: GroundTruth
    n_ticks: int
    heading_rad: float
    segments: dict
    wall0_s: float
    tick: int = 0
    status: Status | None = None
    message: str = ""
    failed: str = ""  #: the exception a step raised (the run cannot go on)
    result: RunResult | None = None


class Simulation:
    """One scenario, stepped a control tick at a time; see the module docstring.

    ``controller``: the stack to drive instead of the scenario's -- an object with ``reset(obs)`` and
    ``step(obs) -> (6, 5) goals`` (reused, reset on every :meth:`reset`) or a factory
    ``(scenario, dt_s, rng, params) -> controller`` (called on every reset). ``on_tick(i, n)`` is called
    after every recorded tick (progress bars), ``frame_hook(robot, i)`` before it (a video recorder).
    """

    def __init__(self, scenario: Scenario, *, params: WeaverParams = WEAVER, gui: bool = False,
                 controller: Controller | ControllerFactory | None = None,
                 on_tick: Callable[[int, int], None] | None = None, frame_hook=None) -> None:
        self.base_scenario = scenario
        self.params = params
        self.gui = gui
        self._controller = controller
        self.on_tick, self.frame_hook = on_tick, frame_hook
        self._run: _Run | None = None

    # ------------------------------------------------------------------ lifetime
    def reset(self, seed: int | None = None) -> Observation:
        """(Re)build the world, stack, recorder and monitor from ``random_streams(seed)`` (None: the
        scenario's seed) and return the first observation. A previous run's world is closed first."""
        scenario = self._scenario_for(seed)
        self.close()
        wall0 = time.perf_counter()
        rngs = random_streams(scenario.seed)
        robot = build_simulation(scenario, rngs, gui=self.gui, params=self.params)
        try:
            self._run = self._start(scenario, robot, rngs, wall0)
        except BaseException:
            robot.close()
            raise
        return self._run.obs

    def _scenario_for(self, seed) -> Scenario:
        if seed is None:
            return self.base_scenario
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED:
            raise InputError(f"seed must be an integer in [0, {MAX_SEED}], got {seed!r}", key="seed")
        return self.base_scenario.model_copy(update={"seed": int(seed)})

    def _start(self, scenario: Scenario, robot, rngs, wall0: float) -> _Run:
        """The run's parts, built in the order the runner always built them (the random streams are
        independent, but the order is kept so nothing can depend on it)."""
        heading = course_heading_rad(scenario)
        controller = self._make_controller(scenario, robot.dt_s, rngs["controller"])
        n_ticks = max(1, int(math.ceil(scenario.duration_s / robot.dt_s - 1e-9)))
        rec = SeriesRecorder(n_ticks, telemetry=telemetry_columns(controller))
        cmd = scenario.command
        moving = abs(cmd.forward_mps) + abs(cmd.lateral_mps) > 1e-6
        start_xy = (scenario.start.x_m, scenario.start.y_m)
        monitor = TerminationMonitor(termination_rules(scenario), robot.dt_s, start_xy, heading, moving)
        segments = dict(getattr(robot.terrain, "segments_x_m", {}) or {})
        truth = robot.ground_truth()
        command = operated_command(scenario, truth)
        if hasattr(controller, "set_command"):
            controller.set_command(command)
        bounds = TerrainBounds(robot.terrain)
        obs = robot.read()
        controller.reset(obs)
        return _Run(scenario, robot, controller, rec, monitor, command, bounds, obs, truth, n_ticks, heading,
                    segments, wall0)

    def _make_controller(self, scenario: Scenario, dt_s: float, rng: np.random.Generator):
        c = self._controller
        if c is None:
            return build_scenario_controller(scenario, dt_s, rng, self.params)
        if callable(getattr(c, "step", None)) and not isinstance(c, type):
            return c
        factory = cast(ControllerFactory, c)  # not a controller object: the factory the docstring names
        return factory(scenario, dt_s, rng, self.params)

    def close(self) -> None:
        """Disconnect the physics client (idempotent). The recorded run stays readable: :meth:`result`."""
        run = self._run
        if run is not None and run.robot is not None:
            run.robot.close()

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ stepping
    def step(self, q_goal_rad: np.ndarray | None = None) -> Step:
        """Advance exactly one control tick. ``q_goal_rad`` None: the controller computes the joint goals
        from :attr:`observation`; else these (6, 5) (or (30,)) joint goals in rad are sent (InputError on
        another shape or a non-finite value) and the controller is not stepped."""
        run = self._stepping()
        goal = None if q_goal_rad is None else _joint_goals(q_goal_rad)
        try:
            q_goal = self._tick(run, goal)
        except BaseException as exc:
            run.failed = f"{type(exc).__name__}: {exc}"
            raise
        if q_goal is None:  # diverged before the tick was recorded: tick ``run.tick`` never happened
            return Step(run.obs, run.status, run.message, run.tick, float(run.truth.t_s),
                        np.full((N_LEGS, N_JOINTS), np.nan))
        return Step(run.obs, run.status, run.message, run.tick - 1, float(run.truth.t_s), q_goal)

    def _tick(self, run: _Run, goal: np.ndarray | None) -> np.ndarray | None:
        """The runner's tick; the goals sent, or None when the run diverged before recording the tick."""
        i, robot = run.tick, run.robot
        # Numerical divergence only: a non-finite joint goal (below) or body state (the monitor), or numpy's
        # own numerical failures -- a singular matrix in a solve (LinAlgError), an overflow where np.errstate
        # raises (FloatingPointError). Any other exception (a ValueError or KeyError from a plug-in) is a
        # bug and leaves the run as one: a traceback, not status diverged.
        try:
            run.command.observe(planar_pose(run.truth))
            q_goal = run.controller.step(run.obs) if goal is None else goal
            if not np.all(np.isfinite(q_goal)):
                return self._end(run, DIVERGED, f"the controller's joint goal is not finite at tick {i}")
            robot.write_goal_positions(q_goal)
            robot.step()
            run.obs = robot.read()
            run.truth = truth = robot.ground_truth()
        except (FloatingPointError, np.linalg.LinAlgError) as exc:
            return self._end(run, DIVERGED, f"{type(exc).__name__}: {exc}")
        on, beside = run.bounds.flags(truth.body_pos_m)
        run.rec.record(run.obs, truth, q_goal, self.params, operator_cmd=run.command.last, on_terrain=on)
        if goal is None and hasattr(run.controller, "telemetry"):
            run.rec.record_telemetry(run.controller.telemetry())
        run.tick = i + 1
        if self.frame_hook is not None:
            self.frame_hook(robot, i)
        if self.on_tick is not None:
            self.on_tick(i + 1, run.n_ticks)
        ended = run.monitor.update(truth.body_pos_m, truth.body_rpy_rad, truth.body_vel_mps, truth.body_contact,
                                   beside)
        if ended is not None:
            self._end(run, ended, "")
        elif run.tick >= run.n_ticks:
            self._end(run, COMPLETED, "")
        return q_goal

    @staticmethod
    def _end(run: _Run, status: Status, message: str) -> None:
        run.status, run.message = Status(status), message

    def _started(self) -> _Run:
        if self._run is None:
            raise RuntimeError("the simulation has not been reset: call reset() first")
        return self._run

    def _stepping(self) -> _Run:
        run = self._started()
        if run.status is not None:
            raise RuntimeError(f"the run has ended ({run.status} at tick {run.tick} of {run.n_ticks}): "
                               "call reset() to start another")
        if run.failed:
            raise RuntimeError(f"a step raised ({run.failed}): call reset() to start another run")
        if run.robot.closed:
            raise RuntimeError("the simulation is closed: call reset() to start another run")
        return run

    # ------------------------------------------------------------------ reading
    def result(self) -> RunResult:
        """The ended run: series, status, metrics (what :func:`~weaver_sandbox.studies.runner.run_scenario`
        returns); computed once. RuntimeError while the run is still going."""
        run = self._started()
        if run.status is None:
            raise RuntimeError(f"the run has not ended (tick {run.tick} of {run.n_ticks}): step until done")
        if run.result is None:
            series = run.rec.arrays()
            metrics = run_metrics(series, run.status, self.params, run.heading_rad)
            run.result = RunResult(run.scenario, run.status, series, metrics, run.segments,
                                   time.perf_counter() - run.wall0_s, run.message, peak_rss_mib())
        return run.result

    @property
    def scenario(self) -> Scenario:
        """The scenario of the present run (the given one with the seed :meth:`reset` was called with)."""
        return self._started().scenario

    @property
    def observation(self) -> Observation:
        """What the robot senses now (the backend's ``read()``; shared with the controller: do not modify)."""
        return self._started().obs

    @property
    def truth(self):
        """Ground truth now (:class:`weaver_sandbox.sim.world.GroundTruth`; the robot does not sense it)."""
        return self._started().truth

    @property
    def done(self) -> bool:
        """The run has ended (a status is set)."""
        return self._started().status is not None

    @property
    def status(self) -> Status | None:
        """How the run ended, None while it runs."""
        return self._started().status

    @property
    def tick(self) -> int:
        """Control ticks recorded so far (0 after :meth:`reset`)."""
        return self._started().tick

    @property
    def n_ticks(self) -> int:
        """Ticks of the whole run: ``ceil(duration_s / dt_s)``."""
        return self._started().n_ticks

    @property
    def dt_s(self) -> float:
        """The control period (s)."""
        return float(self._started().robot.dt_s)

    @property
    def controller(self):
        """The controller stack driven when :meth:`step` gets no goals."""
        return self._started().controller

    @property
    def robot(self):
        """The simulated robot (:class:`weaver_sandbox.sim.world.SimRobot`)."""
        return self._started().robot

    @property
    def recorder(self) -> SeriesRecorder:
        """The run's series recorder (one row per recorded tick)."""
        return self._started().rec

    @property
    def monitor(self) -> TerminationMonitor:
        """The run's termination monitor (judges every recorded tick)."""
        return self._started().monitor


def _joint_goals(q_goal_rad) -> np.ndarray:
    """A caller's joint goals as a finite (6, 5) float array (rad); InputError otherwise."""
    try:
        q = np.array(q_goal_rad, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"joint goals must be numbers (rad): {exc}", key="q_goal_rad") from None
    if q.shape == (N_LEGS * N_JOINTS,):
        q = q.reshape(N_LEGS, N_JOINTS)
    if q.shape != (N_LEGS, N_JOINTS):
        raise InputError(f"joint goals must have shape ({N_LEGS}, {N_JOINTS}) or ({N_LEGS * N_JOINTS},), "
                         f"got {q.shape}", key="q_goal_rad")
    if not np.all(np.isfinite(q)):
        raise InputError(f"joint goals must be finite, got {int(np.sum(~np.isfinite(q)))} non-finite",
                         key="q_goal_rad")
    return q


def run_metrics(series, status, params: WeaverParams, heading_rad: float) -> dict:
    """Status plus :func:`weaver_sandbox.core.metrics.summarize` (needs at least two ticks)."""
    from weaver_sandbox.core.metrics import summarize

    metrics = {"status": str(status)}  # plain JSON-ready data: the status's value
    if len(series["t_s"]) >= 2:
        metrics.update(summarize(series, params, heading_rad=heading_rad))
    return metrics
