#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the bundled default (no hardware):
# refmapd in mode sim. refmapd starts refmap-sim on the corridor-glass scene (a simulated
# UTM-30LX-EW on loopback, driven through a corridor with a glass facade and a lab with a
# mirror), maps it live through the real SCIP client and 2D pipeline, and serves the map.
#
#   ./run.sh [--duration S] [--scene NAME] [--speed X] [--http ADDR:PORT]   (Ctrl-C stops)
#
# Other arguments go to refmapd as they are (refmapd --help). A scored batch run of a scene:
# scripts/evaluate-scene.sh.
set -euo pipefail
cd "$(dirname "$0")"
http=127.0.0.1:8080
scene=corridor-glass  # refmapd's default (sim.scene)
args=()
while (($#)); do
  case $1 in
    --http) http=$2; shift 2 ;;
    --scene) scene=$2; args+=("$1" "$2"); shift 2 ;;
    --scene=*) scene=${1#--scene=}; args+=("$1"); shift ;;
    *) args+=("$1"); shift ;;
  esac
done
./scripts/install-deps.sh
./scripts/build.sh
out=build/run/sim
mkdir -p "$out"
base="http://$http/api/v1"
cat <<MSG

run.sh: refmapd maps the $scene scene from refmap-sim; open while it runs:
  live page (open this first)          http://$http/
  map (PNG, refresh to watch it grow)  $base/map.png
  status (JSON)                        $base/status
  Foxglove (Open connection, WebSocket) ws://$http/foxglove
  live updates (WebSocket)             ws://$http/api/v1/live    e.g. build/bin/refmap-pull --url http://$http live --map-out map.png
  map for ROS map_server               $base/map.pgm  $base/map.yaml
Ctrl-C stops; the final map, trajectory and run statistics go to $out/.

MSG
exec build/bin/refmapd --mode sim --http "$http" --output-dir "$out" "${args[@]}"
