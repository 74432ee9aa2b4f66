#!/usr/bin/env bash
# vl3 against ParaView 5.11 (Debian's, under pvbatch and Xvfb; scripts/setup.sh paraview installs
# both) on one scene, side by side in one run: a 256^3 uint8 Marschner-Lobb volume, a 1024^2
# image, 1-voxel steps, a grey opacity ramp to 0.05, an 8-frame orbit at elevation 20, plain
# and shaded. Rounds alternate the tools; each prints the median frame of each round.
# usage: bench/paraview/compare.sh [ROUNDS] [BACKENDS]   (defaults: 2, "tbb glsl")
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
rounds=${1:-2}
backends=${2:-tbb glsl}
vl3=build/release/apps/vl3/vl3
[ -x "$vl3" ] || { echo "compare.sh: build vl3 first (scripts/setup.sh paraview)" >&2; exit 2; }
command -v pvbatch >/dev/null && command -v xvfb-run >/dev/null ||
  { echo "compare.sh: pvbatch or xvfb-run missing (scripts/setup.sh paraview installs them)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 bench/paraview/make_volume.py 256 "$work/ml256.nhdr"
scene() {  # $1: shading on (1) or off (0)
  local effects=""
  [ "$1" = 1 ] && effects=', "effects": {"shading": {"lights": [{"headlight": true}]}}'
  cat > "$work/scene$1.json" <<JSON
{"input": "$work/ml256.nhdr", "size": "1024x1024", "step": 1.0, "frames": 8,
 "camera": {"elevation": 20},
 "transfer_function": {"color": [[0, 0, 0, 0], [255, 1, 1, 1]], "opacity": [[0, 0.0], [255, 0.05]]}$effects}
JSON
}
scene 0
scene 1
median() { python3 -c 'import json,statistics,sys; print("%.3f" % statistics.median(json.loads(sys.stdin.read())))'; }
# vl3's frame: every stage but loading, the first upload and writing (ParaView writes nothing).
vl3_frames() {  # $1 backend, $2 shade
  "$vl3" render "$work/scene$2.json" --backend "$1" --out "$work/frame.png" --timings "$work/t.json" >/dev/null 2>&1
  python3 - "$work/t.json" <<'PY'
import json, sys
skip = {"load", "partition", "upload", "write"}
frames = [json.loads(line) for line in open(sys.argv[1])]
print(json.dumps([sum(v for k, v in f["stages"].items() if k not in skip) for f in frames[1:]]))
PY
}
pv_frames() {  # $1 shade
  xvfb-run -a -s "-screen 0 1280x1280x24" pvbatch bench/paraview/pv_orbit.py "$work/ml256.nhdr" 1024 "$1" 8 2>/dev/null |
    python3 -c 'import json,sys; print(json.dumps([json.loads(l) for l in sys.stdin if l.startswith("{")][-1]["seconds"][1:]))'
}
echo "| round | shading | tool | median frame s |"
echo "|---|---|---|---|"
for round in $(seq 1 "$rounds"); do
  for shade in 0 1; do
    for backend in $backends; do
      echo "| $round | $shade | vl3 $backend | $(vl3_frames "$backend" "$shade" | median) |"
    done
    echo "| $round | $shade | ParaView GPU mapper | $(pv_frames "$shade" | median) |"
  done
done
