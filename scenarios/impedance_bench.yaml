name: impedance_bench
description: "Bench for weaver analyze bridge: Weaver stands on flat ground with the impedance controller; a payload load step is added at t0 and the legs' deflection is compared with the analytic step response."
# The load step itself (force, time) is not a scenario key: `weaver analyze bridge --force-n F --t0 T`
# adds a payload of F / g to the body at T (weaver_sandbox/studies/bridge/bench.py). Everything else is here.
duration_s: 4.0            # the bridge sets its own duration from the impedance's settling time
command: {forward_mps: 0.0}   # standing: all six legs in stance
# the paper's impedance (c 1044 N/m, omega0 0.89 1/s, D 0.7) in the controller's defaults: time base 3
# (core/impedance_model.py DEFAULT_TIME_SCALE, chosen by the contact-loop margin, D-022) and
# the paper's constant pre-stress W/6 (on six standing legs about each leg's static share)
controller:
  leg: impedance
  leg_params: {c_virt_n_per_m: 1044.0, omega0_rad_s: 0.89, damping_ratio: 0.7, time_scale: 3.0,
               gravity_compensation: constant_prestress}
# standing still is no lack of progress: stuck detection is pushed past the run's end
termination: {stuck_time_s: 1000.0}
spread: {start_xy_m: 0.0, start_yaw_deg: 0.0, servo_kt_tolerance: 0.0, servo_resistance_tolerance: 0.0}   # nominal robot: compared with the analytic model
