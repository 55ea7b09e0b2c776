name: slope_20
description: "Walk straight up a 20 deg carpet incline (run-up 0.6 m, 4 m long) with impedance and inclination control (table V)."
duration_s: 45.0
terrain: {type: slope, width_m: 3.0}
# plug-in defaults are the paper's: c_virt 1044 N/m, omega_0 0.89, D 0.7; k_p1 = k_r1 = 0.35, k_p2 = k_r2 = 0.75
controller: {leg: impedance, inclination: true}
goal: {distance_m: 2.5}  # horizontal distance from the start: well up the incline
operator: {name: course}   # a person with the joystick: holds the heading, back to the centre line
