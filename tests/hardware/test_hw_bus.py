"""The bus layer: the per-tick indirect block and the packets the adapter refuses to send."""

import pytest

from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.bus import TICK_BLOCK_BYTES
from weaver_sandbox.hardware.robot import DynamixelRobot
from weaver_sandbox.hardware.safety import SafetyStop

from support.rig import rig

pytestmark = pytest.mark.realtime  # paced by the wall clock (select with -m realtime)


def test_payload_the_sdk_would_send_unstuffed_is_refused():
    with rig() as (emu, cfg), DynamixelRobot(cfg, dry_run=True) as robot:
        with pytest.raises(SafetyStop, match="FF FF FD"):
            robot.bus.sync_write(pr.Addr.HOMING_OFFSET, 4, robot.joints.ids, [0x00FDFFFF] * 30)
        with pytest.raises(SafetyStop, match="FF FF FD"):
            robot.bus.write(11, pr.Addr.HOMING_OFFSET, pr.le_bytes(0x00FDFFFF, 4))


def test_tick_block_layout_is_compact():
    assert TICK_BLOCK_BYTES == 12  # one 12-byte indirect block per servo and tick


@pytest.fixture
def silent_port():
    """A BusPort on a pseudo-terminal nobody answers on, and the other end of it (to write replies)."""
    import os
    import tty

    from weaver_sandbox.hardware.bus import open_port

    master, slave = os.openpty()
    tty.setraw(slave)
    port = open_port(os.ttyname(slave), 1_000_000, latency_timer_ms=4.0)
    try:
        yield port, master
    finally:
        port.closePort()
        os.close(master)
        os.close(slave)


def test_a_read_waits_in_the_kernel_for_its_packet_not_in_a_loop_of_reads(silent_port):
    """Before: the SDK's receive loop read every ``read_poll_s`` (1 ms) until the packet's timeout, ~100
    reads for a 100 ms timeout, each dropping and retaking the GIL; an emulator thread in the same process
    then lost the race for the GIL for up to 1.2 s on a loaded host (2 of 168 start-ups refused). Now
    one wait in the kernel until the deadline: a handful of reads, whatever the load."""
    import time

    import dynamixel_sdk as sdk

    port, _ = silent_port
    port.min_timeout_ms = 100.0
    reads = []
    real_read = port.ser.read
    port.ser.read = lambda n: reads.append(n) or real_read(n)
    t = time.monotonic()
    _, result, _ = sdk.PacketHandler(2.0).ping(port, 11)
    waited_s = time.monotonic() - t
    assert result == sdk.COMM_RX_TIMEOUT
    assert waited_s >= 0.095  # the whole timeout was waited for
    assert len(reads) <= 5, f"{len(reads)} reads in {waited_s:.3f} s"


def test_a_read_returns_as_soon_as_its_bytes_arrive(silent_port):
    import os
    import threading
    import time

    port, master = silent_port
    port.setPacketTimeout(0)
    port.packet_timeout = 5000.0  # ms: a deadline far away
    threading.Timer(0.05, os.write, (master, b"\x01\x02\x03")).start()
    t = time.monotonic()
    got = port.readPort(3)
    assert got == b"\x01\x02\x03"
    assert time.monotonic() - t < 4.0  # woke on the bytes, not at the deadline
