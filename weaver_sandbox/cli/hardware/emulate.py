"""``weaver hardware emulate``: the configured 30 servos on a pseudo-terminal, unloaded or served by a
PyBullet simulation of a scenario (``--physics``), with injected faults, until Ctrl-C / SIGTERM."""

from __future__ import annotations

import gc
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path

import click
import numpy as np

from weaver_sandbox.cli.common import UserInputError
from weaver_sandbox.cli.hardware.connection import CONFIG_OPTION, load_config
from weaver_sandbox.cli.hardware.files import npz_path, output_file, overwrite_option, write_npz
from weaver_sandbox.cli.options import check_seconds

#: Simulation steps per second of the clocked pacings (three per tick of the 38 Hz adapter).
DEFAULT_PLANT_RATE_HZ = 114.0


@click.command("emulate")
@CONFIG_OPTION
@click.option("--fault", "faults", multiple=True, metavar="KIND:ID[=VALUE][@AFTER_S]",
              help="Inject a fault (repeatable): missing, no_reply, crc, slow (ms), hw_error (overload, "
                   "overheating, voltage, shock, encoder), overheat (deg C), voltage (V), wrong_model; ID or all.")
@click.option("--physics", "scenario_name", default=None, metavar="SCENARIO",
              help="Serve the 30 servos of a PyBullet simulation of this scenario (gravity, contacts, servo "
                   "model), paced to real time, instead of unloaded servos.")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Scenario override (with --physics).")
@click.option("--plant-rate-hz", type=float, default=None,
              help="With --physics: simulation steps per second between which goals and present values change "
                   "[default: 114; lockstep: the hardware config's control_rate_hz, one step = one adapter cycle].")
@click.option("--link", "link_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="With --physics: publish simulated time and IMU to this file (IMU plug-in "
                   "weaver_sandbox.hardware.emulator.link:LinkImu; a new file unless --overwrite).")
@click.option("--pacing", type=click.Choice(["wall", "bus", "lockstep"]), default="wall", show_default=True,
              help="With --physics: the simulation follows the wall clock (wall), or also waits for a client "
                   "that went quiet for 50 ms (bus: only the bus timing differs from a direct simulation), or "
                   "steps once per sync write of goals, no clock at all (lockstep: deterministic, a HIL rig).")
@click.option("--record", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="With --physics: write the simulation's ground truth per step to this .npz at the end "
                   "(a new file in an existing folder, unless --overwrite).")
@overwrite_option("--record / --link")
@click.option("--duration", "duration_s", type=float, default=None,
              help="Stop after this many seconds (default: until Ctrl-C / SIGTERM).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the start pose and faults.")
def emulate(config_path: Path | None, faults: tuple[str, ...], scenario_name: str | None, overrides: tuple[str, ...],
            plant_rate_hz: float | None, pacing: str, link_path: Path | None, record: Path | None, overwrite: bool,
            duration_s: float | None, seed: int) -> None:
    """Emulate the configured 30 servos on a pseudo-terminal until Ctrl-C / SIGTERM; prints the port to use."""
    from weaver_sandbox.hardware.emulator.faults import parse_fault
    from weaver_sandbox.hardware.emulator.server import ServoBusEmulator

    cfg = load_config(config_path, None, None)
    parsed = [parse_fault(f) for f in faults]
    configured = {int(i) for i in cfg.id_array().ravel()}
    for spec, fault in zip(faults, parsed, strict=True):
        if fault.servo_id is not None and fault.servo_id not in configured:
            raise UserInputError(f"--fault {spec!r}: servo ID {fault.servo_id} is not configured "
                                 f"(IDs {min(configured)}..{max(configured)} in the hardware config)")
    check_seconds("--duration", duration_s)
    if seed < 0:
        raise UserInputError(f"--seed must be >= 0, got {seed}")
    if plant_rate_hz is None:
        plant_rate_hz = cfg.control_rate_hz if pacing == "lockstep" else DEFAULT_PLANT_RATE_HZ
    if not (math.isfinite(plant_rate_hz) and plant_rate_hz > 0):
        raise UserInputError(f"--plant-rate-hz must be a finite rate > 0 in Hz, got {plant_rate_hz:g}")
    if scenario_name is None:
        for option, given in (("--record", record), ("--link", link_path), ("--set", overrides)):
            if given:
                raise UserInputError(f"{option} needs --physics SCENARIO (unloaded servos have no simulation)")
    record = output_file("--record", None if record is None else npz_path(record), overwrite)
    link_path = output_file("--link", link_path, overwrite)
    if record is not None and link_path is not None and os.path.abspath(record) == os.path.abspath(link_path):
        raise UserInputError(f"--record and --link name the same file {record}")
    physics = None
    if scenario_name is not None:
        physics = _physics_bus(cfg, scenario_name, overrides, (plant_rate_hz, pacing), link_path, duration_s)
        emu = physics[0]
    else:
        q0 = np.random.default_rng(seed).uniform(-0.05, 0.05, (6, 5))  # near zero: a start-up jump would show
        emu = ServoBusEmulator.from_config(cfg, initial_q_rad=q0, seed=seed)
    gc.freeze()  # what start-up built stays out of every collection: a full one no longer stalls the bus (D-203)
    with emu:
        for f in parsed:
            emu.inject(f)
        click.echo(f"emulating {len(cfg.id_array().ravel())} servos on {emu.port}", nl=True)
        click.echo(f"try: weaver hardware ping --port {emu.port}   (Ctrl-C stops)")
        if physics is not None:
            click.echo(emu.description)
        sys.stdout.flush()
        _serve_until(duration_s)
        wall = emu.wall()
    click.echo(f"emulator stopped after {emu.packets_received} packets")
    if physics is not None:
        _finish_physics(physics, wall, record)


def _serve_until(duration_s: float | None) -> None:
    """Sleep until ``duration_s`` passed, Ctrl-C or SIGTERM."""
    end = time.monotonic() + (float("inf") if duration_s is None else duration_s)
    previous = signal.signal(signal.SIGTERM, signal.default_int_handler) \
        if threading.current_thread() is threading.main_thread() else None
    try:
        while time.monotonic() < end:
            time.sleep(min(0.1, max(0.0, end - time.monotonic())))
    except KeyboardInterrupt:
        pass
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _physics_bus(cfg, scenario_name: str, overrides, plant, link_path, duration_s):
    """The simulation of a scenario behind the bus (``plant``: steps per second, pacing):
    (emulator, plant, recorder, simulation)."""
    plant_rate_hz, pacing = plant
    from weaver_sandbox.cli.common import load_scenario_or_exit
    from weaver_sandbox.core.robot import WEAVER
    from weaver_sandbox.hardware.emulator.physics import physics_emulator
    from weaver_sandbox.studies.runner import SeriesRecorder, build_simulation, random_streams

    scenario = load_scenario_or_exit(scenario_name, [*overrides, f"sim.control_rate_hz={plant_rate_hz}"])
    if pacing == "lockstep":  # the steppable session: its termination monitor and recorder run as in `weaver run`
        from weaver_sandbox.studies.lockstep import SessionStepper
        from weaver_sandbox.studies.session import Simulation

        session = Simulation(scenario.model_copy(update={"duration_s": min(duration_s or 300.0, 300.0)}))
        session.reset()
        sim = SessionStepper(session)
    else:
        sim = build_simulation(scenario, random_streams(scenario.seed))
    capacity = int(np.ceil(min(duration_s or 300.0, 300.0) * plant_rate_hz)) + 1
    rec = SeriesRecorder(capacity)

    def on_step(obs, truth, q_goal) -> None:
        if rec.n < capacity:
            rec.record(obs, truth, q_goal, WEAVER)

    emu, plant = physics_emulator(sim, cfg, link_path, on_step, pacing=pacing)
    link = f"; link {link_path}" if link_path else ""
    emu.description = (f"physics: {scenario.name}, {plant_rate_hz:g} steps/s of {scenario.sim.physics_rate_hz:g} Hz "
                       f"physics, {pacing} pacing; held in the stance until torque goes on{link}")
    return emu, plant, rec, sim


def _finish_physics(physics, wall_s: float, record: Path | None) -> None:
    emu, plant, rec, sim = physics
    rtf = plant.real_time_factor(wall_s)
    click.echo(f"simulated {plant.steps * plant.dt_s:.2f} s in {plant.steps} steps; real-time factor {rtf:.2f}")
    sim.close()
    if record is not None:
        write_npz(record, real_time_factor=rtf, plant_dt_s=plant.dt_s, **rec.arrays())
        click.echo(f"wrote {record}")
