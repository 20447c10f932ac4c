#!/usr/bin/env bash
# Fuzzes every parser of the bench (tests/fuzz, docs/fuzzing.md):
#   deploy/fuzz.sh [SECONDS_PER_TARGET]      (default 20; 0 = replay the regression inputs only)
# configures and builds build-fuzz/ with clang (libFuzzer, AddressSanitizer, UndefinedBehavior-
# Sanitizer), replays every input of tests/fuzz/regressions/<target>/, then fuzzes each target for
# SECONDS_PER_TARGET, one at a time, from seeds made of the repository's own files. Any finding (an
# uncaught exception, a crash, a sanitizer report, a broken contract, a timeout, an out-of-memory)
# fails the script, which prints the reproducer's path and the command that replays it.
# SCV_FUZZ_JOBS: parallel compile jobs (default: the number of cores).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

SECONDS_PER_TARGET=${1:-20}
if ! [[ $SECONDS_PER_TARGET =~ ^[0-9]+$ ]]; then
  echo "usage: deploy/fuzz.sh [SECONDS_PER_TARGET]  (a whole number of seconds, 0 = regressions only)" >&2
  exit 2
fi
TARGETS=(scenario vehicle sdpa dbc candump simulate_csv)
BUILD=$ROOT/build-fuzz
# Limits of every execution. A parse of at most MAX_LEN bytes stays far below the bench's own
# limits (recordings 1 GiB, an SDP solve 4 GiB, both checked before anything is allocated): one
# allocation above 1 GiB or an RSS above 2 GiB (ASan's shadow memory included) is a finding, and so
# is one input taking more than 10 s.
LIMITS=(-rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10)
MAX_LEN=16384

for tool in clang clang++; do
  if ! command -v "$tool" >/dev/null; then
    echo "fuzz: $tool not found (deploy/install-deps.sh installs clang)" >&2
    exit 1
  fi
done
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache); fi
echo "fuzz: building $BUILD (clang, libFuzzer + ASan + UBSan)"
mkdir -p "$BUILD"
cmake -S . -B "$BUILD" -DSCV_FUZZ=ON -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=Debug "${launcher[@]}" >"$BUILD/configure.log" 2>&1 ||
  { cat "$BUILD/configure.log" >&2; exit 1; }
cmake --build "$BUILD" --target fuzzers -j"${SCV_FUZZ_JOBS:-$(nproc)}" >"$BUILD/build.log" 2>&1 ||
  { tail -50 "$BUILD/build.log" >&2; exit 1; }

# Seeds: the repository's own files of each format, copied fresh (the corpus a run grows is thrown
# away with them: a run starts from the same seeds every time and leaves nothing big behind).
seeds() {
  local t=$1 dir=$BUILD/seeds/$1
  case $t in
    scenario)
      cp config/scenarios/*.yaml "$dir"/
      # the scenarios with the --set overrides of their variants (config/scenarios/*.variants)
      local v name rest yaml n=0
      for v in config/scenarios/*.variants; do
        yaml=${v%.variants}.yaml
        while IFS= read -r line; do
          [[ $line =~ ^[[:space:]]*# || ! $line =~ : ]] && continue
          name=${line%%:*}
          rest=${line#*:}
          [[ $rest == *--set* ]] || continue
          n=$((n + 1))
          { cat "$yaml"; echo "--set"; sed 's/--set /\n/g' <<<"$rest" | sed '/^[[:space:]]*$/d; s/^ *//; s/ *$//'; } \
            >"$dir/variant-$n-$name.yaml"
        done <"$v"
      done
      { cat config/scenarios/step.yaml; printf -- '--set\nmpc.controller=lmi-fcv\nmpc.horizon=3\nmode=realtime\n'; } \
        >"$dir/step-lmi-fcv-set.yaml"
      ;;
    vehicle)
      cp config/vehicle.yaml "$dir"/
      { cat config/vehicle.yaml; printf -- '--set\nvehicle.V=60\ncavity.model=fixed\nintegrator.dt=0.001\n'; } \
        >"$dir/vehicle-set.yaml"
      ;;
    sdpa) cp tests/fuzz/seeds/sdpa/* "$dir"/ ;;
    dbc) cp config/can/*.dbc "$dir"/ ;;
    candump) cp tests/can/data/*.log "$dir"/ ;;
    simulate_csv) cp tests/fuzz/seeds/simulate_csv/* "$dir"/ ;;
  esac
}

# Prints a finding and the command that reproduces it.
finding() {
  local t=$1 input=$2 log=$3
  echo "fuzz: FINDING in $t: reproducer $input" >&2
  grep -E "ERROR|SUMMARY|contract broken|terminate|what\(\)|Test unit written" "$log" | head -20 >&2 || true
  echo "fuzz:   replay: SCV_FUZZ_REPLAY=1 $BUILD/bin/fuzz_$t ${LIMITS[*]} $input" >&2
  echo "fuzz:   full log: $log" >&2
}

failed=0
rm -rf "$BUILD/seeds" "$BUILD/corpus" "$BUILD/logs" "$BUILD/tmp"
mkdir -p "$BUILD/logs" "$BUILD/tmp"
# the targets' scratch files (tests/fuzz/fuzz_support.hpp), left behind by a target that crashes
export TMPDIR=$BUILD/tmp
for t in "${TARGETS[@]}"; do
  bin=$BUILD/bin/fuzz_$t
  regs=$ROOT/tests/fuzz/regressions/$t
  mkdir -p "$BUILD/seeds/$t" "$BUILD/corpus/$t" "$BUILD/findings/$t"
  seeds "$t"
  # 1. every regression input, one process each (the failing one is named)
  nreg=0
  for input in "$regs"/*; do
    [ -f "$input" ] || continue
    nreg=$((nreg + 1))
    log=$BUILD/logs/$t-regression-$(basename "$input").log
    if ! SCV_FUZZ_REPLAY=1 "$bin" "${LIMITS[@]}" "$input" >"$log" 2>&1; then
      finding "$t" "$input" "$log"
      failed=1
    fi
  done
  if [ "$nreg" -eq 0 ]; then
    echo "fuzz: no regression input in $regs" >&2
    failed=1
  fi
  line="fuzz: $t: $nreg regression inputs replayed"
  # 2. fuzzing from the seeds and the regression inputs; new inputs go to corpus/<target>
  if [ "$SECONDS_PER_TARGET" -gt 0 ]; then
    log=$BUILD/logs/$t.log
    if "$bin" "${LIMITS[@]}" -max_len=$MAX_LEN -max_total_time="$SECONDS_PER_TARGET" -print_final_stats=1 \
      -artifact_prefix="$BUILD/findings/$t/" "$BUILD/corpus/$t" "$BUILD/seeds/$t" "$regs" >"$log" 2>&1; then
      execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
      cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1)
      line+=", fuzzed ${SECONDS_PER_TARGET} s: ${execs:-?} executions, ${cov:-cov: ?}, $(ls "$BUILD/corpus/$t" | wc -l) new inputs"
    else
      artifact=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -1)
      finding "$t" "${artifact:-"(no artifact written; see the log)"}" "$log"
      failed=1
    fi
  fi
  echo "$line"
done
rm -rf "$BUILD/seeds" "$BUILD/corpus" "$BUILD/tmp"
if [ "$failed" -ne 0 ]; then
  echo "fuzz: FAILED (findings above; reproducers in $BUILD/findings/)" >&2
  exit 1
fi
echo "fuzz: no finding"
