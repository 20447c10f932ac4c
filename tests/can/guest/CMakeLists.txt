# guest tests: see run-in-guest.sh
