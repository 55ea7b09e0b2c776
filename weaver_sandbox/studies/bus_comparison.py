"""One scenario twice with the same controller: directly in simulation, and through the physics-backed bus.

Direct: the controller reads the ``SimRobot`` and writes its goals every control period, in lock
step with the simulation. Through the bus: ``weaver hardware emulate --physics`` serves the same
simulation (same scenario, physics rate and servo model) on a pty and the adapter
(:class:`~weaver_sandbox.hardware.robot.DynamixelRobot`, dynamixel-sdk) drives it, with the IMU
and simulated time from the link file. What differs is the bus: goals arrive and present values
are sampled asynchronously, one sync read and one sync write per tick, at the emulator's step
granularity. :func:`compare` reports body path, rise, cost of transport and joint tracking of
both; :func:`weaver_sandbox.viz.bus_comparison.plot_comparison` draws them.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from weaver_sandbox.core.controllers import build_controller, ramped_command
from weaver_sandbox.core.kinematics import nominal_stance_q
from weaver_sandbox.core.robot import WEAVER
from weaver_sandbox.hardware.loop import StanceRamp, StanceThen, run_loop


@dataclass
class RunRecord:
    """One run: ground-truth series (runner's SeriesRecorder keys), achieved tick rate (Hz of simulated
    time), wall time (s), real-time factor of the simulation and, through the bus, the adapter's summary."""

    name: str
    series: dict[str, np.ndarray]
    tick_rate_hz: float
    wall_s: float
    real_time_factor: float = 1.0
    bus_summary: str = ""
    #: Through the bus: what the adapter itself read and sent per tick (run_loop's arrays).
    adapter: dict[str, np.ndarray] | None = None


def walking_stack(dt_s: float, forward_mps: float, ramp_s: float, walk_s: float):
    """Stance ramp of ``ramp_s``, then impedance + inclination control walking at ``forward_mps`` for ``walk_s``."""
    stack = build_controller("impedance", inclination=True, dt_s=dt_s)

    def start(obs) -> None:
        stack.set_command(ramped_command((forward_mps, 0.0, 0.0), min(1.0, walk_s / 2), None, t0_s=obs.t_s))

    return StanceThen(StanceRamp(nominal_stance_q(), ramp_s), stack, on_handover=start)


def run_direct(scenario, duration_s: float, forward_mps: float, ramp_s: float) -> RunRecord:
    """The controller on the ``SimRobot`` of ``scenario`` for ``duration_s`` of simulated time."""
    from weaver_sandbox.studies.runner import SeriesRecorder, build_simulation, random_streams

    sim = build_simulation(scenario, random_streams(scenario.seed))
    wall0 = time.perf_counter()
    try:
        controller = walking_stack(sim.dt_s, forward_mps, ramp_s, duration_s - ramp_s)
        n = int(np.ceil(duration_s / sim.dt_s))
        rec = SeriesRecorder(n)
        obs = sim.read()
        controller.reset(obs)
        for _ in range(n):
            q_goal = controller.step(obs)
            sim.write_goal_positions(q_goal)
            sim.step()
            obs = sim.read()
            rec.record(obs, sim.ground_truth(), q_goal, WEAVER)
    finally:
        sim.close()
    return RunRecord("direct simulation", rec.arrays(), 1.0 / sim.dt_s, time.perf_counter() - wall0)


def run_through_bus(scenario_name: str, overrides: list[str], duration_s: float, forward_mps: float,
                    ramp_s: float, plant_rate_hz: float | None = None, pacing: str = "bus") -> RunRecord:
    """The same controller through dynamixel-sdk on ``weaver hardware emulate --physics`` (a subprocess).

    ``pacing="bus"`` (default): the simulation waits for an adapter starved by a loaded host, so the
    comparison measures the bus timing, not the host's load; ``"wall"``: real-time, stalls included;
    ``"lockstep"``: one simulation step per adapter cycle, which waits for it (equals
    :func:`~weaver_sandbox.studies.lockstep.run_direct_lockstep` tick for tick). ``plant_rate_hz``: the
    emulator's steps per second (None: its default, 114 Hz clocked, the adapter's rate in lockstep)."""
    from weaver_sandbox.config.hardware import load_hardware_config
    from weaver_sandbox.hardware.emulator.link import LinkClock, LockstepWait
    from weaver_sandbox.hardware.robot import DynamixelRobot

    with tempfile.TemporaryDirectory(prefix="weaver-bus-") as tmp:
        link, record = Path(tmp) / "link.bin", Path(tmp) / "truth.npz"
        cmd = [sys.executable, "-m", "weaver_sandbox", "hardware", "emulate", "--physics", scenario_name,
               "--link", str(link), "--record", str(record), "--pacing", pacing,
               "--duration", str(60.0 + 20.0 * duration_s)]
        if plant_rate_hz is not None:
            cmd += ["--plant-rate-hz", str(plant_rate_hz)]
        for o in overrides:
            cmd += ["--set", o]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
        try:
            assert proc.stdout is not None  # stdout=PIPE
            port = proc.stdout.readline().split(" on ")[-1].strip()
            # keep draining what the emulator prints: a full pipe would block it mid-run
            threading.Thread(target=proc.stdout.read, daemon=True).start()
            imu = {"plugin": "weaver_sandbox.hardware.emulator.link:LinkImu", "options": {"path": str(link)}}
            cfg = load_hardware_config(port=port, imu=imu)
            clock = LinkClock(link)
            wall0 = time.perf_counter()
            wait = LockstepWait(link) if pacing == "lockstep" else None
            with DynamixelRobot(cfg, clock=clock, sleep=clock.sleep, tick_wait=wait) as robot:
                result = run_loop(robot, walking_stack(cfg.dt_s, forward_mps, ramp_s, duration_s - ramp_s), duration_s)
                stats = robot.tick_stats()
            wall = time.perf_counter() - wall0
            off = robot.torque_report.summary() if robot.torque_report is not None else "no torque-off attempted"
            summary = f"{stats.summary()}; {off}; stop: {result.stop_reason or 'none'}"
        finally:
            proc.terminate()
            proc.wait(timeout=60)
        data = dict(np.load(record))
    rtf = float(data.pop("real_time_factor"))
    data.pop("plant_dt_s")
    return RunRecord("through the physics-backed bus", data, stats.mean_rate_hz, wall, rtf, summary, result.arrays())


def _at(series: dict, key: str, t: np.ndarray) -> np.ndarray:
    """``series[key]`` interpolated at times ``t`` (first axis), other axes kept."""
    v = np.asarray(series[key], dtype=float)
    flat = v.reshape(len(v), -1)
    return np.stack([np.interp(t, series["t_s"], flat[:, k]) for k in range(flat.shape[1])], axis=1).reshape(
        (len(t), *v.shape[1:]))


def _cycle_mean(series: dict, t0_s: float, t1_s: float) -> np.ndarray:
    """Mean body position (m) over [t0, t1] (a stride cycle: the gait's own bobbing averages out)."""
    t = np.linspace(t0_s, t1_s, 50)
    return _at(series, "body_pos_m", t).mean(axis=0)


def compare(direct: RunRecord, bus: RunRecord, walk_from_s: float) -> dict:
    """Body rise (m) and distance (m) from ``walk_from_s`` to the common end (mean over the last second
    against the half second before walking), CoT, joint tracking RMS (deg), largest body-path
    difference (m), for both runs."""
    from weaver_sandbox.core.metrics import summarize

    t_end = min(direct.series["t_s"][-1], bus.series["t_s"][-1])
    out: dict = {"t_end_s": float(t_end)}
    for key, run in (("direct", direct), ("bus", bus)):
        s = run.series
        pos = np.array([_cycle_mean(s, walk_from_s - 0.5, walk_from_s), _cycle_mean(s, t_end - 1.0, t_end)])
        m = summarize(s, WEAVER, window=(walk_from_s, t_end), heading_rad=0.0)
        walking = (s["t_s"] >= walk_from_s) & (s["t_s"] <= t_end)
        err = np.degrees(np.sqrt(np.mean((s["q_goal_rad"][walking] - s["q_rad"][walking]) ** 2)))
        out[key] = {"rise_m": float(pos[1, 2] - pos[0, 2]), "distance_m": float(pos[1, 0] - pos[0, 0]),
                    "cot": m.get("cot"), "tracking_rms_deg": float(err), "tick_rate_hz": run.tick_rate_hz,
                    "real_time_factor": run.real_time_factor, "wall_s": run.wall_s}
    t = np.linspace(walk_from_s, t_end, 200)
    gap = np.linalg.norm(_at(direct.series, "body_pos_m", t) - _at(bus.series, "body_pos_m", t), axis=1)
    out["max_path_gap_m"] = float(gap.max())
    out["rise_ratio"] = out["bus"]["rise_m"] / out["direct"]["rise_m"] if out["direct"]["rise_m"] else float("nan")
    return out
