#!/usr/bin/env bash
# The README's test command: installs dependencies, builds, runs every test (unit, integration,
# and the CAN tests inside a qemu guest). Exit code is ctest's.
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/build.sh
ctest --test-dir build --output-on-failure -j2 "$@"
