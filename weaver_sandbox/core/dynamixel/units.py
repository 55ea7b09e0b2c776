"""Control-table units of the Dynamixel MX (2.0) series, SI on the right-hand side.

Source: ROBOTIS e-manual, MX-64(2.0) and MX-106(2.0) control tables (Present Position 132, Present
Current 126, Present Velocity 128, Present Input Voltage 144, Position P/I/D Gain 84/82/80, Bus
Watchdog 98, PWM Limit 36).
"""

from __future__ import annotations

import math

#: Encoder ticks per revolution (12-bit absolute encoder), ticks.
TICKS_PER_REV = 4096
#: Encoder reading at the middle of the range (the servo's zero), ticks.
CENTER_TICKS = TICKS_PER_REV // 2
#: One encoder tick, rad.
RAD_PER_TICK = 2.0 * math.pi / TICKS_PER_REV
#: Encoder ticks per radian.
TICKS_PER_RAD = TICKS_PER_REV / (2.0 * math.pi)
#: Present Current / Goal Current / Current Limit unit, A (about 3.36 mA, signed 16 bit).
CURRENT_UNIT_A = 3.36e-3
#: Present Velocity unit, rpm (signed 32 bit).
VELOCITY_UNIT_RPM = 0.229
#: Present Velocity unit, rad/s.
VELOCITY_UNIT_RAD_S = VELOCITY_UNIT_RPM * 2.0 * math.pi / 60.0
#: Present Input Voltage and the voltage limits' unit, V.
VOLTAGE_UNIT_V = 0.1
#: Bus Watchdog unit, s.
WATCHDOG_UNIT_S = 0.020
#: PWM value of 100 % duty (PWM Limit maximum; unit about 0.113 %).
PWM_FULL_SCALE = 885.0
#: Internal gains from the control-table values: K_P = P / 128, K_I = I / 65536, K_D = D / 16.
KP_DIVISOR = 128.0
KI_DIVISOR = 65536.0
KD_DIVISOR = 16.0
#: Largest value of a Position P/I/D Gain.
GAIN_MAX = 16383
#: Firmware default of Position P Gain (I and D default to 0).
DEFAULT_POSITION_P_GAIN = 850.0
#: Standby current per servo, A (e-manual specifications).
STANDBY_CURRENT_A = 0.1
