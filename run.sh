#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the bundled default (no hardware).
#
# Now (issues 2-3): starts refmap-sim on the corridor-glass scene, records the scanner stream with
# refmap-capture through the real SCIP client for a few seconds, and decodes the capture with
# refmap-scip-dump. Later issues replace this with `refmapd --mode sim`.
set -euo pipefail
cd "$(dirname "$0")"
duration=${1:-5}
./scripts/install-deps.sh
./scripts/build.sh
bin=build/bin
port=${REFMAP_SIM_PORT:-10940}
out=${REFMAP_RUN_DIR:-build/run}
mkdir -p "$out"

"$bin/refmap-sim" --scene config/scenes/corridor-glass.yaml --listen "127.0.0.1:$port" \
  --truth "$out/truth.json" &
sim=$!
trap 'kill $sim 2>/dev/null || true' EXIT
sleep 0.5
echo "run.sh: recording $duration s of NE scans from refmap-sim on 127.0.0.1:$port"
"$bin/refmap-capture" --scanner "127.0.0.1:$port" --duration "$duration" --output "$out/session.refcap"
echo "run.sh: decoded replies:"
"$bin/refmap-scip-dump" "$out/session.refcap" | tail -n 5
echo "run.sh: capture in $out/session.refcap, ground truth in $out/truth.json"
