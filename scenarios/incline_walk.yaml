name: incline_walk
description: "Walk up a plane incline (carpet, rubber feet) starting on it, all feet on the plane; sweep terrain.angle_deg for table V and the walking limit."
duration_s: 40.0
terrain:
  type: slope
  angle_deg: 30.0
  width_m: 3.0
  # negative: the start lies 0.8 m (horizontal) up the incline, so even the rear feet (0.3 m behind the
  # body centre) stand 0.5 m past its foot line: the test is walking on the plane, not the concave edge
  # at its foot (the slope_* scenarios start on the flat floor and include that edge)
  run_up_m: -0.8
# plug-in defaults are the paper's: c_virt 1044 N/m, omega_0 0.89, D 0.7; k_p1 = k_r1 = 0.35, k_p2 = k_r2 = 0.75
controller: {leg: impedance, inclination: true}
# 1.5 m horizontal from the start: the body centre ends 2.3 m past the foot line, the front feet 2.6 m,
# still below the plateau up to 45 deg (the incline's top lies 4 m x cos(angle) past the foot line)
goal: {distance_m: 1.5}
operator: {name: course}   # a person with the joystick: holds the heading, back to the centre line
