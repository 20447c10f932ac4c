#!/usr/bin/env bash
# The constrained comparison (issue #16): every controller on the realistic-servo scenarios
# (config/scenarios/hil-step.yaml, hil-sine-2pi.yaml: travel +/-0.5 rad, 10 rad/s, 8 ms lag) and
# their +/-20 % cavity variants (the .variants files), in closed loop, as one Markdown table:
#   deploy/constrained-table.sh [--build DIR] [--out DIR] [--controllers a,b,...]
#                               [--scenarios hil-step,hil-sine-2pi] [--realtime]
# Columns: settling time (s; step only), overshoot (%), RMS depth error (m), peak planing force (N), max |delta| fin /
# cavitator (rad, commanded), max |d delta/dt| fin / cavitator (rad/s, commanded), the control
# steps the actuator had to clip (actuator_clipped_steps), solve time p50 / p99 (ms, in-process:
# wall clock of this machine), the controller statuses other than ok (count), the exit code.
#   --controllers  default: every controller scvbench knows (the list its scenario check prints,
#                  so a newly merged one, e.g. nmpc, is included)
#   --realtime     also runs each case through the DDS bench in real time (`scvbench run --mode
#                  realtime`, takes real time: ~2 s per run plus start-up) and adds its deadline
#                  misses and verdict
#   --build DIR    build tree with bin/scvbench (default: build)
#   --out DIR      run directories OUT/<scenario>/<variant>/<controller>[-rt]/ and OUT/constrained-table.md
#                  (default runs/constrained)
# Exit: 0 the table is complete (a diverging controller is a row, not an error); 1 a run could not
# be summarised (no summary.json); 2 bad usage.
set -u -o pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$here/build"
out="$here/runs/constrained"
controllers=""
scenarios="hil-step,hil-sine-2pi"
realtime=0
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="${2:?--build needs a value}"; shift 2 ;;
    --out) out="${2:?--out needs a value}"; shift 2 ;;
    --controllers) controllers="${2:?--controllers needs a value}"; shift 2 ;;
    --scenarios) scenarios="${2:?--scenarios needs a value}"; shift 2 ;;
    --realtime) realtime=1; shift ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) echo "constrained-table.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
scvbench="$build/bin/scvbench"
[ -x "$scvbench" ] || { echo "constrained-table.sh: $scvbench not found (build first: deploy/build.sh)" >&2; exit 2; }
command -v python3 >/dev/null || { echo "constrained-table.sh: python3 is needed to read summary.json" >&2; exit 2; }

if [ -z "$controllers" ]; then
  # The scenario check names every valid mpc.controller: "expected one of: a, b, c, got '...'".
  msg="$("$scvbench" closed-loop "$here/config/scenarios/hil-step.yaml" --set mpc.controller=/ --out "$out/.probe" 2>&1)"
  controllers="$(printf '%s\n' "$msg" | sed -n "s/.*expected one of: \(.*\), got .*/\1/p" | tr -d ' ')"
  [ -n "$controllers" ] || { echo "constrained-table.sh: could not read the controller list from: $msg" >&2; exit 2; }
fi
IFS=, read -r -a ctrl_list <<< "$controllers"
IFS=, read -r -a scen_list <<< "$scenarios"

mkdir -p "$out"
status=0
rows="$out/rows.tsv"
: > "$rows"
for scen in "${scen_list[@]}"; do
  scenario="$here/config/scenarios/$scen.yaml"
  variants="$here/config/scenarios/$scen.variants"
  if [ ! -f "$scenario" ] || [ ! -f "$variants" ]; then echo "constrained-table.sh: missing $scenario or $variants" >&2; exit 2; fi
  lineno=0
  while IFS= read -r line || [ -n "$line" ]; do
    lineno=$((lineno + 1))
    case "$line" in ''|'#'*) continue ;; esac
    name="${line%%:*}"
    args="${line#*:}"
    if [ "$name" = "$line" ] || [ -z "$name" ]; then
      echo "constrained-table.sh: $variants:$lineno: expected 'name: --set k=v ...'" >&2; exit 2
    fi
    # shellcheck disable=SC2206  # the overrides are whitespace-separated words by design
    words=($args)
    for ctrl in "${ctrl_list[@]}"; do
      dir="$out/$scen/$name/$ctrl"
      rm -rf "$dir"
      mkdir -p "$(dirname "$dir")"
      echo "== $scen/$name/$ctrl" >&2
      "$scvbench" closed-loop "$scenario" --out "$dir" "${words[@]}" --set "mpc.controller=$ctrl" > "$dir.log" 2>&1
      rc=$?
      rt_dir="-"
      rt_rc="-"
      if [ "$realtime" = 1 ]; then
        rt_dir="$dir-rt"
        rm -rf "$rt_dir"
        "$scvbench" run "$scenario" --mode realtime --quiet --out "$rt_dir" "${words[@]}" --set "mpc.controller=$ctrl" \
          > "$rt_dir.log" 2>&1
        rt_rc=$?
      fi
      printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$scen" "$name" "$ctrl" "$dir" "$rc" "$rt_dir" "$rt_rc" >> "$rows"
    done
  done < "$variants"
done

python3 - "$rows" "$realtime" > "$out/constrained-table.md" <<'PY' || status=1
import json, os, sys

rows_file, realtime = sys.argv[1], sys.argv[2] == "1"

def load(d):
    p = os.path.join(d, "summary.json")
    if not os.path.isfile(p):
        return None
    with open(p) as f:
        return json.load(f)

def num(v, fmt="%.3f"):
    return "n/a" if v is None else fmt % v

def pair(v, fmt="%.3f"):
    return "n/a" if not v else "%s / %s" % (fmt % v[0], fmt % v[1])

head = ["scenario", "variant", "controller", "settling, s", "overshoot, %", "rms depth error, m", "peak planing force, N",
        "max abs delta f / c, rad", "max abs d delta/dt f / c, rad/s", "actuator clipped steps",
        "solve p50 / p99, ms", "statuses other than ok", "exit"]
if realtime:
    head += ["real time: deadline misses", "real time: verdict", "real time: exit"]
print("| " + " | ".join(head) + " |")
print("|" + " --- |" * len(head))
missing = 0
for line in open(rows_file):
    scen, variant, ctrl, d, rc, rt_dir, rt_rc = line.rstrip("\n").split("\t")
    s = load(d)
    if s is None:
        missing += 1
        cells = [scen, variant, ctrl] + ["n/a"] * 9 + [rc]
    else:
        st = s.get("solve_time_ms") or {}
        others = ", ".join("%s %d" % (k, v) for k, v in (s.get("controller_status") or {}).items() if k != "ok" and v)
        cells = [scen, variant, ctrl, num(s.get("settling_time_s")), num(s.get("overshoot_pct"), "%.2f"),
                 num(s.get("rms_depth_error_m"), "%.4f"),
                 num(s.get("peak_planing_force_N"), "%.1f"), pair(s.get("max_abs_delta_rad")),
                 pair(s.get("max_abs_delta_rate_rad_s"), "%.2f"), str(s.get("actuator_clipped_steps", "n/a")),
                 "%s / %s" % (num(st.get("p50")), num(st.get("p99"))), others or "-", rc]
    if realtime:
        r = load(rt_dir)
        if r is None:
            cells += ["n/a", "n/a", rt_rc]
        else:
            cells += [str(r.get("deadline_misses", "n/a")), str(r.get("verdict", "n/a")), rt_rc]
    print("| " + " | ".join(cells) + " |")
sys.exit(1 if missing else 0)
PY
cat "$out/constrained-table.md"
rm -rf "$out/.probe"
[ $status -ne 0 ] && echo "constrained-table.sh: some runs wrote no summary.json (see their .log next to the run directory)" >&2
exit $status
