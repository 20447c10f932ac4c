#scv-fuzz:must-reject
integrator:
  dt: 1e-12
