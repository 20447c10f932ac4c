#scv-fuzz:must-reject
vehicle:
  V: 75
  V: 60
