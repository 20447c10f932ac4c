# Vehicle model configuration (docs/model.md explains every key). Every key is validated
# and unknown keys are rejected. Override on the command line with --set section.key=value.

vehicle:            # Table 1 of the paper
  g: 9.81           # gravity, m/s^2 (>= 0)
  m: 2.0            # density ratio vehicle/water (> 0)
  n: 0.5            # fin effectiveness, (0, 1]
  Rn: 0.0191        # cavitator radius, m (> 0, < R)
  R: 0.0508         # vehicle radius, m (> 0)
  L: 1.8            # vehicle length, m (> 0); the delay is tau = L/V
  V: 75.0           # forward speed, m/s (> 0)
  sigma: 0.03       # cavitation number, (0, 1) (Logvinovich needs < 0.64)
  Cx0: 0.82         # cavitator drag coefficient (> 0)
  rho: 1000.0       # water density, kg/m^3 (> 0)

cavity:             # the cavity at the transom (planing location)
  model: logvinovich  # logvinovich: Rc, dRc/dt from the formulas (gives Table 1's 0.0902, -3.2965)
                      # fixed: use Rc and Rc_dot below
  Rc: 0.0902          # m, Table 1; used only with model: fixed (> 0)
  Rc_dot: -3.2965     # m/s, Table 1; used only with model: fixed (< 0)
  radius_factor: 1.0  # multiplies Rc (the paper's +/-20 % cases: 0.8, 1.2); Rc * factor must be > R
  rate_factor: 1.0    # multiplies dRc/dt (> 0)

model:
  variant: corrected  # corrected (default) | as-printed (the paper's eq. 10 numbers exactly as printed)

polytope:           # bounds of the LPV parameters, [min, max]; vertices are the 4 box corners
  pi1: [0.0, 865.625]
  pi3: [0.0, 1416.35]

integrator:
  dt: 0.0005        # fixed RK4 step, s (> 0, <= tau)
