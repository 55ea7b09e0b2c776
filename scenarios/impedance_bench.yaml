name: impedance_bench
description: "Bench for weaver analyze bridge: Weaver stands on flat ground with the impedance controller; a payload load step is added at t0 and the legs' deflection is compared with the analytic step response."
# The load step itself (force, time) is not a scenario key: `weaver analyze bridge --force-n F --t0 T`
# adds a payload of F / g to the body at T (weaver_sandbox/studies/bridge/bench.py). Everything else is here.
seed: 0
duration_s: 4.0            # the bridge sets its own duration from the impedance's settling time
terrain: {type: flat, friction: 1.0}
start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0}
command: {forward_mps: 0.0, lateral_mps: 0.0, yaw_rate_deg_s: 0.0, ramp_s: 1.0}   # standing: all six legs in stance
gait: {pattern: tripod, stride_frequency_hz: 1.0, step_height_m: 0.05, duty_factor: null, phase_offsets: null}
# the paper's impedance (c 1044 N/m, omega0 0.89 1/s, D 0.7) in the controller's defaults: time base 3
# (core/impedance_model.py DEFAULT_TIME_SCALE, chosen by the contact-loop margin, D-022) and
# the paper's constant pre-stress W/6 (on six standing legs about each leg's static share)
controller:
  leg: impedance
  leg_params: {c_virt_n_per_m: 1044.0, omega0_rad_s: 0.89, damping_ratio: 0.7, time_scale: 3.0,
               gravity_compensation: constant_prestress}
  inclination: false
  inclination_params: {}
sim:
  physics_rate_hz: 1140.0   # 30 physics steps per 38 Hz control tick
  control_rate_hz: 38.0     # the real servo bus rate (table III)
  imu: {rate_hz: 100.0, noise_std_deg: 0.1, bias_deg: [0.0, 0.0]}
  servo: {p_gain: 850, i_gain: 0, d_gain: 0, current_noise_a: 0.01}
goal: {distance_m: null}
# standing still is no lack of progress: stuck detection is pushed past the run's end
termination: {max_tilt_deg: 60.0, stuck_time_s: 1000.0, stuck_distance_m: 0.02}
operator: {name: none, params: {}}
spread: {start_xy_m: 0.0, start_yaw_deg: 0.0, servo_kt_tolerance: 0.0, servo_resistance_tolerance: 0.0}   # nominal robot: compared with the analytic model
