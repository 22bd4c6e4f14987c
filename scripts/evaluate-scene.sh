#!/usr/bin/env bash
# One scored run of a bundled scene: refmap-sim serves it (a UTM-30LX-EW on 127.0.0.1) once
# through, refmapd maps it through the real SCIP client and the pipeline, and refmap-eval scores
# the map against the simulator's ground truth (docs/eval.md, "Scored runs of the bundled scenes").
#
#   scripts/evaluate-scene.sh [options] [SCENE] [SPEED]
#
#   SCENE              a file stem in config/scenes (default corridor-glass); a *-3d scene runs
#                      the 3D path (rig.enabled, rig at the scene's constant rate, or --motor)
#   SPEED              refmap-sim's scene seconds per host second (default 1: the live default)
#   --lossless         refmap-sim --speed 0, refmapd --overload wait: every scan is mapped, in
#                      order (the lossless reference); without it the run is live (refmapd's
#                      default overload policy: a stage that falls behind drops scans)
#   --filters on|off   refmapd --filters (default on; off: the naive baseline)
#   --duration S       do not end with the trajectory: refmap-sim holds the robot at its end and
#                      refmapd stops after S seconds (a robot that stands still)
#   --snapshots "T.."  also take the served map (GET map.pgm, map.yaml, objects; with 3D map3d.bt)
#                      T seconds after refmapd starts, into DIR/snap-T, each scored against the
#                      same truth (e.g. at the moment the robot stops and after it stood still)
#   --motor            3D: the rig turns with refmap-sim's emulated servo (--motor-pty), which
#                      refmapd drives over the pty (rig.angle_source=motor, refmapd's default)
#   --set KEY=VALUE    passed to refmapd (repeatable)
#   --out DIR          output directory (default build/run/SCENE-live-SPEEDx-on, ...)
#   --no-build         use the binaries in build/bin as they are
#
# The scores go to DIR/eval.json (refmap-eval --json) and to stdout, the picture to DIR/plot.png.
set -euo pipefail
cd "$(dirname "$0")/.."

scene=corridor-glass
speed=1
lossless=0
filters=on
duration=
snapshots=
motor=0
build=1
out=
sets=()
positional=()
while (($#)); do
  case $1 in
    --lossless) lossless=1 ;;
    --filters) filters=$2; shift ;;
    --duration) duration=$2; shift ;;
    --snapshots) snapshots=$2; shift ;;
    --motor) motor=1 ;;
    --set) sets+=(--set "$2"); shift ;;
    --out) out=$2; shift ;;
    --no-build) build=0 ;;
    -h | --help) sed -n '2,26p' "$0"; exit 0 ;;
    -*) echo "evaluate-scene: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) positional+=("$1") ;;
  esac
  shift
done
((${#positional[@]} > 0)) && scene=${positional[0]}
((${#positional[@]} > 1)) && speed=${positional[1]}
case $filters in on | off) ;; *) echo "evaluate-scene: --filters on|off, not $filters" >&2; exit 2 ;; esac
file=config/scenes/$scene.yaml
[[ -f $file ]] || { echo "evaluate-scene: no scene $file" >&2; exit 2; }

if ((build)); then
  ./scripts/install-deps.sh
  ./scripts/build.sh
fi
bin=${REFMAP_BIN_DIR:-build/bin}
if ((lossless)); then
  sim_speed=0 overload=wait mode=lossless
else
  sim_speed=$speed overload=auto mode=live-${speed}x
fi
out=${out:-${REFMAP_RUN_DIR:-build/run/$scene-$mode-$filters}}
mkdir -p "$out"

# Any free port (REFMAP_SIM_PORT to choose one); refmap-sim writes the bound one to a port file.
port_file="$out/sim.port"
rm -f "$port_file"
sim_args=(--scene "$file" --listen "127.0.0.1:${REFMAP_SIM_PORT:-0}" --speed "$sim_speed" --truth "$out/truth.json"
  --port-file "$port_file" -q)
http=off
[[ -n $snapshots ]] && http=127.0.0.1:${REFMAP_HTTP_PORT:-18080}
refmapd_args=(--http "$http" --output-dir "$out" --filters "$filters"
  --overload "$overload" "${sets[@]}")
if [[ -n $duration ]]; then
  refmapd_args+=(--duration "$duration")  # refmap-sim holds the robot at the path's end
else
  sim_args+=(--once)
  refmapd_args+=(--stop-on-disconnect)
fi
if [[ $scene == *-3d ]] && ((motor)); then
  motor_pty="$out/motor.pty"
  sim_args+=(--motor-pty "$motor_pty")
  refmapd_args+=(--set rig.enabled=true --set rig.angle_source=motor --set "motor.device=$motor_pty")
elif [[ $scene == *-3d ]]; then
  refmapd_args+=(--set rig.enabled=true --set rig.angle_source=constant_rate)
elif ((motor)); then
  echo "evaluate-scene: --motor needs a 3D scene (*-3d)" >&2
  exit 2
fi

"$bin/refmap-sim" "${sim_args[@]}" &
sim=$!
trap 'kill $sim 2>/dev/null || true' EXIT
for _ in $(seq 200); do
  [ -s "$port_file" ] && break
  kill -0 "$sim" 2>/dev/null || { echo "evaluate-scene: refmap-sim did not start" >&2; exit 1; }
  sleep 0.05
done
[ -s "$port_file" ] || { echo "evaluate-scene: refmap-sim wrote no port file in 10 s" >&2; exit 1; }
port=$(cat "$port_file")
refmapd_args=(--scanner "127.0.0.1:$port" "${refmapd_args[@]}")
echo "evaluate-scene: refmap-sim serves $file on 127.0.0.1:$port (speed $sim_speed), $mode, filters $filters"
echo "evaluate-scene: refmapd maps it (Ctrl-C stops early and still writes the map)"
take_snapshots() {
  local start=$SECONDS t
  for t in $snapshots; do
    while ((SECONDS - start < t)); do sleep 0.2; done
    mkdir -p "$out/snap-$t"
    for f in map.pgm map.yaml objects; do
      curl -sf "http://$http/api/v1/$f" -o "$out/snap-$t/${f/objects/objects.json}" || true
    done
    if [[ $scene == *-3d ]]; then curl -sf "http://$http/api/v1/map3d.bt" -o "$out/snap-$t/map3d.bt" || true; fi
    echo "evaluate-scene: snapshot at ${t} s in $out/snap-$t"
  done
}
snapper=
if [[ -n $snapshots ]]; then take_snapshots & snapper=$!; fi
"$bin/refmapd" "${refmapd_args[@]}"
[[ -n $snapper ]] && { kill "$snapper" 2>/dev/null || true; }
# With --duration the simulator is still serving: SIGINT ends it and closes its truth file.
kill -INT "$sim" 2>/dev/null || true
wait "$sim" 2>/dev/null || true
echo
echo "evaluate-scene: the map against the ground truth:"
"$bin/refmap-eval" --truth "$out/truth.json" --run "$out" --json >"$out/eval.json"
# The plot draws 2D runs only.
[[ $scene == *-3d ]] || "$bin/refmap-eval" --truth "$out/truth.json" --run "$out" --plot "$out/plot.png"
for t in $snapshots; do
  [[ -d $out/snap-$t ]] || continue
  cp "$out/trajectory.json" "$out/snap-$t/"  # places the map frame (its first poses)
  echo "evaluate-scene: snapshot at ${t} s:"
  "$bin/refmap-eval" --truth "$out/truth.json" --run "$out/snap-$t" --json >"$out/snap-$t/eval.json" || true
  "$bin/refmap-eval" --truth "$out/truth.json" --run "$out/snap-$t" || true
done
echo
echo "evaluate-scene: outputs in $out: map.pgm + map.yaml (ROS map_server), trajectory.json, run.json, eval.json, plot.png (refmap-eval --plot)"
