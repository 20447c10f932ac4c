# Fault detection: each fault kind the in-process loop applies (sensor, actuator, plant) on the
# 1 m depth step, at a random onset in [0.1, 1.2] s, 20 onsets per kind: how often each is
# detected and how long detection takes (fault_detection_latency_s: the ledger's detected_at -
# injected_at; null when undetected, counted in faults_undetected). The onset is a campaign
# variable ($onset, a column of results.csv) substituted for ${onset} in the fault's text.
# Format and outputs: docs/hil.md, "scvbench campaign". The process and comm faults need
# runner: run (the DDS bench). Try it: scvbench campaign THIS --out runs/faults --jobs 2
base: ../scenarios/step.yaml
runner: closed-loop
seed: 23
samples: 20
keep: summary
grid:
  faults:
    - "[{id: f, kind: sensor.bias, target: z, start_s: ${onset}, duration_s: 0.3, params: {offset: 0.05}}]"
    - "[{id: f, kind: sensor.nan, target: theta, start_s: ${onset}, duration_s: 0.024}]"
    - "[{id: f, kind: sensor.spikes, target: z, start_s: ${onset}, duration_s: 0.2, params: {probability: 0.2, amplitude: 1}}]"
    - "[{id: f, kind: actuator.stuck, target: fin, start_s: ${onset}, duration_s: 0.1, params: {angle_rad: 0.0}}]"
    - "[{id: f, kind: actuator.rate_limit, target: fin, start_s: ${onset}, duration_s: 0.3, params: {rate_rad_s: 0.5}}]"
    - "[{id: f, kind: plant.force_pulse, target: plant, start_s: ${onset}, duration_s: 0.05, params: {force_n: 200, moment_nm: 0}}]"
    - "[{id: f, kind: plant.radius_step, target: plant, start_s: ${onset}, params: {factor: 0.8}}]"
random:
  $onset: {uniform: [0.1, 1.2]}
pass:
  faults_undetected: {max: 0}
  fault_detection_latency_s: {max: 0.05}
report:
  worst_by: fault_detection_latency_s
  worst: 5
  group_by: faults
