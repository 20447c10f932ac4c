#scv-fuzz:must-reject
mpc:
  controller: lmi-fcv
  controller: baseline
