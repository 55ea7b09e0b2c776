"""One-shot bus commands behind ``weaver hardware ping`` / ``torque-off`` / ``reboot``."""

from __future__ import annotations

import dynamixel_sdk as sdk

from weaver_sandbox.hardware.bus import Bus, open_port
from weaver_sandbox.hardware.config import HardwareConfig
from weaver_sandbox.hardware.protocol import Addr
from weaver_sandbox.hardware.robot import DynamixelRobot
from weaver_sandbox.hardware.startup import ServoProbe


def _open_bus(config: HardwareConfig) -> Bus:
    return Bus(open_port(config.port, config.baud_rate, config.latency_timer_ms), config.comm_retries)


def reboot_servos(config: HardwareConfig, ids: list[int] | None = None) -> list[int]:
    """REBOOT the given (default: all configured) servos to clear hardware errors; returns the ones that answered.

    Torque is off after a reboot.
    """
    bus = _open_bus(config)
    try:
        targets = ids if ids is not None else [int(i) for i in config.id_array().ravel()]
        return [i for i in targets if bus.call(bus.packets.reboot, bus.port, i)[0] == sdk.COMM_SUCCESS]
    finally:
        bus.close()


def torque_off_servos(config: HardwareConfig) -> list[int]:
    """Switch torque off on every configured servo with verified writes; returns the IDs that did not confirm."""
    bus = _open_bus(config)
    failed = []
    try:
        for dxl_id in (int(i) for i in config.id_array().ravel()):
            write = bus.packets.write1ByteTxRx
            ok = any(bus.call(write, bus.port, dxl_id, Addr.TORQUE_ENABLE, 0)[0] == sdk.COMM_SUCCESS
                     for _ in range(1 + config.comm_retries))
            if not ok:
                failed.append(dxl_id)
    finally:
        bus.close()
    return failed


def probe_bus(config: HardwareConfig) -> list[ServoProbe]:
    """Open the port, ping and read every configured servo, close; changes nothing on the servos (nor
    starts the IMU plug-in: a probe reads only the bus)."""
    robot = DynamixelRobot(config.model_copy(update={"imu": None}), dry_run=True)
    bus = robot.open_port()
    try:
        with bus.patient(3):
            return robot.probe()
    finally:
        robot.shutdown_port(torque_off=False)
