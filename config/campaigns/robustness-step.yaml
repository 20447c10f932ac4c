# Robustness of the controllers on the paper's 1 m depth step with its ideal (unlimited)
# actuators: each controller over random cavity radius (+/-20 %, the paper's cases), a plant
# speed off the design's 75 m/s (70-80 m/s from t = 0: the controllers keep their 75 m/s model)
# and depth / pitch sensor noise with a random noise seed. 25 draws per controller.
# The controllers with actuator limits in their design: robustness-constrained.yaml.
# Format and outputs: docs/hil.md, "scvbench campaign". Try it: scvbench campaign THIS --out runs/rob --jobs 2
base: ../scenarios/step.yaml
runner: closed-loop
seed: 2026
samples: 25
keep: summary
grid:
  mpc.controller: [baseline, lmi-fcv, lmi-ordinary, sfc]
  faults: ["[{id: speed, kind: plant.speed, target: plant, start_s: 0, params: {speed_m_s: ${speed}, ramp_s: 0}}]"]
random:
  vehicle.cavity.radius_factor: {uniform: [0.8, 1.2]}
  $speed: {uniform: [70, 80]}
  sensors.z.noise_std: {uniform: [0, 0.002]}
  sensors.theta.noise_std: {uniform: [0, 0.001]}
  seed: {choice: [1, 2, 3, 4, 5, 6, 7, 8]}
pass:
  settling_time_s: {max: 0.8}
  overshoot_pct: {max: 20}
report:
  worst_by: settling_time_s
