#!/usr/bin/env bash
# One scored run of a bundled scene: refmap-sim serves it (a UTM-30LX-EW on 127.0.0.1) once
# through, refmapd maps it live through the real SCIP client and the 2D pipeline, and refmap-eval
# scores the map against the simulator's ground truth (docs/eval.md).
#
#   scripts/evaluate-scene.sh [SCENE] [SPEED]   e.g. office-mirror 2   (default: corridor-glass, 4x)
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-corridor-glass}
speed=${2:-4}
./scripts/install-deps.sh
./scripts/build.sh
bin=build/bin
out=${REFMAP_RUN_DIR:-build/run/$scene}
mkdir -p "$out"

# Any free port (REFMAP_SIM_PORT to choose one); refmap-sim writes the bound one to a port file.
port_file="$out/sim.port"
rm -f "$port_file"
"$bin/refmap-sim" --scene "config/scenes/$scene.yaml" --listen "127.0.0.1:${REFMAP_SIM_PORT:-0}" --speed "$speed" \
  --once --truth "$out/truth.json" --port-file "$port_file" -q &
sim=$!
trap 'kill $sim 2>/dev/null || true' EXIT
for _ in $(seq 200); do
  [ -s "$port_file" ] && break
  kill -0 "$sim" 2>/dev/null || { echo "evaluate-scene: refmap-sim did not start" >&2; exit 1; }
  sleep 0.05
done
[ -s "$port_file" ] || { echo "evaluate-scene: refmap-sim wrote no port file in 10 s" >&2; exit 1; }
port=$(cat "$port_file")
echo "evaluate-scene: refmap-sim serves config/scenes/$scene.yaml on 127.0.0.1:$port at ${speed}x real time"
echo "evaluate-scene: refmapd maps it live until the trajectory ends (Ctrl-C stops early and still writes the map)"
"$bin/refmapd" --scanner "127.0.0.1:$port" --stop-on-disconnect --http off --output-dir "$out"
wait "$sim" 2>/dev/null || true
echo
echo "evaluate-scene: the map against the ground truth:"
"$bin/refmap-eval" --truth "$out/truth.json" --run "$out"
echo
echo "evaluate-scene: outputs in $out: map.pgm + map.yaml (ROS map_server), trajectory.json, run.json"
