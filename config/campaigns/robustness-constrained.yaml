# Robustness of the controllers with actuator limits in their design (hil-step.yaml: fin and
# cavitator travel +/-0.5 rad, rate 10 rad/s, 8 ms servo lag; the LMI controllers carry the bounds
# in their LMIs, mpc.lmi; lmpc and nmpc in their constraints): each over random cavity radius
# (+/-20 %), plant speed 70-80 m/s (the controllers keep their 75 m/s model) and sensor noise.
# 10 draws per controller (nmpc solves with Ipopt: the slowest, ~1 s a run).
# Format and outputs: docs/hil.md, "scvbench campaign". Try it: scvbench campaign THIS --out runs/robc --jobs 2
base: ../scenarios/hil-step.yaml
runner: closed-loop
seed: 2027
samples: 10
keep: summary
grid:
  mpc.controller: [baseline, lmi-fcv, lmpc, nmpc]
  faults: ["[{id: speed, kind: plant.speed, target: plant, start_s: 0, params: {speed_m_s: ${speed}, ramp_s: 0}}]"]
random:
  vehicle.cavity.radius_factor: {uniform: [0.8, 1.2]}
  $speed: {uniform: [70, 80]}
  sensors.z.noise_std: {uniform: [0, 0.002]}
  sensors.theta.noise_std: {uniform: [0, 0.001]}
  seed: {choice: [1, 2, 3, 4, 5, 6, 7, 8]}
pass:
  settling_time_s: {max: 1.0}
  wall_contacts: {max: 0}
  actuator_clipped_steps: {max: 60}
report:
  worst_by: settling_time_s
