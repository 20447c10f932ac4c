#!/usr/bin/env bash
# The README's main job: installs dependencies, builds, runs the default scenario (1 m depth step)
# end to end through the four services, and prints where the results are.
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/build.sh
out=runs/step-$(date +%Y%m%d-%H%M%S)
build/bin/scvbench run config/scenarios/step.yaml --out "$out" "$@"
echo "results: $out (summary.json, one CSV per topic)"
