# Sensitivity of the paper's conclusions to the uncertain physical parameters (issue 13): a
# 3 x 3 grid over the plausible ranges (docs/parameters.md) of foot friction (mu_s and mu_k of every
# rubber pair, via terrain.friction) +-20 % and the gearbox friction budget +-30 % (bam gives no
# confidence interval; +-30 % is the judgement range), nominal in the middle. Thermal constants:
# sensitivity_thermal.yaml (they act over minutes, not in these short runs). docs/physics/sensitivity.md. Flat carpet, position control, 10 s.
name: sensitivity_flat_position
description: "Flat carpet, position control, 10 s."
base: flat
set: [duration_s=10, controller.leg=position, controller.inclination=false]
grid:
  terrain.friction: [0.8, 1.0, 1.2]
  sim.uncertainty.gear_friction_scale: [0.7, 1.0, 1.3]
seeds: 1
common_seeds: true
root_seed: 13
metrics: [cot, mean_velocity_mps, distance_m, mean_power_w, foot_slip_max_m, nesm_min_m, torque_limit_tick_fraction]
