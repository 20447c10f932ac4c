#!/usr/bin/env bash
# The README's main job: installs dependencies, builds, runs the paper's controller (lmi-fcv, N = 3)
# on the default scenario (1 m depth step) end to end through the four services in lockstep,
# prints the run's summary and renders its report (PNG figures and Table 2).
# Extra arguments go to `scvbench run` (e.g. --mode realtime, --set mpc.controller=baseline).
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/build.sh
out=runs/step-$(date +%Y%m%d-%H%M%S)
rc=0
build/bin/scvbench run config/scenarios/step.yaml --set mpc.controller=lmi-fcv --out "$out" "$@" || rc=$?
# bad input (2) left nothing to summarise; a failed run (1) still has its summary and recordings
[ "$rc" -eq 2 ] && exit 2
build/bin/scvbench report "$out" --out "$out/report" --title "1 m depth step" >/dev/null
echo
build/bin/scvbench summary "$out"
echo "figures: $out/report/overview.png; recordings: $out (one CSV per topic)"
exit "$rc"
