"""The bus layer: the per-tick indirect block and the packets the adapter refuses to send."""

import pytest
from test_hw_rig import rig

from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.bus import TICK_BLOCK_BYTES
from weaver_sandbox.hardware.robot import DynamixelRobot
from weaver_sandbox.hardware.safety import SafetyStop

pytestmark = pytest.mark.realtime  # paced by the wall clock (select with -m realtime)


def test_payload_the_sdk_would_send_unstuffed_is_refused():
    with rig() as (emu, cfg), DynamixelRobot(cfg, dry_run=True) as robot:
        with pytest.raises(SafetyStop, match="FF FF FD"):
            robot.bus.sync_write(pr.Addr.HOMING_OFFSET, 4, robot.joints.ids, [0x00FDFFFF] * 30)
        with pytest.raises(SafetyStop, match="FF FF FD"):
            robot.bus.write(11, pr.Addr.HOMING_OFFSET, pr.le_bytes(0x00FDFFFF, 4))


def test_tick_block_layout_is_compact():
    assert TICK_BLOCK_BYTES == 12  # one 12-byte indirect block per servo and tick
