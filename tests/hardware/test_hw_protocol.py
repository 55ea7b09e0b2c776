"""Protocol 2.0 codec: CRC-16, byte stuffing, packets, two's complement and joint units.

The codec is checked against the reference value and against dynamixel-sdk's own packet code
(an independent implementation), so both sides of the emulator's pty agree byte for byte.
"""

import numpy as np
import pytest
from dynamixel_sdk import PacketHandler

from weaver_sandbox.core.dynamixel.units import RAD_PER_TICK
from weaver_sandbox.hardware import protocol as pr


class _FakePort:
    """Just enough of PortHandler for PacketHandler.txPacket / rxPacket."""

    def __init__(self, incoming: bytes = b"") -> None:
        self.is_using = False
        self.sent = b""
        self._incoming = bytearray(incoming)

    def clearPort(self):  # noqa: N802
        pass

    def writePort(self, packet):  # noqa: N802
        self.sent = bytes(packet)
        return len(packet)

    def readPort(self, length):  # noqa: N802
        out = bytes(self._incoming[:length])
        del self._incoming[:length]
        return out

    def isPacketTimeout(self):  # noqa: N802
        return True


def test_crc_of_reference_string():
    assert pr.crc16(b"123456789") == 0xFEE8


def test_crc_matches_dynamixel_sdk_on_random_data():
    ph = PacketHandler(2.0)
    rng = np.random.default_rng(3)
    for n in (0, 1, 7, 64, 300):
        data = rng.integers(0, 256, n).astype(np.uint8).tobytes()
        assert pr.crc16(data) == ph.updateCRC(0, list(data), len(data))


def test_stuffing_round_trip_and_no_header_left():
    rng = np.random.default_rng(4)
    for _ in range(500):
        body = bytes(rng.choice([0xFF, 0xFD, 0x00, 0x55], size=int(rng.integers(1, 40))).astype(np.uint8))
        stuffed = pr.stuff(body)
        assert pr.unstuff(stuffed) == body
        # after stuffing, every FF FF FD is followed by the stuffing FD
        i = stuffed.find(b"\xff\xff\xfd")
        while i >= 0:
            assert stuffed[i + 3: i + 4] == b"\xfd"
            i = stuffed.find(b"\xff\xff\xfd", i + 4)
    assert pr.stuff(b"\x03\xff\xff\xfd\x01") == b"\x03\xff\xff\xfd\xfd\x01"


def test_encode_matches_sdk_for_a_write_packet():
    ph = PacketHandler(2.0)
    port = _FakePort()
    tx = [0] * 16
    tx[4], tx[5], tx[6], tx[7] = 7, 9, 0, pr.Instruction.WRITE
    tx[8:14] = [116, 0, 0x00, 0x08, 0x00, 0x00]
    ph.txPacket(port, tx)
    assert pr.encode(7, pr.Instruction.WRITE, bytes([116, 0, 0, 8, 0, 0])) == port.sent


def test_sdk_decodes_a_stuffed_status_packet():
    # present current -1 (FF FF) followed by a position byte FD: stuffing needed inside the params
    params = bytes([0xFF, 0xFF, 0xFD, 0x07, 0x00, 0x00])
    status = pr.encode_status(12, 0, params)
    assert b"\xff\xff\xfd\xfd" in status
    rx, result = PacketHandler(2.0).rxPacket(_FakePort(status), False)
    assert result == 0
    assert bytes(rx[9:9 + len(params)]) == params


def test_parser_skips_noise_splits_and_flags_bad_crc():
    a = pr.encode(3, pr.Instruction.READ, bytes([132, 0, 4, 0]))
    b = pr.encode_status(5, 0x80, bytes([1, 2, 3]))
    bad = bytearray(pr.encode(4, pr.Instruction.PING))
    bad[-1] ^= 0xFF
    stream = b"\x00\xff\x12" + a + bytes(bad) + b
    parser = pr.PacketParser()
    packets = []
    for k in range(0, len(stream), 5):  # arrives in pieces
        packets += parser.feed(stream[k:k + 5])
    assert [(p.dxl_id, p.instruction, p.crc_ok) for p in packets] == [
        (3, pr.Instruction.READ, True), (4, pr.Instruction.PING, False), (5, pr.Instruction.STATUS, True)]
    assert packets[0].params == bytes([132, 0, 4, 0])
    assert packets[2].error == 0x80 and packets[2].params == bytes([1, 2, 3])


def test_twos_complement():
    assert pr.to_signed(0xFFFF, 16) == -1
    assert pr.to_signed(0x8000, 16) == -32768
    assert pr.to_signed(0x7FFF, 16) == 32767
    assert pr.to_signed(0xFFFFFFF0, 32) == -16
    np.testing.assert_array_equal(pr.to_signed(np.array([1, 0xFFFE]), 16), [1, -2])
    assert pr.to_unsigned(-2, 16) == 0xFFFE
    assert pr.le_bytes(-1, 2) == b"\xff\xff"
    assert pr.le_int(b"\xfe\xff", signed=True) == -2


def test_hardware_error_decoding():
    bits = pr.HardwareError.OVERLOAD | pr.HardwareError.OVERHEATING
    assert pr.decode_hardware_error(int(bits)) == ["overheating", "overload"]
    assert pr.decode_hardware_error(0) == []
    assert pr.decode_hardware_error(0b10) == ["unknown bit 1"]


@pytest.mark.parametrize("direction, offset", [(1, 0), (-1, 0), (1, 37), (-1, -120)])
def test_joint_angle_tick_round_trip(direction, offset):
    q = np.linspace(-2.5, 2.5, 41)
    ticks = pr.rad_to_ticks(q, direction, offset)
    back = pr.ticks_to_rad(ticks, direction, offset)
    assert np.abs(back - q).max() <= RAD_PER_TICK / 2 + 1e-12
    assert pr.rad_to_ticks(0.0, direction, offset) == 2048 + offset
    assert np.sign(pr.rad_to_ticks(0.5, direction, offset) - 2048 - offset) == direction


def test_sdk_sends_unstuffed_packets_which_the_adapter_must_never_produce():
    """dynamixel-sdk 4.1's txPacket ignores addStuffing's result: FF FF FD in the params goes out as is.
    This is why the backend refuses to send any payload containing FF FF FD (safety.contains_unstuffed_header)."""
    ph, port = PacketHandler(2.0), _FakePort()
    params = [20, 0, 0xFF, 0xFF, 0xFD, 0x00]  # homing offset 0x00FDFFFF
    tx = [0] * 20
    tx[4], tx[5], tx[6], tx[7] = 1, len(params) + 3, 0, pr.Instruction.WRITE
    tx[8:8 + len(params)] = params
    ph.txPacket(port, tx)
    sent_stuffed = port.sent == pr.encode(1, pr.Instruction.WRITE, bytes(params))
    if not sent_stuffed:  # the SDK behaviour this guard exists for
        assert b"\xff\xff\xfd\x00" in port.sent[7:-2]
    assert pr.encode(1, pr.Instruction.WRITE, bytes(params)).count(b"\xff\xff\xfd\xfd") == 1
