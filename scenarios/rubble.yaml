name: rubble
description: "A 2.5 m field of loose stones up to 8 cm (boxes, convex hulls, spheres; some movable) on flat ground, impedance and inclination control."
duration_s: 40.0
terrain: {type: rubble, length_m: 2.5}
gait: {step_height_m: 0.06}
controller: {leg: impedance, inclination: true}
goal: {distance_m: 3.3}  # past the end of the field (x = 3.1 m)
operator: {name: course}   # a person with the joystick: holds the heading, back to the centre line
