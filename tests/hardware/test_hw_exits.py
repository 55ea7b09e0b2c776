"""Issue 16, items 1-5: every exit path of a hardware run ends in a torque-off attempt and an honest report.

Against the emulator, whose behaviour follows the ROBOTIS e-manual (MX-64/106 Protocol 2.0): port
loss, SIGINT / SIGTERM / SIGHUP, an expired bus watchdog, servos refused before torque on, messages.
The CLI runs in a subprocess (signals), the emulator in this process; the tests wait for states
(torque on, exit) with generous timeouts, never for exact times, so a loaded machine only slows them.
"""

import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.hardware.emulator.faults import Fault, FaultKind
from weaver_sandbox.hardware.emulator.server import ServoBusEmulator
from weaver_sandbox.hardware.loop import StanceRamp, run_loop
from weaver_sandbox.hardware.robot import DynamixelRobot
from weaver_sandbox.hardware.safety import StartRefused

from support.rig import BASE, rig

pytestmark = pytest.mark.realtime  # paced by the wall clock (select with -m realtime)


def _config_file(tmp_path, watchdog_ms=300):
    path = tmp_path / "cfg.yaml"
    path.write_text(f"latency_timer_ms: 8\ncontrol_rate_hz: 50\nbus_watchdog_ms: {watchdog_ms}\n"
                    "comm_failure_window_s: 0.5\n", encoding="utf-8")
    return str(path)


def _wait(predicate, timeout_s=30.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def _all_torque(emu, on=True):
    return all(s.torque_enabled == on for s in emu.snapshot().values())


def _stand_subprocess(emu, config, duration="60"):
    cmd = [sys.executable, "-c", "from weaver_sandbox.cli import main; main()", "hardware", "stand",
           "--port", emu.port, "--config", config, "--duration", duration, "--ramp-s", "1", "--hold-s", "0"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_signal_stops_with_torque_off_confirmed_and_128_plus_signum(tmp_path, sig):
    config = _config_file(tmp_path)
    with ServoBusEmulator.from_config(BASE, initial_q_rad=np.full((6, 5), 0.1)) as emu:
        proc = _stand_subprocess(emu, config)
        try:
            assert _wait(lambda: _all_torque(emu)), "the run never enabled torque"
            time.sleep(0.3)
            proc.send_signal(sig)
            out, _ = proc.communicate(timeout=30)
        finally:
            proc.kill()
        assert _wait(lambda: _all_torque(emu, on=False), 5.0)
    assert proc.returncode == 128 + sig, out
    assert "torque off confirmed by all 30 servos" in out and "Traceback" not in out


def test_stalled_host_expires_the_watchdog_and_the_run_fails(tmp_path):
    """Item 3: a 1 s pause (SIGSTOP) of the adapter expires every watchdog; the run must not end 'finished'."""
    config = _config_file(tmp_path, watchdog_ms=300)
    with ServoBusEmulator.from_config(BASE, initial_q_rad=np.full((6, 5), 0.1)) as emu:
        proc = _stand_subprocess(emu, config)
        try:
            assert _wait(lambda: _all_torque(emu))
            proc.send_signal(signal.SIGSTOP)
            assert _wait(lambda: all(s.watchdog_expired for s in emu.snapshot().values()), 10.0)
            assert _all_torque(emu)  # e-manual: torque stays on after a watchdog error
            proc.send_signal(signal.SIGCONT)
            out, _ = proc.communicate(timeout=30)
        finally:
            proc.kill()
        assert _all_torque(emu, on=False)
    assert proc.returncode == 1, out
    assert "bus watchdog expired" in out and "torque off confirmed by all 30 servos" in out


def test_port_loss_mid_run_is_a_stop_not_a_traceback():
    """Item 1: the emulator dies mid-run (the pty returns EIO): bounded stop, close() does not raise,
    the torque-off attempt is reported as not confirmed."""
    with rig() as (emu, cfg):
        robot = DynamixelRobot(cfg).open()
        threading.Timer(0.5, emu.stop).start()
        result = run_loop(robot, StanceRamp(robot.read().q_rad, 1.0), duration_s=10.0)
        robot.close()
    assert result.stop_reason is not None and "serial port lost" in result.stop_reason
    report = robot.torque_report
    assert report is not None and not report.complete and len(report.unconfirmed) == 30
    assert "NOT confirmed" in report.summary() and "port lost" in report.reason


def test_port_error_then_reopened_port_gets_its_torque_off():
    """Item 1: a serial error (EIO) on a port that can be opened again (adapter re-enumerated under the
    same name): the stop reopens it and every servo confirms torque off."""
    with rig() as (emu, cfg):
        robot = DynamixelRobot(cfg).open()
        robot.read()

        def eio(*_):
            raise OSError(5, "Input/output error")

        robot.bus.port.writePort = eio
        result = run_loop(robot, StanceRamp(robot.last_goal_rad, 1.0), duration_s=5.0)
        robot.close()
        assert _all_torque(emu, on=False)
    assert "Input/output error" in result.stop_reason
    assert robot.torque_report.complete and len(robot.torque_report.confirmed) == 30


def test_cli_port_loss_exits_1_and_says_torque_off_was_not_confirmed(tmp_path):
    emu = ServoBusEmulator.from_config(BASE, initial_q_rad=np.full((6, 5), 0.1)).start()
    threading.Timer(2.0, emu.stop).start()
    res = CliRunner().invoke(main, ["hardware", "stand", "--port", emu.port, "--config", _config_file(tmp_path),
                                    "--duration", "30", "--hold-s", "0"])
    emu.stop()
    assert res.exit_code == 1, res.output
    assert "serial port lost" in res.output and "torque off NOT confirmed by 30 of 30 servos" in res.output
    assert "torque off confirmed" not in res.output and "Traceback" not in res.output


@pytest.mark.parametrize("fault, problem", [
    (Fault(FaultKind.OVERHEAT, 13, 78.0), "78 C above the stop limit 75 C"),  # above ours, below the firmware's 80
    (Fault(FaultKind.OVERHEAT, 13, 82.0), "hardware error: overheating"),  # the firmware's limit too
    (Fault(FaultKind.VOLTAGE, 13, 12.0), "input 12.0 V outside [12.8, 16.8] V"),
])
def test_hot_low_voltage_or_faulted_servo_is_refused_before_torque(fault, problem, tmp_path):
    """Item 4: refused before any torque write; ``ping`` names it and exits 1."""
    with rig() as (emu, cfg):
        emu.inject(fault)
        with pytest.raises(StartRefused, match=r"id 13 \(front_left.femur\): " + problem.replace("[", r"\[")
                           .replace("]", r"\]").replace(".", r"\.")):
            DynamixelRobot(cfg).open()
        assert not emu.goal_log() and _all_torque(emu, on=False)
        res = CliRunner().invoke(main, ["hardware", "ping", "--port", emu.port, "--config", _config_file(tmp_path)])
    assert res.exit_code == 1 and problem in res.output and "29 of 30 servos ok" in res.output


def test_ping_tells_a_corrupt_reply_from_no_reply(tmp_path):
    """Item 5: a reply with a bad CRC is not 'no answer'."""
    with rig() as (emu, cfg):
        emu.inject(Fault(FaultKind.CORRUPT_CRC, 53))
        emu.inject(Fault(FaultKind.MISSING, 54))
        res = CliRunner().invoke(main, ["hardware", "ping", "--port", emu.port, "--config", _config_file(tmp_path)])
    rows = {line.split()[0]: line for line in res.output.splitlines() if line.split() and line.split()[0].isdigit()}
    assert res.exit_code == 1
    assert "corrupt reply to PING" in rows["53"] and "no answer to PING" in rows["54"]
