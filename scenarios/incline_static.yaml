name: incline_static
description: "Stand still on a 30 deg incline facing uphill; sweep terrain.angle_deg to find the static stability limit (paper: 50 deg with inclination control)."
duration_s: 10.0
terrain:
  type: slope
  angle_deg: 30.0
  width_m: 3.0
  plateau_m: 0.0
  run_up_m: -1.0       # negative: the start lies 1 m (horizontal) up the incline, all feet on it
command: {forward_mps: 0.0}
controller: {leg: impedance, inclination: true}
# standing still is no lack of progress: stuck detection is pushed past the run's end
termination: {max_tilt_deg: 75.0, stuck_time_s: 1000.0}
