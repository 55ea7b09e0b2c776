"""The servo emulator over a real pty, spoken to by dynamixel-sdk: instructions, control table, the
position loop, the bus watchdog and every injected fault."""

import time

import dynamixel_sdk as sdk
import numpy as np
import pytest

from weaver_sandbox.config.hardware import load_hardware_config
from weaver_sandbox.core.dynamixel.identified import AMBIENT_C
from weaver_sandbox.hardware import protocol as pr
from weaver_sandbox.hardware.bus import BusPort
from weaver_sandbox.hardware.emulator.faults import Fault, FaultKind, parse_fault
from weaver_sandbox.hardware.emulator.server import ServoBusEmulator
from weaver_sandbox.hardware.protocol import Addr, StatusError

pytestmark = pytest.mark.realtime  # paced by the wall clock (select with -m realtime)

CFG = load_hardware_config()
IDS = [int(i) for i in CFG.id_array().ravel()]


@pytest.fixture
def bus():
    """(emulator, port, packet handler); return delay 0 on every servo for speed."""
    with ServoBusEmulator.from_config(CFG, initial_q_rad=np.full((6, 5), 0.2)) as emu:
        port = BusPort(emu.port, latency_timer_ms=16.0)  # the SDK default: robust on a busy machine
        assert port.openPort()
        ph = sdk.PacketHandler(2.0)
        for i in IDS:
            assert ph.write1ByteTxRx(port, i, Addr.RETURN_DELAY_TIME, 0) == (0, 0)
        yield emu, port, ph
        port.closePort()


def test_ping_finds_all_30_servos_with_their_models(bus):
    emu, port, ph = bus
    models = {}
    for i in IDS:
        model, result, error = ph.ping(port, i)
        assert result == sdk.COMM_SUCCESS and error == 0
        models[i] = model
    assert [models[i] for i in IDS[:5]] == [311, 321, 321, 311, 311]
    assert sorted(set(models.values())) == [311, 321]
    assert ph.ping(port, 99)[1] == sdk.COMM_RX_TIMEOUT


def test_read_write_access_rules(bus):
    emu, port, ph = bus
    pos, result, _ = ph.read4ByteTxRx(port, 11, Addr.PRESENT_POSITION)
    assert result == 0 and pos == pr.rad_to_ticks(0.2, 1, 0)
    assert ph.read2ByteTxRx(port, 11, Addr.PRESENT_INPUT_VOLTAGE)[0] == 148
    assert ph.write1ByteTxRx(port, 11, Addr.TORQUE_ENABLE, 1) == (0, 0)
    # EEPROM with torque on, and a read-only item: access error, nothing changed
    assert ph.write1ByteTxRx(port, 11, Addr.RETURN_DELAY_TIME, 10)[1] == 7
    assert ph.write4ByteTxRx(port, 11, Addr.PRESENT_POSITION, 5)[1] == 7
    assert ph.read1ByteTxRx(port, 11, Addr.RETURN_DELAY_TIME)[0] == 0
    # a goal outside Min/Max Position Limit is refused with a data limit error
    assert ph.write1ByteTxRx(port, 12, Addr.TORQUE_ENABLE, 0) == (0, 0)
    assert ph.write4ByteTxRx(port, 12, Addr.MAX_POSITION_LIMIT, 3000) == (0, 0)
    assert ph.write4ByteTxRx(port, 12, Addr.GOAL_POSITION, 3500)[1] == 6
    assert ph.read4ByteTxRx(port, 12, Addr.GOAL_POSITION)[0] == 2048
    log = emu.goal_log()
    assert (log[-1].dxl_id, log[-1].ticks, log[-1].accepted) == (12, 3500, False)


def test_indirect_sync_read_bulk_read_and_sync_write(bus):
    emu, port, ph = bus
    for i in IDS[:3]:
        mapping = [b for a in (Addr.PRESENT_TEMPERATURE, Addr.PRESENT_POSITION, Addr.PRESENT_POSITION + 1)
                   for b in pr.le_bytes(a, 2)]
        assert ph.writeTxRx(port, i, Addr.INDIRECT_ADDRESS_1, len(mapping), mapping) == (0, 0)
    reader = sdk.GroupSyncRead(port, ph, Addr.INDIRECT_DATA_1, 3)
    for i in IDS[:3]:
        reader.addParam(i)
    assert reader.txRxPacket() == sdk.COMM_SUCCESS
    assert reader.getData(12, Addr.INDIRECT_DATA_1, 1) == AMBIENT_C  # present temperature at power-up
    assert reader.getData(12, Addr.INDIRECT_DATA_1 + 1, 2) == pr.rad_to_ticks(0.2, 1, 0)
    bulk = sdk.GroupBulkRead(port, ph)
    bulk.addParam(13, Addr.MODEL_NUMBER, 2)
    bulk.addParam(14, Addr.PRESENT_TEMPERATURE, 1)
    assert bulk.txRxPacket() == sdk.COMM_SUCCESS
    assert bulk.getData(13, Addr.MODEL_NUMBER, 2) == 321 and bulk.getData(14, Addr.PRESENT_TEMPERATURE, 1) == AMBIENT_C
    writer = sdk.GroupSyncWrite(port, ph, Addr.GOAL_POSITION, 4)
    for i in IDS:
        writer.addParam(i, list(pr.le_bytes(2100, 4)))
    assert writer.txPacket() == sdk.COMM_SUCCESS
    time.sleep(0.02)
    assert all(s.goal_ticks == 2100 for s in emu.snapshot().values())


def test_position_loop_follows_goal_with_signed_current(bus):
    emu, port, ph = bus
    start = pr.rad_to_ticks(0.2, 1, 0)
    assert ph.write4ByteTxRx(port, 21, Addr.GOAL_POSITION, start - 300) == (0, 0)
    assert ph.write1ByteTxRx(port, 21, Addr.TORQUE_ENABLE, 1) == (0, 0)
    time.sleep(0.02)
    current, result, _ = ph.read2ByteTxRx(port, 21, Addr.PRESENT_CURRENT)
    assert result == 0 and pr.to_signed(current, 16) < -100  # moving to smaller ticks: negative current
    time.sleep(0.4)
    pos = pr.to_signed(ph.read4ByteTxRx(port, 21, Addr.PRESENT_POSITION)[0], 32)
    assert abs(pos - (start - 300)) <= 2
    assert abs(pr.to_signed(ph.read2ByteTxRx(port, 21, Addr.PRESENT_CURRENT)[0], 16)) < 20


def test_torque_enable_without_goal_write_jumps_to_the_stale_goal(bus):
    """The emulator makes the start-up jump visible: Goal Position powers up at 2048, not at present."""
    emu, port, ph = bus
    assert ph.write1ByteTxRx(port, 22, Addr.TORQUE_ENABLE, 1) == (0, 0)
    time.sleep(0.3)
    assert abs(emu.snapshot()[22].present_ticks - 2048) <= 2


def test_bus_watchdog_follows_the_e_manual(bus):
    """e-manual, Bus Watchdog(98): on expiry torque stays on, the servo stops, the item reads -1, goal
    writes get a Range Error; writing 0 clears the error, then a period re-arms it."""
    emu, port, ph = bus
    assert ph.write1ByteTxRx(port, 23, Addr.BUS_WATCHDOG, 8) == (0, 0)  # 160 ms
    assert ph.write1ByteTxRx(port, 23, Addr.TORQUE_ENABLE, 1) == (0, 0)
    assert ph.write4ByteTxRx(port, 23, Addr.GOAL_POSITION, 3800) == (0, 0)  # ~1.7 rad away: still moving
    for _ in range(5):  # traffic every 20 ms keeps it alive
        time.sleep(0.02)
        assert ph.read1ByteTxRx(port, 23, Addr.BUS_WATCHDOG)[0] == 8
    time.sleep(0.4)
    assert ph.read1ByteTxRx(port, 23, Addr.TORQUE_ENABLE)[0] == 1  # torque stays on
    assert ph.read1ByteTxRx(port, 23, Addr.BUS_WATCHDOG)[0] == 0xFF
    stopped = emu.snapshot()[23]
    assert stopped.goal_ticks == stopped.present_ticks < 3700  # stopped where it was
    assert ph.write4ByteTxRx(port, 23, Addr.GOAL_POSITION, 2100)[1] == StatusError.DATA_RANGE
    assert ph.write1ByteTxRx(port, 23, Addr.BUS_WATCHDOG, 8)[1] == StatusError.DATA_RANGE  # 0 first
    assert ph.write1ByteTxRx(port, 23, Addr.BUS_WATCHDOG, 0) == (0, 0)
    assert ph.write1ByteTxRx(port, 23, Addr.BUS_WATCHDOG, 8) == (0, 0)
    assert ph.write4ByteTxRx(port, 23, Addr.GOAL_POSITION, 2100) == (0, 0)


def test_status_return_level_and_reboot(bus):
    emu, port, ph = bus
    # the new level already applies to the answer of the write that sets it
    assert ph.write1ByteTxRx(port, 24, Addr.STATUS_RETURN_LEVEL, 1)[0] == sdk.COMM_RX_TIMEOUT
    assert ph.write1ByteTxRx(port, 24, Addr.LED, 1)[0] == sdk.COMM_RX_TIMEOUT  # writes no longer answered
    assert ph.read1ByteTxRx(port, 24, Addr.LED)[0] == 1  # but executed, and reads answered
    emu.inject(Fault(FaultKind.HW_ERROR, 24, float(pr.HardwareError.OVERLOAD)))
    time.sleep(0.02)
    emu.clear_faults()
    assert ph.read1ByteTxRx(port, 24, Addr.HARDWARE_ERROR_STATUS)[0] == pr.HardwareError.OVERLOAD  # latched
    assert ph.reboot(port, 24) == (0, 0)
    assert ph.read1ByteTxRx(port, 24, Addr.HARDWARE_ERROR_STATUS)[0] == 0
    assert ph.read1ByteTxRx(port, 24, Addr.STATUS_RETURN_LEVEL)[0] == 2


def test_fault_missing_no_reply_and_wrong_model(bus):
    emu, port, ph = bus
    emu.inject(Fault(FaultKind.MISSING, 31))
    emu.inject(Fault(FaultKind.NO_REPLY, 32))
    emu.inject(Fault(FaultKind.WRONG_MODEL, 33, 1020))
    assert ph.ping(port, 31)[1] == sdk.COMM_RX_TIMEOUT
    assert ph.write1ByteTxRx(port, 32, Addr.LED, 1)[0] == sdk.COMM_RX_TIMEOUT
    time.sleep(0.02)
    assert ph.ping(port, 33)[0] == 1020
    emu.clear_faults()
    assert ph.read1ByteTxRx(port, 32, Addr.LED)[0] == 1  # the silent servo did execute the write
    reader = sdk.GroupSyncRead(port, ph, Addr.PRESENT_POSITION, 4)
    for i in (11, 31, 12):
        reader.addParam(i)
    emu.inject(Fault(FaultKind.MISSING, 31))
    assert reader.txRxPacket() == sdk.COMM_RX_TIMEOUT  # a sync read fails as a whole at the silent servo
    assert not reader.isAvailable(12, Addr.PRESENT_POSITION, 4)


def test_fault_corrupt_crc_and_slow_replies(bus):
    emu, port, ph = bus
    emu.inject(Fault(FaultKind.CORRUPT_CRC, 34))
    assert ph.ping(port, 34)[1] == sdk.COMM_RX_CORRUPT
    emu.clear_faults()
    emu.inject(Fault(FaultKind.SLOW, 35, 3.0))
    t = time.perf_counter()
    assert ph.ping(port, 35)[1] == sdk.COMM_SUCCESS  # 3 ms is inside the 34 ms timeout
    assert time.perf_counter() - t >= 0.003
    emu.inject(Fault(FaultKind.SLOW, 35, 60.0))
    assert ph.ping(port, 35)[1] == sdk.COMM_RX_TIMEOUT


def test_fault_hardware_error_sets_alert_bit_and_drops_torque(bus):
    emu, port, ph = bus
    assert ph.write1ByteTxRx(port, 41, Addr.TORQUE_ENABLE, 1) == (0, 0)
    emu.inject(Fault(FaultKind.HW_ERROR, 41, float(pr.HardwareError.OVERLOAD)))
    time.sleep(0.02)
    value, result, error = ph.read1ByteTxRx(port, 41, Addr.HARDWARE_ERROR_STATUS)
    assert result == 0 and error & pr.ALERT_BIT and value == pr.HardwareError.OVERLOAD
    assert ph.read1ByteTxRx(port, 41, Addr.TORQUE_ENABLE)[0] == 0  # overload is a shutdown bit
    assert ph.write1ByteTxRx(port, 41, Addr.TORQUE_ENABLE, 1)[1] == pr.ALERT_BIT | 1  # refused until REBOOT


def test_fault_overheat_and_voltage(bus):
    emu, port, ph = bus
    emu.inject(Fault(FaultKind.OVERHEAT, 42, 85.0))
    emu.inject(Fault(FaultKind.VOLTAGE, 43, 9.0))
    time.sleep(0.02)
    assert ph.read1ByteTxRx(port, 42, Addr.PRESENT_TEMPERATURE)[0] == 85
    assert ph.read1ByteTxRx(port, 42, Addr.HARDWARE_ERROR_STATUS)[0] & pr.HardwareError.OVERHEATING
    assert ph.read2ByteTxRx(port, 43, Addr.PRESENT_INPUT_VOLTAGE)[0] == 90
    assert ph.read1ByteTxRx(port, 43, Addr.HARDWARE_ERROR_STATUS)[0] == pr.HardwareError.INPUT_VOLTAGE


def test_overheating_shuts_down_until_reboot(bus):
    """e-manual, Shutdown(63) (default: overheating, electrical shock, overload) and Hardware Error
    Status(70): above Temperature Limit(31) the bit latches, torque goes off and stays off after the
    servo cooled down, until a REBOOT."""
    emu, port, ph = bus
    assert ph.write1ByteTxRx(port, 44, Addr.TORQUE_ENABLE, 1) == (0, 0)
    emu.inject(Fault(FaultKind.OVERHEAT, 44, 82.0))  # above the factory Temperature Limit of 80 C
    time.sleep(0.03)
    emu.clear_faults()  # cooled down again
    time.sleep(0.03)
    assert ph.read1ByteTxRx(port, 44, Addr.PRESENT_TEMPERATURE)[0] < 80
    status, _, error = ph.read1ByteTxRx(port, 44, Addr.HARDWARE_ERROR_STATUS)
    assert status == pr.HardwareError.OVERHEATING and error & pr.ALERT_BIT
    assert ph.read1ByteTxRx(port, 44, Addr.TORQUE_ENABLE)[0] == 0
    assert ph.write1ByteTxRx(port, 44, Addr.TORQUE_ENABLE, 1)[1] & 0x7F == StatusError.RESULT_FAIL
    assert ph.reboot(port, 44) == (0, 0)
    assert ph.write1ByteTxRx(port, 44, Addr.TORQUE_ENABLE, 1) == (0, 0)


def test_fault_after_delay(bus):
    emu, port, ph = bus
    emu.inject(Fault(FaultKind.MISSING, 44, after_s=0.1))
    assert ph.ping(port, 44)[1] == sdk.COMM_SUCCESS
    time.sleep(0.12)
    assert ph.ping(port, 44)[1] == sdk.COMM_RX_TIMEOUT


def test_parse_fault_specs():
    assert parse_fault("no_reply:23@2") == Fault(FaultKind.NO_REPLY, 23, None, 2.0)
    assert parse_fault("slow:all=5") == Fault(FaultKind.SLOW, None, 5.0)
    assert parse_fault("hw_error:11=overload+shock").amount == float(pr.HardwareError.OVERLOAD
                                                                     | pr.HardwareError.ELECTRICAL_SHOCK)
    assert parse_fault("overheat:12").amount == 85.0
    for bad, msg in [("melt:1", "unknown kind"), ("crc", "KIND:ID"), ("crc:x", "invalid literal"),
                     ("hw_error:3=fire", "unknown hardware error bit")]:
        with pytest.raises(ValueError, match=msg):
            parse_fault(bad)
