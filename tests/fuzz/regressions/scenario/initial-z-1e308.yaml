#scv-fuzz:must-reject
initial_state:
  z: 1e308
