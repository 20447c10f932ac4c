# The 1 m depth step over step amplitude and depth-sensor noise, with a random initial depth and
# noise seed: how often the baseline controller settles within 0.8 s.
# Format and outputs: docs/hil.md, "Campaigns". Try it: scvbench campaign THIS --out runs/c --limit 4
base: ../scenarios/step.yaml
runner: closed-loop
seed: 7
samples: 4
grid:
  reference.amplitude_m: [0.5, 1.0]
  sensors.z.noise_std: [0.0, 0.001]
random:
  initial_state.z: {uniform: [-0.05, 0.05]}
  seed: {choice: [1, 2, 3]}
pass:
  settling_time_s: {max: 0.8}
  wall_contacts: {max: 0}
