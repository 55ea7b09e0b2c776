"""Control-table addresses and item sizes of the Dynamixel MX-64 / MX-106 with Protocol 2.0 firmware.

Source: ROBOTIS e-manual, MX-64(2.0) and MX-106(2.0) control tables. EEPROM (addresses below
:data:`EEPROM_END`) is writable only with torque off.
"""

from __future__ import annotations

from enum import IntEnum


class Addr(IntEnum):
    """Control-table addresses of MX-64 / MX-106 with 2.0 firmware (bytes in :data:`SIZE`)."""

    MODEL_NUMBER = 0
    FIRMWARE_VERSION = 6
    ID = 7
    BAUD_RATE = 8
    RETURN_DELAY_TIME = 9  #: units of 2 us
    OPERATING_MODE = 11
    HOMING_OFFSET = 20
    TEMPERATURE_LIMIT = 31  #: deg C
    MAX_VOLTAGE_LIMIT = 32  #: 0.1 V
    MIN_VOLTAGE_LIMIT = 34  #: 0.1 V
    PWM_LIMIT = 36
    CURRENT_LIMIT = 38
    VELOCITY_LIMIT = 44
    MAX_POSITION_LIMIT = 48  #: ticks
    MIN_POSITION_LIMIT = 52  #: ticks
    SHUTDOWN = 63
    TORQUE_ENABLE = 64
    LED = 65
    STATUS_RETURN_LEVEL = 68
    HARDWARE_ERROR_STATUS = 70
    VELOCITY_I_GAIN = 76
    VELOCITY_P_GAIN = 78
    POSITION_D_GAIN = 80
    POSITION_I_GAIN = 82
    POSITION_P_GAIN = 84
    BUS_WATCHDOG = 98  #: units of 20 ms, 0 = off, -1 (0xFF) = expired
    GOAL_PWM = 100
    GOAL_CURRENT = 102
    GOAL_VELOCITY = 104
    PROFILE_ACCELERATION = 108
    PROFILE_VELOCITY = 112
    GOAL_POSITION = 116
    MOVING = 122
    PRESENT_PWM = 124
    PRESENT_CURRENT = 126
    PRESENT_VELOCITY = 128
    PRESENT_POSITION = 132
    PRESENT_INPUT_VOLTAGE = 144
    PRESENT_TEMPERATURE = 146
    INDIRECT_ADDRESS_1 = 168
    INDIRECT_DATA_1 = 224


#: Byte size of each control-table item.
SIZE: dict[Addr, int] = {
    Addr.MODEL_NUMBER: 2, Addr.FIRMWARE_VERSION: 1, Addr.ID: 1, Addr.BAUD_RATE: 1,
    Addr.RETURN_DELAY_TIME: 1, Addr.OPERATING_MODE: 1, Addr.HOMING_OFFSET: 4, Addr.TEMPERATURE_LIMIT: 1,
    Addr.MAX_VOLTAGE_LIMIT: 2, Addr.MIN_VOLTAGE_LIMIT: 2, Addr.PWM_LIMIT: 2, Addr.CURRENT_LIMIT: 2,
    Addr.VELOCITY_LIMIT: 4, Addr.MAX_POSITION_LIMIT: 4, Addr.MIN_POSITION_LIMIT: 4, Addr.SHUTDOWN: 1,
    Addr.TORQUE_ENABLE: 1, Addr.LED: 1, Addr.STATUS_RETURN_LEVEL: 1, Addr.HARDWARE_ERROR_STATUS: 1,
    Addr.VELOCITY_I_GAIN: 2, Addr.VELOCITY_P_GAIN: 2, Addr.POSITION_D_GAIN: 2, Addr.POSITION_I_GAIN: 2,
    Addr.POSITION_P_GAIN: 2, Addr.BUS_WATCHDOG: 1, Addr.GOAL_PWM: 2, Addr.GOAL_CURRENT: 2,
    Addr.GOAL_VELOCITY: 4, Addr.PROFILE_ACCELERATION: 4, Addr.PROFILE_VELOCITY: 4, Addr.GOAL_POSITION: 4,
    Addr.MOVING: 1, Addr.PRESENT_PWM: 2, Addr.PRESENT_CURRENT: 2, Addr.PRESENT_VELOCITY: 4,
    Addr.PRESENT_POSITION: 4, Addr.PRESENT_INPUT_VOLTAGE: 2, Addr.PRESENT_TEMPERATURE: 1,
}

#: First RAM address; EEPROM (below) is writable only with torque off.
EEPROM_END = 64
#: Number of indirect address slots at 168..222 (data at 224..251) on MX 2.0.
N_INDIRECT = 28
