# Sensitivity of position control's incline walking to the thermal constants (issue 13): both thermal
# resistances and both heat capacities of every motor at the corners of +-30 % (docs/parameters.md),
# 30 s walks at 40 deg, where the coxa servos carry the largest continuous load. Question: can
# overheating (Temperature Limit 80 C, shutdown) end such a walk within the plausible range?
# docs/physics/sensitivity.md.
name: sensitivity_thermal
description: "Position control walking up 40 deg for 30 s, thermal resistances and capacities at +-30 %."
base: incline_walk
set: [duration_s=30, controller.leg=position, controller.inclination=false]
grid:
  terrain.angle_deg: [40]
  sim.uncertainty.thermal_resistance_scale: [0.7, 1.3]
  sim.uncertainty.thermal_capacity_scale: [0.7, 1.3]
seeds: 1
common_seeds: true
root_seed: 13
metrics: [cot, mean_velocity_mps, distance_m, mean_power_w, foot_slip_max_m, nesm_min_m, torque_limit_tick_fraction]
