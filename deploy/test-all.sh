#!/usr/bin/env bash
# The README's test command: installs dependencies, builds, runs every test (unit, integration,
# and the CAN tests inside a qemu guest; arguments go to ctest), then fuzzes every parser for
# SCV_FUZZ_SECONDS per target (default 15; docs/fuzzing.md). Exit code: ctest's, else fuzz.sh's.
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/build.sh
ctest --test-dir build --output-on-failure -j2 "$@"
# ~1 min to build the fuzz targets, then one target at a time (6 x SCV_FUZZ_SECONDS)
deploy/fuzz.sh "${SCV_FUZZ_SECONDS:-15}"
