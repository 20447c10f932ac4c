#!/usr/bin/env bash
# Reproduces the paper's Figs. 4-8 and Table 2 with one command:
#   deploy/reproduce-paper.sh [--runner closed-loop|run] [--build DIR] [--out DIR] [--figures DIR] [fig4 ... fig8]
# For each config/scenarios/paper-figN.yaml it runs every variant listed in paper-figN.variants
# ("name: --set k=v ..." per line; an empty right-hand side is the scenario as is) into
# OUT/figN/<variant>/, then `scvbench report` over those runs into OUT/figN/report/, and copies the
# overview figure to FIGURES/paper-figN.png and the tables to OUT/figN/report/table2.{md,csv}.
#   --runner closed-loop  (default) the in-process golden loop (`scvbench closed-loop`): the same
#                         plant/sensor/controller/actuator objects and tick order as the lockstep
#                         bench, deterministic, no DDS
#   --runner run          the DDS bench (`scvbench run --mode lockstep`), all services built.
#                         Caveat (docs/reproduction.md): until scv_hil's scenario.resolved.yaml
#                         carries vehicle model.plant / frozen_pi*, the services would run Fig. 5's
#                         frozen variants on the nonlinear plant; such runs are detected and left
#                         out of the report (exit 1).
#   --build DIR           build tree with bin/scvbench (default: build)
#   --out DIR             default: runs/paper
#   --figures DIR         default: docs/figures (pass an empty string to skip copying)
# Exit: 0 all runs and reports done; 1 a run or report failed (the others still run); 2 bad usage.
set -u -o pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
runner=closed-loop
build="$here/build"
out="$here/runs/paper"
figures="$here/docs/figures"
figs=()
while [ $# -gt 0 ]; do
  case "$1" in
    --runner) runner="${2:?--runner needs a value}"; shift 2 ;;
    --build) build="${2:?--build needs a value}"; shift 2 ;;
    --out) out="${2:?--out needs a value}"; shift 2 ;;
    --figures) figures="${2-}"; shift 2 ;;
    -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
    fig[4-8]) figs+=("$1"); shift ;;
    *) echo "reproduce-paper.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ ${#figs[@]} -eq 0 ] && figs=(fig4 fig5 fig6 fig7 fig8)
case "$runner" in closed-loop|run) ;; *) echo "reproduce-paper.sh: --runner must be closed-loop or run" >&2; exit 2 ;; esac
scvbench="$build/bin/scvbench"
[ -x "$scvbench" ] || { echo "reproduce-paper.sh: $scvbench not found (build first: deploy/build.sh)" >&2; exit 2; }

status=0
mkdir -p "$out"
# Which code produced these numbers (the controllers are still being tuned: record the commit and
# any uncommitted change in the code that determines the closed loop).
{
  echo "generated: $(date -u +%Y-%m-%dT%H:%M:%SZ) by deploy/reproduce-paper.sh --runner $runner"
  echo "commit: $(git -C "$here" rev-parse HEAD 2>/dev/null || echo unknown)"
  echo "uncommitted changes in bench/{model,sdp,control,hil} and config/:"
  git -C "$here" status --short -- bench/model bench/sdp bench/control bench/hil config 2>/dev/null | sed 's/^/  /'
} > "$out/provenance.txt"
for fig in "${figs[@]}"; do
  scenario="$here/config/scenarios/paper-$fig.yaml"
  variants="$here/config/scenarios/paper-$fig.variants"
  [ -f "$scenario" ] && [ -f "$variants" ] || { echo "reproduce-paper.sh: missing $scenario or $variants" >&2; exit 2; }
  dirs=()
  lineno=0
  while IFS= read -r line || [ -n "$line" ]; do
    lineno=$((lineno + 1))
    case "$line" in ''|'#'*) continue ;; esac
    name="${line%%:*}"
    args="${line#*:}"
    if [ "$name" = "$line" ] || [ -z "$name" ]; then
      echo "reproduce-paper.sh: $variants:$lineno: expected 'name: --set k=v ...'" >&2; exit 2
    fi
    # shellcheck disable=SC2206  # the overrides are whitespace-separated words by design
    words=($args)
    dir="$out/$fig/$name"
    rm -rf "$dir"
    echo "== $fig/$name: ${words[*]:-(as is)}"
    if [ "$runner" = run ]; then
      "$scvbench" run "$scenario" --mode lockstep --quiet --out "$dir" "${words[@]}"
    else
      "$scvbench" closed-loop "$scenario" --out "$dir" "${words[@]}"
    fi
    rc=$?
    if [ $rc -ne 0 ]; then
      echo "reproduce-paper.sh: $fig/$name failed (exit $rc); its partial recording is in $dir" >&2
      status=1
    fi
    # A frozen-parameter variant is only valid if the run really used that plant: the DDS
    # services get the plant from scenario.resolved.yaml, which must then carry model.plant.
    if [ $rc -eq 0 ] && [ "$runner" = run ] && [[ "$args" == *frozen-lpv* ]] &&
       ! grep -q "plant: frozen-lpv" "$dir/scenario.resolved.yaml"; then
      echo "reproduce-paper.sh: $fig/$name: scenario.resolved.yaml lacks model.plant, so the services ran" \
           "the nonlinear plant; left out of the report (use --runner closed-loop)" >&2
      status=1
      continue
    fi
    [ -f "$dir/plant_truth.csv" ] && dirs+=("$dir")
  done < "$variants"
  [ ${#dirs[@]} -gt 0 ] || { status=1; continue; }
  title="$(sed -n 's/^description: *//p' "$scenario" | head -1)"
  # The step responses are over within ~0.3 s: plot 0.5 s of them (the table covers the whole run).
  case "$fig" in fig4|fig5|fig8) tmax=(--tmax 0.5) ;; *) tmax=() ;; esac
  if "$scvbench" report "${dirs[@]}" --out "$out/$fig/report" --title "$title" "${tmax[@]}"; then
    if [ -n "$figures" ]; then
      mkdir -p "$figures"
      cp "$out/$fig/report/overview.png" "$figures/paper-$fig.png"
    fi
  else
    status=1
  fi
done
# All tables in one file (pasted into docs/reproduction.md).
{
  for fig in "${figs[@]}"; do
    [ -f "$out/$fig/report/table2.md" ] || continue
    echo "### $fig"; echo; cat "$out/$fig/report/table2.md"; echo
  done
} > "$out/tables.md"
echo "reproduce-paper.sh: tables in $out/tables.md, provenance in $out/provenance.txt"
exit $status
