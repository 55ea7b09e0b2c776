# Hardware config of Weaver: 30 Dynamixel servos (Protocol 2.0) on one bus.
# Load with `weaver hardware ping --config FILE`; every key is optional (defaults = this file).
# Degrees at this edge (`_deg`); the adapter works in rad, A, V, s. Unknown keys are errors.

port: /dev/ttyUSB0          # serial device; `weaver hardware emulate` prints a pty path to use instead
baud_rate: 1000000          # bps, one of 57600, 115200, 1000000, 2000000, 3000000, 4000000
latency_timer_ms: 16        # USB adapter latency (ms); set the adapter to 1 ms and this to 1 for speed
control_rate_hz: 38.0       # control ticks per second (the paper's servo bus rate)
return_delay_us: 0          # Return Delay Time written to every servo at start-up (us)

# Servo per joint: bus ID, mounting direction (+1/-1) and zero offset in ticks, where
#   ticks = 2048 + zero_offset_ticks + direction * q_rad * 4096 / (2 pi).
# Legs in the paper's order 1..6; joints proximal to distal.
legs:
  front_left:
    coxa:   {id: 11, direction: 1, zero_offset_ticks: 0}
    coxa_t: {id: 12, direction: 1, zero_offset_ticks: 0}
    femur:  {id: 13, direction: 1, zero_offset_ticks: 0}
    tibia:  {id: 14, direction: 1, zero_offset_ticks: 0}
    tarsus: {id: 15, direction: 1, zero_offset_ticks: 0}
  middle_left:
    coxa:   {id: 21, direction: 1, zero_offset_ticks: 0}
    coxa_t: {id: 22, direction: 1, zero_offset_ticks: 0}
    femur:  {id: 23, direction: 1, zero_offset_ticks: 0}
    tibia:  {id: 24, direction: 1, zero_offset_ticks: 0}
    tarsus: {id: 25, direction: 1, zero_offset_ticks: 0}
  rear_left:
    coxa:   {id: 31, direction: 1, zero_offset_ticks: 0}
    coxa_t: {id: 32, direction: 1, zero_offset_ticks: 0}
    femur:  {id: 33, direction: 1, zero_offset_ticks: 0}
    tibia:  {id: 34, direction: 1, zero_offset_ticks: 0}
    tarsus: {id: 35, direction: 1, zero_offset_ticks: 0}
  front_right:
    coxa:   {id: 41, direction: 1, zero_offset_ticks: 0}
    coxa_t: {id: 42, direction: 1, zero_offset_ticks: 0}
    femur:  {id: 43, direction: 1, zero_offset_ticks: 0}
    tibia:  {id: 44, direction: 1, zero_offset_ticks: 0}
    tarsus: {id: 45, direction: 1, zero_offset_ticks: 0}
  middle_right:
    coxa:   {id: 51, direction: 1, zero_offset_ticks: 0}
    coxa_t: {id: 52, direction: 1, zero_offset_ticks: 0}
    femur:  {id: 53, direction: 1, zero_offset_ticks: 0}
    tibia:  {id: 54, direction: 1, zero_offset_ticks: 0}
    tarsus: {id: 55, direction: 1, zero_offset_ticks: 0}
  rear_right:
    coxa:   {id: 61, direction: 1, zero_offset_ticks: 0}
    coxa_t: {id: 62, direction: 1, zero_offset_ticks: 0}
    femur:  {id: 63, direction: 1, zero_offset_ticks: 0}
    tibia:  {id: 64, direction: 1, zero_offset_ticks: 0}
    tarsus: {id: 65, direction: 1, zero_offset_ticks: 0}

joint_servos:               # servo type per joint (table III); model number checked at ping
  coxa: MX-64
  coxa_t: MX-106
  femur: MX-106
  tibia: MX-64
  tarsus: MX-64
servo_types:                # k_C of M = k_C * I (Nm/A); default stall torque / stall current at 14.8 V
  MX-64: {model_number: 311, k_c_nm_per_a: 1.4038}
  MX-106: {model_number: 321, k_c_nm_per_a: 1.5873}

joint_limits_deg:           # [lower, upper] per joint; goals are clamped into these (and the servos'
  coxa:   [-74.48, 74.48]
  coxa_t: [-90.00, 90.00]
  femur:  [-108.86, 108.86]
  tibia:  [-148.97, 68.75]
  tarsus: [-137.51, 137.51]
                            # Min/Max Position Limit are set to them)
max_goal_step_deg: 10.0     # largest goal change per tick; faster requests are rate-limited (10 deg at 38 Hz
                            # = 380 deg/s, above the MX-106 no-load speed and the gait's swing peaks)

imu: null                   # or {plugin: "my_package.imu:MyImu", options: {port: /dev/ttyACM0}}

safe_state: hold            # on stop / Ctrl-C / fault: hold (goals = present positions) or torque_off;
                            # torque is always switched off on exit
comm_retries: 1             # failed sync reads / writes retried within a tick; a failed attempt costs the
                            # packet timeout + one latency (~50 ms at latency 16 ms, ~10 ms at 1 ms)
comm_failure_window_s: 0.2  # ticks without a complete read tolerated this long, then a safe stop
temperature_limits_c: [65.0, 75.0]   # warn above the first, safe stop above the second
voltage_limits_v: [12.8, 16.8]       # safe stop outside (4S LiPo: 12.8 V is empty)
bus_watchdog_ms: 100        # no packet this long: servos stop, torque stays on, goals refused (x20 ms, 0 = off)
overrun_stop_after: 0       # a late tick is skipped, never caught up; this many late ticks in a row: safe stop
                            # (0 = never)
