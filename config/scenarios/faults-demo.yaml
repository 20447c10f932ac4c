# Fault demo: the 1 m depth step of step.yaml, run in real time for 4 s, with one fault of each
# required class: a sensor fault (NaN theta, then a depth bias), an actuator fault (fin stuck),
# a communication delay (control commands) and a kill of the mpc that is restarted after 0.3 s.
# Every fault kind, target and parameter is described in docs/faults.md; the other keys in docs/hil.md.
name: faults-demo
description: 1 m depth step with sensor, actuator, communication and process faults
duration_s: 4.0            # simulated time, s
mode: realtime             # a killed mpc cannot answer lockstep ticks: real time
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

# Faults (docs/faults.md): start_s and duration_s in bench time; without duration_s a fault lasts
# until `scvbench clear` or the end of the run. The expected reaction is noted for each.
faults:
  # Three samples of theta are NaN: the mpc rejects them and holds its last good estimate (0.024 s
  # < hold time), no fail-safe.
  - {id: nan-theta, kind: sensor.nan, target: theta, start_s: 0.4, duration_s: 0.024}
  # A 5 cm depth bias for 0.5 s: inside the validator's bounds, so the validator passes it and it
  # shows in the tracking error; the mpc's structured residual isolates the step on z at its onset
  # and its end (sensor_residual on z, two samples later each: persist_samples 3).
  - {id: bias-z, kind: sensor.bias, target: z, start_s: 1.0, duration_s: 0.5, params: {offset: 0.05}}
  # The fin jams at 0 rad (trim: 0.099 rad) for 0.1 s: the gateway's tracking monitor reports it
  # after 0.05 s and the depth dips.
  - {id: fin-stuck, kind: actuator.stuck, target: fin, start_s: 1.8, duration_s: 0.1, params: {angle_rad: 0.0}}
  # Control commands arrive 16 ms (two periods) late for 0.5 s (comm.delay, applied by the mpc's
  # command writer). At the onset the gateway gets no command for a while: in real time it sees a
  # gap of three of its periods (the mpc and the gateway run at different phases of a tick), so the
  # DDS deadline on the command topic and the watchdog (more than two periods without a command,
  # fail-safe hold for one period) report it; then the delayed commands keep coming every period.
  # Measured 2026-12-13: detected at 2.208 s. In lockstep the gap is exactly two periods and only
  # the actuator's lag shows it (tests/dds/test_comm_fault_integration.cpp).
  - {id: cmd-delay, kind: comm.delay, target: command, start_s: 2.2, duration_s: 0.5, params: {delay_s: 0.016}}
  # SIGKILL the mpc at 3.0 s, restart it at 3.3 s: the gateway goes to its fail-safe within two
  # periods after the last command's deadline and recovers when the restarted mpc publishes again.
  - {id: kill-mpc, kind: process.kill, target: mpc, start_s: 3.0, duration_s: 0.3, params: {signal: 9}}
