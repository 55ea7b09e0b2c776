"""``weaver hardware``: ping, stand, run on the 30 Dynamixel servos, or emulate them on a pty.

Every subcommand reads the hardware config (``--config``, default the packaged Weaver template)
with ``--port`` / ``--baud`` overriding it. Bad config -> exit 2; a refused start, a safety stop,
a lost port or an error -> exit 1 with the reason; SIGINT -> 130, SIGTERM / SIGHUP -> 128 + signum.
Every exit of ``stand`` / ``run`` attempts torque off on every servo and prints what they confirmed.
Ctrl-C stops a run into the configured safe state; with ``safe_state: hold`` the servos hold until
a second Ctrl-C (or ``--hold-s``), then torque goes off; SIGTERM and SIGHUP switch torque off at once.
"""

from __future__ import annotations

import io
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING

import click
import numpy as np

from weaver_sandbox.cli.common import UserInputError

if TYPE_CHECKING:
    from weaver_sandbox.hardware.signals import StopSignals

_CONFIG = click.option("--config", "config_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
                       help="Hardware config YAML (default: weaver_sandbox/hardware/weaver.yaml).")
_PORT = click.option("--port", default=None, help="Serial port (overrides the config), e.g. /dev/ttyUSB0.")
_BAUD = click.option("--baud", type=int, default=None, help="Baud rate (overrides the config).")
_DRY = click.option("--dry-run", is_flag=True, help="Read the servos and show the goals that would be sent; "
                                                    "never enable torque or write a goal.")
_HOLD = click.option("--hold-s", type=float, default=None,
                     help="After a stop with safe_state hold: hold this long (s) before torque off "
                          "(default: until Ctrl-C on a terminal, else 0).")


def _overwrite_option(what: str):
    return click.option("--overwrite", is_flag=True, help=f"Replace an existing {what} file.")


def _seconds(option: str, value: float | None, *, zero_ok: bool = False) -> None:
    """A duration option: a finite number of seconds, > 0 (>= 0 with ``zero_ok``); None (not given) passes."""
    if value is None:
        return
    if not (math.isfinite(value) and (value >= 0.0 if zero_ok else value > 0.0)):
        raise UserInputError(f"{option} must be a finite number of seconds {'>= 0' if zero_ok else '> 0'}, "
                             f"got {value:g}")


def _npz_path(path: Path) -> Path:
    """The file numpy writes for ``path`` (it appends .npz to a name without it)."""
    return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")


def _output_file(option: str, path: Path | None, overwrite: bool) -> Path | None:
    """An output file checked before anything runs (:func:`weaver_sandbox.io.outfile.file_problem`):
    its folder exists and is writable, it is not a folder, and an existing file is replaced only with
    ``--overwrite``."""
    from weaver_sandbox.io.outfile import file_problem, short

    if path is None:
        return None
    path = Path(os.path.expanduser(path))
    problem = file_problem(path, overwrite=overwrite)
    if problem:
        raise UserInputError(f"{option} {short(path)}: {problem}")
    return path


def _write_npz(path: Path, **arrays) -> None:
    """Write ``arrays`` to ``path`` in one rename (an interrupted write leaves no half file)."""
    from weaver_sandbox.io.results import atomic_write_bytes

    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    atomic_write_bytes(path, buffer.getvalue())


def _config(config_path: Path | None, port: str | None, baud: int | None):
    from weaver_sandbox.hardware.config import HardwareConfigError, load_hardware_config

    try:
        return load_hardware_config(config_path, port=port, baud_rate=baud)
    except HardwareConfigError as exc:
        raise UserInputError(str(exc)) from None


def _imu(cfg, config_path: Path | None):
    """The configured IMU plug-in, started before the port is opened; a bad one is one line naming the file."""
    from weaver_sandbox.hardware.config import HardwareConfigError
    from weaver_sandbox.hardware.imu import load_imu

    try:
        return load_imu(cfg, "defaults" if config_path is None else str(config_path))
    except HardwareConfigError as exc:
        raise UserInputError(str(exc)) from None


@click.group("hardware")
def hardware() -> None:
    """Drive Weaver's 30 Dynamixel servos (Protocol 2.0), or emulate them for a dry run."""


# --- ping ---------------------------------------------------------------------------------------


@hardware.command("ping")
@_PORT
@_BAUD
@_CONFIG
def ping(port: str | None, baud: int | None, config_path: Path | None) -> None:
    """Ping every configured servo: ID, joint, model, position, voltage, temperature, errors. Exit 1 on a problem."""
    from weaver_sandbox.hardware.report import probe_table
    from weaver_sandbox.hardware.safety import StartRefused
    from weaver_sandbox.hardware.tools import probe_bus

    cfg = _config(config_path, port, baud)
    try:
        probes = probe_bus(cfg)
    except StartRefused as exc:
        raise click.ClickException(str(exc)) from None
    for line in probe_table(probes):
        click.echo(line)
    bad = [p for p in probes if p.problem]
    click.echo(f"{len(probes) - len(bad)} of {len(probes)} servos ok on {cfg.port}")
    if bad:
        raise SystemExit(1)


# --- stand and run ------------------------------------------------------------------------------


def _drive(cfg, controller, duration_s: float, dry_run: bool, hold_s: float | None, record: Path | None,
           sim_clock: Path | None = None, imu=None) -> None:
    """Open, run the loop, stop into the safe state, hold if asked, torque off; report what the servos
    confirmed. Exit 0 finished, 1 on a stop or error, 128 + signum after a signal (130: Ctrl-C)."""
    from weaver_sandbox.hardware.robot import DynamixelRobot
    from weaver_sandbox.hardware.safety import StartRefused
    from weaver_sandbox.hardware.signals import StopSignals

    flag = StopSignals(lambda m: click.echo(m, err=True))
    with flag.installed():
        try:
            timing = {}
            if sim_clock is not None:  # a physics-backed bus: run on its simulated time
                from weaver_sandbox.hardware.emulator.link import LinkClock

                clock = LinkClock(sim_clock)
                timing = {"clock": clock, "sleep": clock.sleep}
            robot = DynamixelRobot(cfg, dry_run=dry_run, imu=imu, **timing).open()  # `with robot` below does not reopen
        except StartRefused as exc:
            raise click.ClickException(str(exc)) from None
        aborted, error = False, None
        try:
            with robot:
                result = _run_and_stop(robot, controller, duration_s, flag, record)
                _maybe_hold(robot, flag, hold_s)
        except KeyboardInterrupt:
            aborted = True
        except Exception as exc:  # noqa: BLE001 -- any error: torque went off in `with robot`; say why
            error = f"{type(exc).__name__}: {exc}"
    _exit_report(robot, flag, dry_run, aborted, error, None if aborted or error else result.stop_reason)


def _run_and_stop(robot, controller, duration_s: float, flag: StopSignals, record: Path | None):
    from weaver_sandbox.hardware.loop import run_loop
    from weaver_sandbox.hardware.report import tick_printer

    click.echo(f"{'dry run: torque stays off' if robot.dry_run else 'torque on'}; {robot.config.control_rate_hz:g} "
               f"Hz on {robot.config.port}; Ctrl-C stops")
    result = run_loop(robot, controller, duration_s, should_stop=flag, on_tick=tick_printer(robot, click.echo))
    signame = None if flag.signum is None else signal.Signals(flag.signum).name
    reason = result.stop_reason or (f"{signame} received" if signame else "finished")
    if robot.stop_reason is None:  # SIGTERM / SIGHUP: the process is going away, no hold
        robot.safe_stop(reason, allow_hold=flag.signum in (None, signal.SIGINT))
    click.echo(robot.tick_stats().summary())
    if record is not None:
        _write_npz(record, **result.arrays())
        click.echo(f"wrote {record}")
    return result


def _maybe_hold(robot, flag: StopSignals, hold_s: float | None) -> None:
    if not robot.holding:
        return
    wait = hold_s if hold_s is not None else (float("inf") if sys.stdin.isatty() else 0.0)
    if wait > 0:
        click.echo("holding position; Ctrl-C switches torque off")
        flag.event.clear()
        robot.hold(wait, should_stop=flag)


def _exit_report(robot, flag: StopSignals, dry_run: bool, aborted: bool, error: str | None,
                 stop_reason: str | None) -> None:
    """Say what the servos confirmed, then exit with the code of how the run ended."""
    if dry_run:
        click.echo("dry run done (nothing was sent)")
    elif robot.torque_report is not None:
        click.echo(robot.torque_report.summary(), err=not robot.torque_report.complete)
    if aborted or flag.exit_code is not None:
        raise SystemExit(flag.exit_code or 130)
    if error is not None:
        raise click.ClickException(f"stopped by an error: {error}")
    if stop_reason is not None:
        raise click.ClickException(f"safety stop: {stop_reason}")
    if robot.torque_report is not None and not robot.torque_report.complete:
        raise SystemExit(1)


@hardware.command("stand")
@_PORT
@_BAUD
@_CONFIG
@click.option("--ramp-s", type=float, default=4.0, show_default=True, help="Time to reach the stance (s).")
@click.option("--duration", "duration_s", type=float, default=None,
              help="Stop after this many seconds (default: hold until Ctrl-C).")
@_DRY
@_HOLD
def stand(port, baud, config_path, ramp_s: float, duration_s: float | None, dry_run: bool,
          hold_s: float | None) -> None:
    """Move slowly from the present pose to the nominal stance and hold it."""
    from weaver_sandbox.core.kinematics import nominal_stance_q
    from weaver_sandbox.hardware.loop import StanceRamp

    cfg = _config(config_path, port, baud)
    _seconds("--ramp-s", ramp_s)
    _seconds("--duration", duration_s)
    _seconds("--hold-s", hold_s, zero_ok=True)
    imu = _imu(cfg, config_path)
    _drive(cfg, StanceRamp(nominal_stance_q(), ramp_s), float("inf") if duration_s is None else duration_s,
           dry_run, hold_s, None, imu=imu)


@hardware.command("run")
@click.option("--controller", "controller_name", required=True,
              help="Leg controller plug-in: impedance, position, or 'module:Class' / 'file.py:Class'.")
@click.option("--inclination/--no-inclination", default=True, show_default=True,
              help="Inclination posture control (eqs. 15-19) on top of the leg controller.")
@_PORT
@_BAUD
@_CONFIG
@click.option("--duration", "duration_s", type=float, default=10.0, show_default=True,
              help="Walking time (s), after the stance ramp.")
@click.option("--forward-mps", type=float, default=0.0, show_default=True,
              help="Forward speed command (m/s), ramped up over 1 s and down over the last 1 s; 0 stands still.")
@click.option("--ramp-s", type=float, default=4.0, show_default=True, help="Time to reach the stance first (s).")
@click.option("--record", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write the per-tick record (t, q, requested and sent goals, current) to this .npz "
                   "(a new file in an existing folder, unless --overwrite).")
@_overwrite_option("--record")
@_DRY
@_HOLD
@click.option("--sim-clock", type=click.Path(exists=True, dir_okay=False, path_type=Path), default=None,
              help="Run on the simulated time of a physics-backed bus (its --link file): slow motion if the "
                   "simulation is slower than real time.")
def run(controller_name: str, inclination: bool, port, baud, config_path, duration_s: float, forward_mps: float,
        ramp_s: float, record: Path | None, overwrite: bool, dry_run: bool, hold_s: float | None,
        sim_clock: Path | None) -> None:
    """Stand up, then walk with a controller stack (or show what it would send with --dry-run)."""
    from weaver_sandbox.core.kinematics import nominal_stance_q
    from weaver_sandbox.hardware.loop import StanceRamp, StanceThen

    cfg = _config(config_path, port, baud)
    _seconds("--ramp-s", ramp_s)
    _seconds("--duration", duration_s)
    _seconds("--hold-s", hold_s, zero_ok=True)
    if not math.isfinite(forward_mps):
        raise UserInputError(f"--forward-mps must be a finite speed in m/s, got {forward_mps:g}")
    record = _output_file("--record", None if record is None else _npz_path(record), overwrite)
    stack, start_walking = _build_controller(controller_name, inclination, cfg.dt_s, forward_mps, duration_s)
    controller = StanceThen(StanceRamp(nominal_stance_q(), ramp_s), stack, on_handover=start_walking)
    imu = _imu(cfg, config_path)
    _drive(cfg, controller, ramp_s + duration_s, dry_run, hold_s, record, sim_clock, imu=imu)


def _build_controller(name: str, inclination: bool, dt_s: float, forward_mps: float, walk_s: float):
    """The stack from weaver_sandbox.core.controllers and a hand-over hook that starts its ramped command."""
    from weaver_sandbox.core.controllers import build_controller
    from weaver_sandbox.core.controllers.stack import ramped_command

    try:
        stack = build_controller(name, inclination=inclination, dt_s=dt_s)
    except ValueError as exc:
        raise UserInputError(f"--controller: {exc}") from None

    def start_walking(obs) -> None:
        stack.set_command(ramped_command((forward_mps, 0.0, 0.0), min(1.0, walk_s / 2), walk_s, t0_s=obs.t_s))

    return stack, start_walking


# --- emulate, torque-off, reboot ----------------------------------------------------------------


@hardware.command("emulate")
@_CONFIG
@click.option("--fault", "faults", multiple=True, metavar="KIND:ID[=VALUE][@AFTER_S]",
              help="Inject a fault (repeatable): missing, no_reply, crc, slow (ms), hw_error (overload, "
                   "overheating, voltage, shock, encoder), overheat (deg C), voltage (V), wrong_model; ID or all.")
@click.option("--physics", "scenario_name", default=None, metavar="SCENARIO",
              help="Serve the 30 servos of a PyBullet simulation of this scenario (gravity, contacts, servo "
                   "model), paced to real time, instead of unloaded servos.")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Scenario override (with --physics).")
@click.option("--plant-rate-hz", type=float, default=114.0, show_default=True,
              help="With --physics: simulation steps per second between which goals and present values change.")
@click.option("--link", "link_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="With --physics: publish simulated time and IMU to this file (IMU plug-in "
                   "weaver_sandbox.hardware.emulator.link:LinkImu; a new file unless --overwrite).")
@click.option("--pacing", type=click.Choice(["wall", "bus"]), default="wall", show_default=True,
              help="With --physics: the simulation follows the wall clock (wall), or also waits for a client "
                   "that went quiet for 50 ms (bus: only the bus timing differs from a direct simulation).")
@click.option("--record", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="With --physics: write the simulation's ground truth per step to this .npz at the end "
                   "(a new file in an existing folder, unless --overwrite).")
@_overwrite_option("--record / --link")
@click.option("--duration", "duration_s", type=float, default=None,
              help="Stop after this many seconds (default: until Ctrl-C / SIGTERM).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the start pose and faults.")
def emulate(config_path: Path | None, faults: tuple[str, ...], scenario_name: str | None, overrides: tuple[str, ...],
            plant_rate_hz: float, pacing: str, link_path: Path | None, record: Path | None, overwrite: bool,
            duration_s: float | None, seed: int) -> None:
    """Emulate the configured 30 servos on a pseudo-terminal until Ctrl-C / SIGTERM; prints the port to use."""
    from weaver_sandbox.hardware.emulator.faults import parse_fault
    from weaver_sandbox.hardware.emulator.server import ServoBusEmulator

    cfg = _config(config_path, None, None)
    try:
        parsed = [parse_fault(f) for f in faults]
    except ValueError as exc:
        raise UserInputError(f"--fault: {exc}") from None
    configured = {int(i) for i in cfg.id_array().ravel()}
    for spec, fault in zip(faults, parsed, strict=True):
        if fault.servo_id is not None and fault.servo_id not in configured:
            raise UserInputError(f"--fault {spec!r}: servo ID {fault.servo_id} is not configured "
                                 f"(IDs {min(configured)}..{max(configured)} in the hardware config)")
    _seconds("--duration", duration_s)
    if seed < 0:
        raise UserInputError(f"--seed must be >= 0, got {seed}")
    if not (math.isfinite(plant_rate_hz) and plant_rate_hz > 0):
        raise UserInputError(f"--plant-rate-hz must be a finite rate > 0 in Hz, got {plant_rate_hz:g}")
    if scenario_name is None:
        for option, given in (("--record", record), ("--link", link_path), ("--set", overrides)):
            if given:
                raise UserInputError(f"{option} needs --physics SCENARIO (unloaded servos have no simulation)")
    record = _output_file("--record", None if record is None else _npz_path(record), overwrite)
    link_path = _output_file("--link", link_path, overwrite)
    if record is not None and link_path is not None and os.path.abspath(record) == os.path.abspath(link_path):
        raise UserInputError(f"--record and --link name the same file {record}")
    physics = None
    if scenario_name is not None:
        physics = _physics_bus(cfg, scenario_name, overrides, (plant_rate_hz, pacing), link_path, duration_s)
        emu = physics[0]
    else:
        q0 = np.random.default_rng(seed).uniform(-0.05, 0.05, (6, 5))  # near zero: a start-up jump would show
        emu = ServoBusEmulator.from_config(cfg, initial_q_rad=q0, seed=seed)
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
        _write_npz(record, real_time_factor=rtf, plant_dt_s=plant.dt_s, **rec.arrays())
        click.echo(f"wrote {record}")


@hardware.command("torque-off")
@_PORT
@_BAUD
@_CONFIG
def torque_off(port, baud, config_path) -> None:
    """Switch torque off on every configured servo (verified); exit 1 if one did not confirm."""
    from weaver_sandbox.hardware.safety import StartRefused
    from weaver_sandbox.hardware.tools import torque_off_servos

    cfg = _config(config_path, port, baud)
    try:
        failed = torque_off_servos(cfg)
    except StartRefused as exc:
        raise click.ClickException(str(exc)) from None
    if failed:
        raise click.ClickException(f"no confirmation from ids {failed}")
    click.echo("torque off on all servos")


@hardware.command("reboot")
@_PORT
@_BAUD
@_CONFIG
@click.option("--id", "ids", type=int, multiple=True, help="Servo ID to reboot (repeatable; default all).")
def reboot(port, baud, config_path, ids: tuple[int, ...]) -> None:
    """REBOOT servos to clear their Hardware Error Status (torque is off afterwards)."""
    from weaver_sandbox.hardware.safety import StartRefused
    from weaver_sandbox.hardware.tools import reboot_servos

    cfg = _config(config_path, port, baud)
    try:
        done = reboot_servos(cfg, list(ids) or None)
    except StartRefused as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(f"rebooted {len(done)} servo(s): {done}")
