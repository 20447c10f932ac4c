#scv-fuzz:must-reject
duration_s: 1
--set
duration_s=1e9
