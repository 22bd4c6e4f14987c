#!/usr/bin/env bash
# Scores the 2D TSD-SLAM on every CARMEN log under a folder (laser only, relative motions
# against the log's corrected poses; docs/eval.md "Against a CARMEN log"): one table row per log.
#
#   scripts/evaluate-carmen.sh DIR [refmap-eval carmen options...]
#   e.g. scripts/evaluate-carmen.sh ../shared/datasets --size-exp 13
# REFMAP_EVAL: the refmap-eval binary (default build/bin/refmap-eval, built when missing).
set -euo pipefail
if [[ $# -lt 1 || ! -d $1 ]]; then
  echo "usage: $0 DIR [refmap-eval carmen options...]  (DIR: a folder of .log / .log.gz files)" >&2
  exit 2
fi
dir=$1
shift
root="$(cd "$(dirname "$0")/.." && pwd)"
eval_bin=${REFMAP_EVAL:-$root/build/bin/refmap-eval}
if [[ ! -x $eval_bin ]]; then
  (cd "$root" && ./scripts/build.sh)
fi
mapfile -t logs < <(find "$dir" -type f \( -name '*.log' -o -name '*.log.gz' \) | sort)
if [[ ${#logs[@]} -eq 0 ]]; then
  echo "evaluate-carmen: no .log or .log.gz file under $dir" >&2
  exit 1
fi
printf '| %-30s | %6s | %8s | %7s | %6s | %11s | %11s | %12s | %12s |\n' log scans rejected relocal wide \
  "trans mean" "trans max" "rot mean" "rot max"
printf '| %-30s | %6s | %8s | %7s | %6s | %11s | %11s | %12s | %12s |\n' --- --- --- --- --- --- --- --- ---
status=0
for log in "${logs[@]}"; do
  name=$(basename "$log")
  if ! json=$("$eval_bin" carmen "$log" --json "$@"); then
    echo "evaluate-carmen: refmap-eval failed on $log" >&2
    status=1
    continue
  fi
  jq -r --arg name "$name" '"| \($name) | \(.scans) | \(.rejected) | \(.relocalisations) | \(.wide_searches) | \(.trans_err_mean_m * 1000 | round / 1000) m | \(.trans_err_max_m * 1000 | round / 1000) m | \(.rot_err_mean_deg * 100 | round / 100) deg | \(.rot_err_max_deg * 100 | round / 100) deg |"' <<<"$json"
done
exit $status
