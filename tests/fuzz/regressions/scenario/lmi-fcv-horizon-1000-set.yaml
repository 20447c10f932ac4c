#scv-fuzz:must-reject
name: step
--set
mpc.controller=lmi-fcv
mpc.horizon=1000
