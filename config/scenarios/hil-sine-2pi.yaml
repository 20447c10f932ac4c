# Sine depth tracking z_r = sin(2 pi t) (as sine-2pi.yaml) with a realistic fin servo (issue #16,
# constrained predictive control): the vehicle starts at trim at z = 0; w_r = theta_r = q_r = 0.
# Every key is described, with its unit and default, in docs/hil.md ("Realistic servo").
# The servo numbers: travel +/-0.5 rad and rate 10 rad/s are the actuator model's documented
# defaults (docs/hil.md, "Scenario keys": actuator.<a>.travel_*_rad, rate_max_rad_s); the 8 ms
# first-order lag is that of a small electromechanical fin servo (5-10 ms), one control period.
# The CAN fin-servo emulator's defaults (docs/can.md: 20 ms, 6 rad/s) are a slower servo.
# Runs with every controller: --set mpc.controller=lmi-fcv | lmi-ordinary | sfc | lmpc | ...;
# hil-sine-2pi.variants lists the +/-20 % cavity variants (deploy/constrained-table.sh).
name: hil-sine-2pi
description: depth tracking of z_r = sin(2 pi t), 2 s, ideal sensors, servo with travel +/-0.5 rad, 10 rad/s, 8 ms lag
duration_s: 2.0            # simulated time, s
mode: lockstep             # lockstep | realtime
seed: 1                    # sensor noise seed (no noise here, kept for --set experiments)
control_period_s: 0.008    # T, s (125 Hz)
sensor_decimation: 1       # bench ticks per control step

initial_state: {z: 0.0, w: 0.0, theta: 0.0, q: 0.0}   # m, m/s, rad, rad/s

reference:
  type: sine
  amplitude_m: 1.0         # A, m
  frequency_hz: 1.0        # f: z_r = A sin(2 pi f t) = sin(2 pi t)
  start_s: 0.0
  offset_m: 0.0

# Exact state feedback, as the paper (the constraint is in the actuators here).
sensors:
  z:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  w:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  theta: {noise_std: 0.0, bias: 0.0, quantum: 0.0}
  q:     {noise_std: 0.0, bias: 0.0, quantum: 0.0}

# The realistic servo, on both channels (absolute deflections, the trim included).
actuator:
  fin:
    {travel_limit: true, travel_min_rad: -0.5, travel_max_rad: 0.5, rate_limit: true, rate_max_rad_s: 10.0,
     time_constant_s: 0.008}
  cavitator:
    {travel_limit: true, travel_min_rad: -0.5, travel_max_rad: 0.5, rate_limit: true, rate_max_rad_s: 10.0,
     time_constant_s: 0.008}

# The gateway's tracking monitor (docs/faults.md) flags an applied deflection more than
# tolerance_rad off its command for persist_s. A lagging servo following a command at the rate
# limit trails it by rate_max * time_constant = 10 * 0.008 = 0.08 rad by design, not as a fault:
# the tolerance is above that (the default 0.01 rad is for the paper's lag-free actuators).
# The mpc's model residual (docs/faults.md) predicts with the commanded deflection; the lagging
# servo applies up to rate_max * time_constant = 0.08 rad less in a move at the rate limit, which
# the one-step prediction sees as a w residual of up to ~0.05 m/s (fault-free lmi-fcv at the rate
# limit: 1.17x the default 0.04 m/s): thresholds 2.5x the defaults on w and q.
bench:
  tracking: {tolerance_rad: 0.1, persist_s: 0.05}
  residual: {threshold: {z: 0.002, w: 0.1, theta: 0.002, q: 0.25}, persist_samples: 3}

vehicle: {}                # overrides of config/vehicle.yaml, e.g. {cavity: {radius_factor: 0.8}}

mpc:
  controller: baseline     # one of scvbench's controllers (the baseline is saturation-aware here)
  horizon: 3               # N, control steps
  # The LMI controllers (and nmpc's fallback law): the bounds above are in their LMIs, designed on
  # 1 % of the planing polytope (mpc.lmi.polytope_scale auto); the pitch weight 10 (paper: 1)
  # keeps the transom off the wall of the 0.8 cavity (docs/constrained.md).
  lmi:
    q_weights: [1.0, 0.1, 10.0, 0.01]
