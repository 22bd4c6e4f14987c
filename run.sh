#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the bundled default (no hardware).
#
# Now (issues 2-4): refmap-sim serves the corridor-glass scene (a UTM-30LX-EW on 127.0.0.1), refmapd
# maps it live through the real SCIP client and 2D pipeline (Pre-Filter, TSD-SLAM), and refmap-eval
# scores the map against the simulator's ground truth. Issue 5 turns this into `refmapd --mode sim`.
#
#   ./run.sh [SCENE] [SPEED]     e.g. ./run.sh office-mirror 2   (default: corridor-glass, 4x)
set -euo pipefail
cd "$(dirname "$0")"
scene=${1:-corridor-glass}
speed=${2:-4}
./scripts/install-deps.sh
./scripts/build.sh
bin=build/bin
port=${REFMAP_SIM_PORT:-10940}
out=${REFMAP_RUN_DIR:-build/run/$scene}
mkdir -p "$out"

echo "run.sh: refmap-sim serves config/scenes/$scene.yaml on 127.0.0.1:$port at ${speed}x real time"
"$bin/refmap-sim" --scene "config/scenes/$scene.yaml" --listen "127.0.0.1:$port" --speed "$speed" \
  --once --truth "$out/truth.json" -q &
sim=$!
trap 'kill $sim 2>/dev/null || true' EXIT
sleep 0.5
echo "run.sh: refmapd maps it live until the trajectory ends (Ctrl-C stops early and still writes the map)"
"$bin/refmapd" --scanner "127.0.0.1:$port" --stop-on-disconnect --output-dir "$out"
wait "$sim" 2>/dev/null || true
echo
echo "run.sh: the map against the ground truth:"
"$bin/refmap-eval" --truth "$out/truth.json" --run "$out"
echo
echo "run.sh: outputs in $out: map.pgm + map.yaml (ROS map_server), trajectory.json, run.json"
