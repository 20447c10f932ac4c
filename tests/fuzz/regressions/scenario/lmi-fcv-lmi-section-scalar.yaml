#scv-fuzz:must-reject
mpc:
  controller: lmi-fcv
  lmi: 3
