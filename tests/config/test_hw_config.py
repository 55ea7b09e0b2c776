"""Hardware config: defaults from robot.py, the template file, and one clear message per bad file."""

import numpy as np
import pytest

from weaver_sandbox.config.hardware import load_hardware_config
from weaver_sandbox.core.robot import WEAVER
from weaver_sandbox.hardware.config import (
    DEFAULT_CONFIG_PATH,
    HardwareConfig,
    HardwareConfigError,
)


def _write(tmp_path, text):
    p = tmp_path / "hw.yaml"
    p.write_text(text, encoding="utf-8")
    return p


def test_defaults_follow_the_robot_model():
    cfg = load_hardware_config()
    assert cfg.id_array().shape == (6, 5) and len(set(cfg.id_array().ravel())) == 30
    assert cfg.id_array()[1, 3] == 24  # middle_left tibia
    np.testing.assert_allclose(cfg.k_c_array()[0], WEAVER.k_c_nm_per_a)
    lo, hi = cfg.joint_limits_rad()
    np.testing.assert_allclose(lo[0], WEAVER.joint_lower_rad)
    np.testing.assert_allclose(hi[5], WEAVER.joint_upper_rad)
    assert list(cfg.model_number_array()[0]) == [311, 321, 321, 311, 311]
    assert cfg.dt_s == pytest.approx(1.0 / WEAVER.servo_bus_rate_hz)


def test_template_file_equals_the_defaults():
    t, d = load_hardware_config(DEFAULT_CONFIG_PATH), HardwareConfig()
    np.testing.assert_array_equal(t.id_array(), d.id_array())
    np.testing.assert_allclose(t.k_c_array(), d.k_c_array(), atol=1e-4)
    np.testing.assert_allclose(np.degrees(t.joint_limits_rad()), np.degrees(d.joint_limits_rad()), atol=0.01)
    same = ("port", "baud_rate", "latency_timer_ms", "control_rate_hz", "return_delay_us", "max_goal_step_deg",
            "imu", "safe_state", "comm_retries", "comm_failure_window_s", "temperature_limits_c", "voltage_limits_v",
            "bus_watchdog_ms", "joint_servos")
    for key in same:
        assert getattr(t, key) == getattr(d, key), key


def test_overrides_and_joint_edit(tmp_path):
    text = ("baud_rate: 57600\nlegs:\n" + "".join(
        f"  {leg}:\n" + "".join(f"    {j}: {{id: {10 * (i + 1) + k + 1}, direction: {-1 if k == 2 else 1}}}\n"
                                for k, j in enumerate(("coxa", "coxa_t", "femur", "tibia", "tarsus")))
        for i, leg in enumerate(("front_left", "middle_left", "rear_left", "front_right", "middle_right",
                                 "rear_right"))))
    cfg = load_hardware_config(_write(tmp_path, text), port="/dev/ttyACM3")
    assert cfg.port == "/dev/ttyACM3" and cfg.baud_rate == 57600
    assert (cfg.direction_array()[:, 2] == -1).all() and (cfg.direction_array()[:, 0] == 1).all()
    assert cfg.joint_name(33) == "rear_left.femur"


@pytest.mark.parametrize("text, key, problem", [
    ("bogus: 1\n", "bogus", "unknown key"),
    ("baud_rate: 12345\n", "baud_rate", "must be one of 57600"),
    ("max_goal_step_deg: -1\n", "max_goal_step_deg", "must be > 0"),
    ("safe_state: relax\n", "safe_state", "'hold' or 'torque_off'"),
    ("bus_watchdog_ms: 30\n", "bus_watchdog_ms", "multiple of 20"),
    ("bus_watchdog_ms: 40\n", "bus_watchdog_ms", "three control periods"),
    ("temperature_limits_c: [80, 70]\n", "temperature_limits_c", "below the second"),
    ("joint_limits_deg: {coxa: [10, -10], coxa_t: [-1, 1], femur: [-1, 1], tibia: [-1, 1], tarsus: [-1, 1]}\n",
     "joint_limits_deg", "lower < upper"),
    ("legs: {front_left: {}}\n", "legs", "needs exactly the legs"),
    ("imu: {plugin: nocolon}\n", "imu.plugin", "module:Class"),
    ("servo_types: {MX-64: {model_number: 311, k_c_nm_per_a: 1.4}}\n", "joint_servos", "MX-106"),
])
def test_bad_config_names_file_key_and_problem(tmp_path, text, key, problem):
    path = _write(tmp_path, text)
    with pytest.raises(HardwareConfigError) as err:
        load_hardware_config(path)
    msg = str(err.value)
    assert msg.startswith(str(path)) and key in msg and problem in msg
    assert "\n" not in msg


def test_duplicate_ids_rejected(tmp_path):
    text = DEFAULT_CONFIG_PATH.read_text().replace("{id: 12,", "{id: 11,")
    with pytest.raises(HardwareConfigError, match=r"IDs used twice: \[11\]"):
        load_hardware_config(_write(tmp_path, text))


def test_zero_offset_that_pushes_limits_out_of_range(tmp_path):
    text = DEFAULT_CONFIG_PATH.read_text().replace("{id: 14, direction: 1, zero_offset_ticks: 0}",
                                                   "{id: 14, direction: 1, zero_offset_ticks: -1000}")
    with pytest.raises(HardwareConfigError, match=r"legs.front_left.tibia: joint limits map to ticks"):
        load_hardware_config(_write(tmp_path, text))


def test_unreadable_and_invalid_yaml(tmp_path):
    with pytest.raises(HardwareConfigError, match="no such file"):
        load_hardware_config(tmp_path / "missing.yaml")
    with pytest.raises(HardwareConfigError, match="YAML syntax error"):
        load_hardware_config(_write(tmp_path, "port: [unclosed\n"))
    with pytest.raises(HardwareConfigError, match="mapping"):
        load_hardware_config(_write(tmp_path, "- a\n- b\n"))
