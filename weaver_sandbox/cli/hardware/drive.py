"""``weaver hardware stand`` and ``run``, and the safety of every drive: ``--dry-run`` (read, never
send), the configured safe state on a stop, ``--hold-s`` after a stop into hold, torque off on every exit
and the exit status that says how the run ended (see :mod:`weaver_sandbox.cli.hardware`)."""

from __future__ import annotations

import gc
import math
import os
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, TypedDict

import click

from weaver_sandbox.cli.common import UserInputError
from weaver_sandbox.cli.hardware.connection import BAUD_OPTION, CONFIG_OPTION, PORT_OPTION, load_config, load_imu
from weaver_sandbox.cli.hardware.files import npz_path, output_file, overwrite_option, write_npz
from weaver_sandbox.cli.options import check_seconds

if TYPE_CHECKING:
    from weaver_sandbox.hardware.signals import StopSignals

DRY_RUN_OPTION = click.option("--dry-run", is_flag=True, help="Read the servos and show the goals that would be sent; "
                                                           "never enable torque or write a goal.")
HOLD_OPTION = click.option("--hold-s", type=float, default=None,
                           help="After a stop with safe_state hold: hold this long (s) before torque off "
                                "(default: until Ctrl-C on a terminal, else 0).")



def realtime_options(command):
    """``--rt-priority``, ``--cpus``, ``--lock-memory``: OS settings asked for before the loop
    (:mod:`weaver_sandbox.hardware.realtime`); each says whether the OS granted it."""
    command = click.option("--lock-memory", is_flag=True,
                           help="Lock the process's memory into RAM (mlockall) before the loop.")(command)
    command = click.option("--cpus", "cpus_text", default=None, metavar="LIST",
                           help="Run on these CPUs only, e.g. 1 or 0,2-3 (sched_setaffinity).")(command)
    return click.option("--rt-priority", type=click.IntRange(1, 99), default=None,
                        help="Run the loop under SCHED_FIFO with this priority (1-99); needs CAP_SYS_NICE "
                             "or an rtprio limit, else the run goes on at normal priority and says so.")(command)


def realtime_request(rt_priority: int | None, cpus_text: str | None, lock_memory: bool):
    """The :class:`~weaver_sandbox.hardware.realtime.RealtimeRequest` of the options (bad --cpus: exit 2)."""
    from weaver_sandbox.hardware.realtime import RealtimeRequest, parse_cpus

    cpus = None
    if cpus_text is not None:
        has_affinity = hasattr(os, "sched_getaffinity")
        available = sorted(os.sched_getaffinity(0)) if has_affinity else list(range(os.cpu_count() or 1))
        cpus = parse_cpus(cpus_text, available)
    return RealtimeRequest(rt_priority, cpus, lock_memory)


class _Timing(TypedDict, total=False):
    """The time base a :class:`~weaver_sandbox.hardware.robot.DynamixelRobot` runs on, if not the wall clock."""

    clock: Callable[[], float]
    sleep: Callable[[float], None]


def drive(cfg, controller, duration_s: float, dry_run: bool, hold_s: float | None, record: Path | None,
          sim_clock: Path | None = None, imu=None, realtime=None) -> None:
    """Open, run the loop, stop into the safe state, hold if asked, torque off; report what the servos
    confirmed. Exit 0 finished, 1 on a stop or error, 128 + signum after a signal (130: Ctrl-C)."""
    from weaver_sandbox.hardware.robot import DynamixelRobot
    from weaver_sandbox.hardware.safety import StartRefused
    from weaver_sandbox.hardware.signals import StopSignals

    flag = StopSignals(lambda m: click.echo(m, err=True))
    with flag.installed():
        try:
            timing: _Timing = {}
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
                result = _run_and_stop(robot, controller, duration_s, flag, record, realtime)
                _maybe_hold(robot, flag, hold_s)
        except KeyboardInterrupt:
            aborted = True
        except Exception as exc:  # noqa: BLE001 -- kept until torque off is reported, then exit 1 (D-164)
            error = f"{type(exc).__name__}: {exc}"
    _exit_report(robot, flag, dry_run, aborted, error, None if aborted or error else result.stop_reason)


def _run_and_stop(robot, controller, duration_s: float, flag: StopSignals, record: Path | None, realtime=None):
    from weaver_sandbox.hardware.loop import run_loop
    from weaver_sandbox.hardware.realtime import apply_realtime
    from weaver_sandbox.hardware.report import tick_printer

    for line in apply_realtime(realtime) if realtime is not None else ():  # granted or refused, said either way
        click.echo(line)
    click.echo(f"{'dry run: torque stays off' if robot.dry_run else 'torque on'}; {robot.config.control_rate_hz:g} "
               f"Hz on {robot.config.port}; Ctrl-C stops")
    gc.freeze()  # start-up's objects stay out of the collections made during the loop (D-203)
    try:
        result = run_loop(robot, controller, duration_s, should_stop=flag, on_tick=tick_printer(robot, click.echo))
    finally:  # the loop's timing, however it ended (Ctrl-C and errors included)
        click.echo(robot.tick_stats().summary())
    signame = None if flag.signum is None else signal.Signals(flag.signum).name
    reason = result.stop_reason or (f"{signame} received" if signame else "finished")
    if robot.stop_reason is None:  # SIGTERM / SIGHUP: the process is going away, no hold
        robot.safe_stop(reason, allow_hold=flag.signum in (None, signal.SIGINT))
    if record is not None:
        write_npz(record, **result.arrays())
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


@click.command("stand")
@PORT_OPTION
@BAUD_OPTION
@CONFIG_OPTION
@click.option("--ramp-s", type=float, default=4.0, show_default=True, help="Time to reach the stance (s).")
@click.option("--duration", "duration_s", type=float, default=None,
              help="Stop after this many seconds (default: hold until Ctrl-C).")
@DRY_RUN_OPTION
@HOLD_OPTION
@realtime_options
def stand(port, baud, config_path, ramp_s: float, duration_s: float | None, dry_run: bool,
          hold_s: float | None, rt_priority: int | None, cpus_text: str | None, lock_memory: bool) -> None:
    """Move slowly from the present pose to the nominal stance and hold it."""
    from weaver_sandbox.core.kinematics import nominal_stance_q
    from weaver_sandbox.hardware.loop import StanceRamp

    cfg = load_config(config_path, port, baud)
    check_seconds("--ramp-s", ramp_s)
    check_seconds("--duration", duration_s)
    check_seconds("--hold-s", hold_s, zero_ok=True)
    realtime = realtime_request(rt_priority, cpus_text, lock_memory)
    imu = load_imu(cfg, config_path)
    drive(cfg, StanceRamp(nominal_stance_q(), ramp_s), float("inf") if duration_s is None else duration_s,
           dry_run, hold_s, None, imu=imu, realtime=realtime)


@click.command("run")
@click.option("--controller", "controller_name", required=True,
              help="Leg controller plug-in: impedance, position, or 'module:Class' / 'file.py:Class'.")
@click.option("--inclination/--no-inclination", default=True, show_default=True,
              help="Inclination posture control (eqs. 15-19) on top of the leg controller.")
@PORT_OPTION
@BAUD_OPTION
@CONFIG_OPTION
@click.option("--duration", "duration_s", type=float, default=10.0, show_default=True,
              help="Walking time (s), after the stance ramp.")
@click.option("--forward-mps", type=float, default=0.0, show_default=True,
              help="Forward speed command (m/s), ramped up over 1 s and down over the last 1 s; 0 stands still.")
@click.option("--ramp-s", type=float, default=4.0, show_default=True, help="Time to reach the stance first (s).")
@click.option("--record", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write the per-tick record (t, q, requested and sent goals, current) to this .npz "
                   "(a new file in an existing folder, unless --overwrite).")
@overwrite_option("--record")
@DRY_RUN_OPTION
@HOLD_OPTION
@click.option("--sim-clock", type=click.Path(exists=True, dir_okay=False, path_type=Path), default=None,
              help="Run on the simulated time of a physics-backed bus (its --link file): slow motion if the "
                   "simulation is slower than real time.")
@realtime_options
def run(controller_name: str, inclination: bool, port, baud, config_path, duration_s: float, forward_mps: float,
        ramp_s: float, record: Path | None, overwrite: bool, dry_run: bool, hold_s: float | None,
        sim_clock: Path | None, rt_priority: int | None, cpus_text: str | None, lock_memory: bool) -> None:
    """Stand up, then walk with a controller stack (or show what it would send with --dry-run)."""
    from weaver_sandbox.core.kinematics import nominal_stance_q
    from weaver_sandbox.hardware.loop import StanceRamp, StanceThen

    cfg = load_config(config_path, port, baud)
    check_seconds("--ramp-s", ramp_s)
    check_seconds("--duration", duration_s)
    check_seconds("--hold-s", hold_s, zero_ok=True)
    if not math.isfinite(forward_mps):
        raise UserInputError(f"--forward-mps must be a finite speed in m/s, got {forward_mps:g}")
    record = output_file("--record", None if record is None else npz_path(record), overwrite)
    realtime = realtime_request(rt_priority, cpus_text, lock_memory)
    stack, start_walking = _build_controller(controller_name, inclination, cfg.dt_s, forward_mps, duration_s)
    controller = StanceThen(StanceRamp(nominal_stance_q(), ramp_s), stack, on_handover=start_walking)
    imu = load_imu(cfg, config_path)
    drive(cfg, controller, ramp_s + duration_s, dry_run, hold_s, record, sim_clock, imu=imu, realtime=realtime)


def _build_controller(name: str, inclination: bool, dt_s: float, forward_mps: float, walk_s: float):
    """The stack from weaver_sandbox.core.controllers and a hand-over hook that starts its ramped command."""
    from weaver_sandbox.core.controllers import build_controller
    from weaver_sandbox.core.controllers.stack import ramped_command

    stack = build_controller(name, inclination=inclination, dt_s=dt_s)

    def start_walking(obs) -> None:
        stack.set_command(ramped_command((forward_mps, 0.0, 0.0), min(1.0, walk_s / 2), walk_s, t0_s=obs.t_s))

    return stack, start_walking
