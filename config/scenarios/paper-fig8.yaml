# Paper Fig. 8 and Table 2: 1 m depth step with lmi-fcv for N = 4 (the primary curve of this
# file), N = 6 and N = 8 free control moves. Table 2 lists settling time, overshoot and planing
# force for each N; `scvbench report` tabulates the same quantities (docs/reproduction.md).
# Variants (deploy/reproduce-paper.sh, paper-fig8.variants):
#   N4: (this file as is)
#   N6: --set mpc.horizon=6
#   N8: --set mpc.horizon=8
name: paper-fig8
description: paper Fig. 8 / Table 2, 1 m step, lmi-fcv with N = 4, 6, 8
duration_s: 1.0            # simulated time, s
mode: lockstep             # lockstep: deterministic, as fast as possible
seed: 1
control_period_s: 0.008    # T = 8 ms (paper section IV); d = tau / T = 0.024 / 0.008 = 3
sensor_decimation: 1

initial_state: {z: 0.0, w: 0.0, theta: 0.0, q: 0.0}   # trim cruise at z = 0, inside the cavity

reference:                 # r = [1 0 0 0]^T: 1 m depth step at t = 0
  type: step
  amplitude_m: 1.0
  start_s: 0.0
  offset_m: 0.0

# The paper simulates full, exact state feedback: no noise, bias or quantisation ...
sensors:
  z:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  w:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  theta: {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  q:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}

# ... and states NO actuator limits: these paper scenarios run without travel or rate limits and
# without lag, on purpose (docs/reproduction.md). Do not use them to judge a real fin servo.
actuator:
  fin:       {travel_limit: false, rate_limit: false, time_constant_s: 0.0}
  cavitator: {travel_limit: false, rate_limit: false, time_constant_s: 0.0}

vehicle: {}

mpc:
  controller: lmi-fcv
  horizon: 4                 # N (paper: N = tau / T = 3 unless stated)
  lmi:
    # The solver's wall-clock budget is disabled so that a paper run does not depend on the load
    # of the machine (the 8 ms budget is exercised by the step scenario and the benchmarks).
    time_budget_ms: 0
