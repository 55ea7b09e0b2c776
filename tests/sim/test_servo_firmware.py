"""Firmware protections of the servo bank: overheating and overload shutdown, REBOOT, settings."""

import numpy as np
import pytest

from weaver_sandbox.core.dynamixel.datasheet import MX64, MX106
from weaver_sandbox.sim.servo_firmware import (
    OVERHEATING_ERROR,
    OVERLOAD_ERROR,
    SHUTDOWN_DEFAULT,
    FirmwareSettings,
)
from weaver_sandbox.sim.servo_model import SLOW_PERIOD_S, ServoBank


def run(bank, seconds, dt=1e-3):
    """Hold still at q = 0 for ``seconds``."""
    for _ in range(int(round(seconds / dt))):
        bank.torque(np.zeros(bank.n), np.zeros(bank.n), dt)


def stalled(bank, seconds, dt=1e-3):
    """Goal far ahead against a locked output (q = qdot = 0)."""
    bank.reset(np.zeros(bank.n))
    bank.set_goal(np.full(bank.n, 1.0))
    run(bank, seconds, dt)


def test_defaults_are_the_e_manual_ones():
    s = FirmwareSettings()
    assert s.temperature_limit_c == 80.0 and s.shutdown == SHUTDOWN_DEFAULT == 0x34
    with pytest.raises(ValueError, match="temperature_limit_c"):
        FirmwareSettings(temperature_limit_c=120.0)
    with pytest.raises(ValueError, match="overload_time_s"):
        FirmwareSettings(overload_time_s=0.0)


def test_overload_shuts_down_after_the_saturation_time_and_reboot_restores():
    bank = ServoBank([MX64, MX106], firmware=FirmwareSettings(overload_time_s=0.5))
    stalled(bank, 0.45)
    assert np.all(bank.torque_enabled) and np.all(bank.hardware_error_status == 0)
    stalled(bank, 0.6)
    assert not np.any(bank.torque_enabled)
    np.testing.assert_array_equal(bank.hardware_error_status, OVERLOAD_ERROR)
    np.testing.assert_allclose(bank.shutdown_time_s, 0.5, atol=SLOW_PERIOD_S + 1e-9)  # checked every 10 ms
    assert np.all(bank.motor_current_a == 0.0) and np.all(bank.duty == 0.0)
    bank.enable_torque()  # refused while the error is latched
    assert not np.any(bank.torque_enabled)
    bank.reboot()
    assert np.all(bank.hardware_error_status == 0) and not np.any(bank.torque_enabled)
    bank.enable_torque()
    assert np.all(bank.torque_enabled)


def test_overload_not_in_shutdown_sets_no_torque_off():
    bank = ServoBank([MX64], firmware=FirmwareSettings(overload_time_s=0.2, shutdown=OVERHEATING_ERROR))
    stalled(bank, 0.5)
    assert bank.torque_enabled[0] and bank.hardware_error_status[0] == OVERLOAD_ERROR
    bank.set_goal(np.zeros(1))  # no longer saturated: a bit outside Shutdown follows the condition
    run(bank, 0.05)
    assert bank.hardware_error_status[0] == 0


def test_overheating_trips_at_the_temperature_limit():
    bank = ServoBank([MX64, MX64], firmware=FirmwareSettings(temperature_limit_c=60.0))
    bank.reset(np.zeros(2))
    bank.thermal.housing_c[:] = [60.4, 60.6]  # reported as 60 and 61 C
    run(bank, SLOW_PERIOD_S)
    np.testing.assert_array_equal(bank.present_temperature_c(), [60.0, 61.0])
    np.testing.assert_array_equal(bank.torque_enabled, [True, False])
    np.testing.assert_array_equal(bank.hardware_error_status, [0, OVERHEATING_ERROR])
    bank.reboot(np.array([False, True]))
    bank.enable_torque()
    run(bank, SLOW_PERIOD_S)  # still hot: trips again
    np.testing.assert_array_equal(bank.torque_enabled, [True, False])


def test_stall_heats_the_winding_and_shuts_down_by_overload_first():
    bank = ServoBank([MX64])
    stalled(bank, 3.5)
    assert bank.hardware_error_status[0] == OVERLOAD_ERROR
    assert bank.shutdown_time_s[0] == pytest.approx(3.0, abs=SLOW_PERIOD_S + 1e-9)
    assert bank.winding_temperature_c[0] > 40.0  # ~ 94 W of copper loss for 3 s
