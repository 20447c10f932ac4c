#scv-fuzz:must-reject
mpc:
  controller: lmi-fcv
  horizon: 1000
