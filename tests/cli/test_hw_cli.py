"""``weaver hardware`` against the emulator: ping table, stand, run, dry run, emulate, exit codes."""

import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.config.hardware import load_hardware_config
from weaver_sandbox.core.kinematics import nominal_stance_q
from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.emulator.faults import Fault, FaultKind
from weaver_sandbox.hardware.emulator.server import ServoBusEmulator
from weaver_sandbox.hardware.tools import probe_bus

from support.rig import BASE

pytestmark = pytest.mark.realtime  # paced by the wall clock (select with -m realtime)


@pytest.fixture
def emu():
    with ServoBusEmulator.from_config(BASE, initial_q_rad=np.full((6, 5), 0.1)) as e:
        yield e


@pytest.fixture
def fast_config(tmp_path):
    path = tmp_path / "fast.yaml"
    # a 2 s comm window: a loaded host starves the in-process emulator for longer than 0.5 s (load average 19)
    path.write_text("latency_timer_ms: 8\ncontrol_rate_hz: 100\nbus_watchdog_ms: 500\ncomm_failure_window_s: 2.0\n",
                    encoding="utf-8")
    return str(path)


def invoke(*args):
    return CliRunner().invoke(main, ["hardware", *args], catch_exceptions=False)


def test_ping_prints_a_row_per_servo(emu, fast_config):
    res = invoke("ping", "--port", emu.port, "--config", fast_config)
    assert res.exit_code == 0, res.output
    rows = [line for line in res.output.splitlines() if "_left." in line or "_right." in line]
    assert len(rows) == 30
    assert "front_left.coxa_t" in rows[1] and "MX-106 (321)" in rows[1] and "5.7" in rows[1] and "14.8" in rows[1]
    assert "30 of 30 servos ok" in res.output


def test_ping_reports_problems_with_exit_1(emu, fast_config):
    emu.inject(Fault(FaultKind.MISSING, 53))
    emu.inject(Fault(FaultKind.HW_ERROR, 61, float(pr.HardwareError.OVERHEATING)))
    res = invoke("ping", "--port", emu.port, "--config", fast_config)
    assert res.exit_code == 1
    assert "no answer to PING" in res.output and "hardware error: overheating" in res.output
    assert "28 of 30 servos ok" in res.output


def test_bad_config_exits_2_naming_file_and_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("baud_rate: 1000000\nwatchdog: 5\n", encoding="utf-8")
    res = CliRunner().invoke(main, ["hardware", "ping", "--config", str(bad)])
    assert res.exit_code == 2
    assert f"{bad}: watchdog: unknown key" in res.output and "Traceback" not in res.output


def test_missing_port_is_a_refused_start_not_a_traceback(tmp_path):
    res = CliRunner().invoke(main, ["hardware", "ping", "--port", str(tmp_path / "no_tty")])
    assert res.exit_code == 1 and "cannot open" in res.output


def test_stand_dry_run_sends_nothing(emu, fast_config):
    res = invoke("stand", "--port", emu.port, "--config", fast_config, "--duration", "0.5", "--dry-run")
    assert res.exit_code == 0, res.output
    assert "goal_ticks" in res.output and "dry run done" in res.output
    assert not emu.goal_log() and not any(s.torque_enabled for s in emu.snapshot().values())


def test_stand_reaches_the_stance_then_torque_off(emu, fast_config):
    res = invoke("stand", "--port", emu.port, "--config", fast_config, "--duration", "1.5", "--ramp-s", "1.0")
    assert res.exit_code == 0, res.output
    assert "torque off confirmed by all 30 servos" in res.output and "ticks at" in res.output
    snap = emu.snapshot()
    ticks = np.array([snap[int(i)].present_ticks for i in BASE.id_array().ravel()]).reshape(6, 5)
    q = pr.ticks_to_rad(ticks, BASE.direction_array(), BASE.zero_offset_array())
    np.testing.assert_allclose(q, nominal_stance_q(), atol=np.radians(1.5))
    assert not any(s.torque_enabled for s in snap.values())


def test_run_impedance_inclination_records_and_follows(emu, fast_config, tmp_path):
    rec = tmp_path / "run.npz"
    res = invoke("run", "--controller", "impedance", "--inclination", "--port", emu.port, "--config", fast_config,
                 "--ramp-s", "1.0", "--duration", "2.0", "--forward-mps", "0.05", "--record", str(rec))
    assert res.exit_code == 0, res.output
    data = np.load(rec)
    # 300 ticks on an idle machine, 85 measured at load average 11
    assert data["q_rad"].shape[0] >= 45 and data["q_goal_rad"].shape[1:] == (6, 5)
    walking = data["t_s"] > data["t_s"][0] + 1.5
    assert np.degrees(np.ptp(data["q_goal_rad"][walking], axis=0)).max() > 10.0  # the legs swing
    t, goal, present = data["t_s"][walking], data["q_goal_rad"][walking], data["q_rad"][walking]
    # the emulated servos follow: present(t) matches goal(t - d) for a loop lag d of up to 150 ms; in time,
    # not ticks, and the 95th percentile, so that a loaded machine's irregular ticks do not fail it
    flat_goal = goal.reshape(len(t), -1)

    def lag_error(d_s):
        shifted = np.stack([np.interp(t - d_s, t, flat_goal[:, k]) for k in range(30)], axis=1)
        return np.percentile(np.abs(shifted - present.reshape(len(t), -1))[t > t[0] + d_s], 95)

    assert min(lag_error(d) for d in np.arange(0.0, 0.151, 0.01)) < np.radians(6.0)
    assert all(g.accepted for g in emu.goal_log())


def test_run_unknown_controller_exits_2(emu, fast_config):
    res = CliRunner().invoke(main, ["hardware", "run", "--controller", "nope", "--port", emu.port,
                                    "--config", fast_config])
    assert res.exit_code == 2 and "unknown controller plug-in 'nope'" in res.output


def test_safety_stop_exits_1_with_the_decoded_reason(emu, fast_config):
    def inject_once_running():  # not by time: start-up may take long on a loaded machine
        end = time.monotonic() + 30
        while time.monotonic() < end and not all(x.torque_enabled for x in emu.snapshot().values()):
            time.sleep(0.02)
        time.sleep(0.3)
        emu.inject(Fault(FaultKind.HW_ERROR, 33, float(pr.HardwareError.OVERLOAD)))

    threading.Thread(target=inject_once_running, daemon=True).start()
    res = CliRunner().invoke(main, ["hardware", "stand", "--port", emu.port, "--config", fast_config,
                                    "--duration", "30", "--hold-s", "0.2"])
    assert res.exit_code == 1
    assert "safety stop" in res.output and "rear_left.femur: hardware error overload" in res.output
    assert not any(s.torque_enabled for s in emu.snapshot().values())


def test_torque_off_and_reboot_commands(emu, fast_config):
    emu.inject(Fault(FaultKind.HW_ERROR, 11, float(pr.HardwareError.OVERLOAD)))
    time.sleep(0.03)
    emu.clear_faults()
    res = invoke("reboot", "--port", emu.port, "--config", fast_config, "--id", "11")
    assert res.exit_code == 0 and "rebooted 1 servo(s): [11]" in res.output
    assert emu.snapshot()[11].hardware_error == 0
    res = invoke("torque-off", "--port", emu.port, "--config", fast_config)
    assert res.exit_code == 0 and "torque off on all servos" in res.output


def test_emulate_command_serves_a_pty_until_its_duration():
    cmd = [sys.executable, "-c", "from weaver_sandbox.cli import main; main()",
           "hardware", "emulate", "--duration", "8", "--fault", "missing:65"]  # 8 s: a loaded host probes slowly
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    try:
        first = proc.stdout.readline()
        port = first.split(" on ")[-1].strip()
        assert port.startswith("/dev/"), first
        probes = probe_bus(load_hardware_config(port=port, latency_timer_ms=8))
        assert [p.dxl_id for p in probes if p.problem] == [65]
        assert proc.wait(timeout=30) == 0
    finally:
        proc.kill()


def test_emulate_rejects_a_bad_fault_spec():
    res = CliRunner().invoke(main, ["hardware", "emulate", "--fault", "melt:11", "--duration", "0"])
    assert res.exit_code == 2 and "--fault" in res.output and "unknown kind 'melt'" in res.output
