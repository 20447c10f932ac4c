# 1 m depth step (paper, Figs. 4 and 5): the vehicle starts at trim at z = 0 inside the cavity
# and is commanded to z_r = 1 m at t = 0; w_r = theta_r = q_r = 0.
# Every key is described, with its unit and default, in docs/hil.md.
name: step
description: 1 m depth step, 1 s, ideal sensors and actuators as in the paper
duration_s: 1.0            # simulated time, s
mode: lockstep             # lockstep | realtime
seed: 1                    # sensor noise seed (no noise here, kept for --set experiments)
control_period_s: 0.008    # T, s (125 Hz)
sensor_decimation: 1       # bench ticks per control step

initial_state: {z: 0.0, w: 0.0, theta: 0.0, q: 0.0}   # m, m/s, rad, rad/s

reference:
  type: step
  amplitude_m: 1.0
  start_s: 0.0
  offset_m: 0.0

# The paper simulates full, exact state feedback: no noise, bias or quantisation.
sensors:
  z:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  w:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  theta: {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  q:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}

# ... and ideal actuators: no travel or rate limits, no lag.
actuator:
  fin:       {travel_limit: false, rate_limit: false, time_constant_s: 0.0}
  cavitator: {travel_limit: false, rate_limit: false, time_constant_s: 0.0}

vehicle: {}                # overrides of config/vehicle.yaml, e.g. {V: 75.0}

mpc:
  controller: baseline     # baseline | lmi-fcv | lmi-ordinary | sfc (as they become available)
  horizon: 3               # N, control steps (N = tau / T in the paper)
