name: testbed
description: "The paper's multi-terrain testbed (Fig. 10): blocks A, then gravel and stones B-D; walk its 5.4 m with impedance and inclination control."
duration_s: 90.0
terrain: {type: testbed}   # the robot starts on the flat pad; segment A starts at x = 0.6 m
gait: {step_height_m: 0.06}
controller: {leg: impedance, inclination: true}
goal: {distance_m: 5.5}  # body centre past the end of segment D (x = 5.4 m)
operator: {name: course}   # a person with the joystick: holds the heading, back to the centre line
