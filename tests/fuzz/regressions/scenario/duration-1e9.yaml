#scv-fuzz:must-reject
duration_s: 1e9
