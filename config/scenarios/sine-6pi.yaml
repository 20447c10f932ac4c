# Sine depth tracking (paper, Fig. 6): z_r = sin(6 pi t) m, w_r = theta_r = q_r = 0; the vehicle
# starts at trim at z = 0. Every key is described, with its unit and default, in docs/hil.md.
name: sine-6pi
description: depth tracking of z_r = sin(6 pi t), 2 s, ideal sensors and actuators as in the paper
duration_s: 2.0            # simulated time, s
mode: lockstep             # lockstep | realtime
seed: 1                    # sensor noise seed
control_period_s: 0.008    # T, s (125 Hz)
sensor_decimation: 1       # bench ticks per control step

initial_state: {z: 0.0, w: 0.0, theta: 0.0, q: 0.0}   # m, m/s, rad, rad/s

reference:
  type: sine
  amplitude_m: 1.0         # A, m
  frequency_hz: 3.0        # f: z_r = A sin(2 pi f t) = sin(6 pi t)
  start_s: 0.0
  offset_m: 0.0

sensors:
  z:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  w:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  theta: {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  q:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}

actuator:
  fin:       {travel_limit: false, rate_limit: false, time_constant_s: 0.0}
  cavitator: {travel_limit: false, rate_limit: false, time_constant_s: 0.0}

vehicle: {}

mpc:
  controller: baseline
  horizon: 3
