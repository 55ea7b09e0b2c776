# Sensitivity of the paper's conclusions to the uncertain physical parameters (issue 13): a
# 3 x 3 grid over the plausible ranges (docs/parameters.md) of foot friction (mu_s and mu_k of every
# rubber pair, via terrain.friction) +-20 % and the gearbox friction budget +-30 % (bam gives no
# confidence interval; +-30 % is the judgement range), nominal in the middle. Thermal constants:
# sensitivity_thermal.yaml (they act over minutes, not in these short runs). docs/physics/sensitivity.md. Standing on a plane incline at 40/50 deg, impedance + inclination control, 5 s.
name: sensitivity_stand_impedance
description: "Standing on a plane incline at 40/50 deg, impedance + inclination control, 5 s."
base: incline_static
set: [duration_s=5, controller.leg=impedance, controller.inclination=true]
grid:
  terrain.angle_deg: [40, 50]
  terrain.friction: [0.8, 1.0, 1.2]
  sim.uncertainty.gear_friction_scale: [0.7, 1.0, 1.3]
seeds: 1
common_seeds: true
root_seed: 13
metrics: [foot_slip_max_m, foot_slip_m, nesm_min_m, torque_limit_tick_fraction, mean_power_w]
