"""The parts pass of ``weaver bench``: the runner's loop with a CPU timer around each public call of a tick.

:func:`parts_pass` steps :func:`weaver_sandbox.studies.runner.run_scenario`'s loop (the session) by hand, a bare world
(:class:`BareWorld`: servo model + TORQUE_CONTROL + stepSimulation + the feet's friction update, replaying
the full run's goals) stepped after each tick; :func:`parts_ms` reduces several passes to ms per tick of
each of :data:`PARTS` (per tick the fastest pass, then the mean over ticks).
"""

from __future__ import annotations

import functools
import time
from collections import defaultdict

import numpy as np
import pybullet

from weaver_sandbox.config.scenario import Scenario
from weaver_sandbox.core.robot import WeaverParams
from weaver_sandbox.studies.runner import build_simulation, random_streams

#: Cost clock: CPU time of this thread (PyBullet DIRECT steps in the calling thread), so time the
#: process spends preempted by other processes on a shared machine is not counted.
cpu_clock = time.thread_time

#: Parts of a control tick, in the order printed (``parts_ms_per_tick`` of ``weaver bench``).
PARTS = ("sim_step", "sim_bookkeeping", "read", "controller", "gait", "fk", "posture", "leg", "ik",
         "controller_other", "write_goal", "ground_truth", "record", "termination", "metrics", "other")

PART_HELP = {
    "sim_step": "robot.step: physics + servo model + power/IMU/observation bookkeeping",
    "sim_bookkeeping": "  of which not bare stepping: power/IMU/observation, physics slowed by the stack's cache use",
    "read": "robot.read (observation copy)",
    "controller": "controller.step, total",
    "gait": "  gait engine step",
    "fk": "  forward kinematics of the measured feet",
    "posture": "  posture plug-in step",
    "leg": "  leg plug-in step, excluding its IK",
    "ik": "  IK with fallback",
    "controller_other": "  command, frame transforms, checks",
    "write_goal": "robot.write_goal_positions",
    "ground_truth": "robot.ground_truth",
    "record": "SeriesRecorder.record (incl. FK of the feet)",
    "termination": "TerminationMonitor.update",
    "metrics": "the run's result at the end (series read back, metrics.summarize), per tick",
    "other": "loop rest (operator, terrain bounds, telemetry columns, progress callback, ...)",
}


class _Timers:
    """CPU time per name, accumulated; :meth:`wrap` times a bound method in place, :meth:`lap`
    closes a control tick (per-tick values kept so repeats can be compared tick by tick)."""

    def __init__(self) -> None:
        self.total_s: dict[str, float] = defaultdict(float)
        self.ticks: dict[str, list[float]] = defaultdict(list)

    def wrap(self, obj, attr: str, name: str) -> None:
        method = getattr(obj, attr)
        clock, totals = cpu_clock, self.total_s

        @functools.wraps(method)
        def timed(*args, **kwargs):
            t0 = clock()
            try:
                return method(*args, **kwargs)
            finally:
                totals[name] += clock() - t0

        setattr(obj, attr, timed)

    def lap(self, names) -> None:
        for name in names:
            self.ticks[name].append(self.total_s.pop(name, 0.0))


class BareWorld:
    """A second world of the same scenario, stepped with the servo model and PyBullet only."""

    def __init__(self, scenario: Scenario, goals: np.ndarray, params: WeaverParams):
        self.robot = build_simulation(scenario, random_streams(scenario.seed), params=params)
        lower, upper = np.asarray(params.joint_lower_rad), np.asarray(params.joint_upper_rad)
        self.goals = np.clip(goals, lower, upper).reshape(len(goals), -1)  # as write_goal_positions clips
        self.q, self.qd = np.zeros(self.goals.shape[1]), np.zeros(self.goals.shape[1])

    def tick(self, i: int) -> None:
        """One control period with goal ``i``: servo model + TORQUE_CONTROL + stepSimulation + the feet's
        stick-slip friction (part of the physics), nothing else."""
        r = self.robot
        c, body, joints, q, qd = r.client, r.robot_id, r.joint_indices, self.q, self.qd
        get_states, set_motors, step = c.getJointStates, c.setJointMotorControlArray, c.stepSimulation
        servos, dt, torque_mode, feet = r.servos, r.physics_dt_s, pybullet.TORQUE_CONTROL, r.feet_contact.update
        servos.set_goal(self.goals[i])
        for _ in range(r.substeps):
            for k, s in enumerate(get_states(body, joints)):
                q[k] = s[0]
                qd[k] = s[1]
            set_motors(body, joints, torque_mode, forces=servos.torque(q, qd, dt))
            step()
            feet()

    def last_torque_nm(self) -> np.ndarray:
        return self.robot.servos.last_torque_nm.copy()

    def close(self) -> None:
        self.robot.close()


_TIMED = ("read", "sim_step", "write_goal", "ground_truth", "controller", "gait", "fk", "posture", "leg_total",
          "ik", "record", "termination", "loop", "bare")


def _wrap_parts(timers: _Timers, robot, controller) -> None:
    """Timers around the public calls of one control tick (those the objects have)."""
    leg = getattr(controller, "leg", None)
    targets = ((robot, "read", "read"), (robot, "step", "sim_step"), (robot, "write_goal_positions", "write_goal"),
               (robot, "ground_truth", "ground_truth"), (controller, "step", "controller"),
               (getattr(controller, "gait", None), "step", "gait"), (controller, "feet_body", "fk"),
               (getattr(controller, "posture", None), "step", "posture"), (leg, "step", "leg_total"),
               (getattr(leg, "ik", None), "solve", "ik"))
    for obj, attr, name in targets:
        if obj is not None and callable(getattr(obj, attr, None)):
            timers.wrap(obj, attr, name)


def _timed_ticks(timers: _Timers, sim, bare: BareWorld) -> None:
    """The session stepped to its end (see :func:`weaver_sandbox.studies.runner.run_scenario`), a bare tick
    after each; one :meth:`_Timers.lap` per tick."""
    clock = cpu_clock
    while not sim.done:
        i = sim.tick
        timers.total_s.clear()
        t0 = clock()
        sim.step()
        t1 = clock()
        bare.tick(i)
        timers.total_s["bare"] = clock() - t1
        timers.total_s["loop"] = t1 - t0
        timers.lap(_TIMED)


def parts_pass(scenario: Scenario, goals: np.ndarray, params: WeaverParams) -> dict:
    """The runner's loop (the session, :class:`weaver_sandbox.studies.session.Simulation`, stepped to its end)
    with timers around each call; a bare world replaying ``goals`` (the same scenario's run) is stepped after
    each tick (timed as "bare", paired with "sim_step")."""
    from weaver_sandbox.studies.session import Simulation

    timers = _Timers()
    clock = cpu_clock
    bare = BareWorld(scenario, goals, params)
    try:
        with Simulation(scenario, params=params) as sim:
            sim.reset()
            _wrap_parts(timers, sim.robot, sim.controller)
            timers.wrap(sim.recorder, "record", "record")
            timers.wrap(sim.monitor, "update", "termination")
            _timed_ticks(timers, sim, bare)
    finally:
        bare.close()
    t0 = clock()
    sim.result()
    metrics_s = clock() - t0
    # tick 0 is dropped like in the full pass (first calls warm caches)
    return {"ticks": {k: np.array(v[1:]) for k, v in timers.ticks.items()}, "metrics_s": metrics_s}


def parts_ms(parts: list[dict], n: int) -> dict[str, float]:
    """ms per tick of each of :data:`PARTS` from the parts passes (fastest repeat per tick, mean over ticks)."""
    per_tick = {k: float(np.min([p["ticks"][k] for p in parts], axis=0).mean()) for k in _TIMED}
    leg_total = per_tick.pop("leg_total", 0.0)
    ms = {k: per_tick[k] for k in ("sim_step", "read", "controller", "gait", "fk", "posture", "ik", "write_goal",
                                   "ground_truth", "record", "termination")}
    ms["sim_bookkeeping"] = ms["sim_step"] - per_tick["bare"]  # both fastest-per-tick, same pass
    ms["leg"] = leg_total - ms["ik"]
    ms["metrics"] = min(p["metrics_s"] for p in parts) / n
    ms["controller_other"] = ms["controller"] - sum(ms[k] for k in ("gait", "fk", "posture", "leg", "ik"))
    counted = sum(ms[k] for k in ("sim_step", "read", "controller", "write_goal", "ground_truth", "record",
                                  "termination"))
    ms["other"] = per_tick["loop"] - counted
    return {k: ms[k] * 1e3 for k in PARTS}
