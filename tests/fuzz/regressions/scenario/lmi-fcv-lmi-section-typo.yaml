#scv-fuzz:must-reject
mpc:
  controller: lmi-fcv
  lmi:
    q_weigths: [1, 1, 1, 1]
