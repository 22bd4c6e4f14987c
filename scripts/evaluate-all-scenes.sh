#!/usr/bin/env bash
# Every bundled 2D scene, one after the other (never two at once: runs are real time and share
# the CPU), scored by scripts/evaluate-scene.sh with the same options, then one Markdown table
# (docs/eval.md, "The live default over every bundled scene").
#
#   scripts/evaluate-all-scenes.sh [evaluate-scene options] [--scenes "a b c"] [SPEED]
#   e.g. scripts/evaluate-all-scenes.sh --no-build             live 1x, filters on
#        scripts/evaluate-all-scenes.sh --no-build --filters off --lossless
#
# Columns: ATE (RMSE, mm), phantom fraction (%), whole-length coverage of mirrors (and metal),
# glass, walls seen only through glass and other walls (%), objects of the right kind / scene
# objects, false objects, scans dropped (run.json). `-`: the scene has no such surface.
set -euo pipefail
cd "$(dirname "$0")/.."
scenes=
speed=1
args=()
while (($#)); do
  case $1 in
    --scenes) scenes=$2; shift ;;
    --filters | --duration | --snapshots | --set | --out) args+=("$1" "$2"); shift ;;
    -*) args+=("$1") ;;
    *) speed=$1 ;;
  esac
  shift
done
if [[ -z $scenes ]]; then
  for f in config/scenes/*.yaml; do
    stem=$(basename "$f" .yaml)
    [[ $stem == *-3d ]] || scenes+=" $stem"
  done
fi

rows=()
for scene in $scenes; do
  log=$(mktemp)
  if ./scripts/evaluate-scene.sh "${args[@]}" "$scene" "$speed" >"$log" 2>&1; then
    dir=$(sed -n 's/^evaluate-scene: outputs in \([^:]*\):.*/\1/p' "$log")
    rows+=("$(jq -r --arg scene "$scene" --slurpfile run "$dir/run.json" '
      def pct: if . == null then "-" else (. * 1000 | round / 10 | tostring) end;
      [$scene, (.ate_rmse_m * 1000 | round | tostring), (.phantom_fraction | pct),
       (.coverage.mirror | pct), (.coverage.glass | pct), (.coverage.behind_glass | pct),
       (.coverage.walls | pct),
       "\([.objects[] | select(.correct)] | length) / \(.objects | length)",
       (.false_objects | length | tostring),
       ($run[0].stats.dropped | if type == "object" then .total // .scans // tostring else tostring end)]
      | "| " + join(" | ") + " |"' "$dir/eval.json")")
    echo "evaluate-all-scenes: $scene done ($dir)" >&2
  else
    rows+=("| $scene | failed: see $log |")
    echo "evaluate-all-scenes: $scene FAILED, log $log" >&2
  fi
done
echo "| scene | ATE mm | phantom % | mirror % | glass % | behind glass % | walls % | objects right | false objects | dropped |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
printf '%s\n' "${rows[@]}"
