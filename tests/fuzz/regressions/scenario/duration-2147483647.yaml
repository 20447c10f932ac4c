#scv-fuzz:must-reject
duration_s: 2147483647
