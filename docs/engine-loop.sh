#!/usr/bin/env bash
# The game loop's cost per frame (docs/benchmarks/game-loop.md, "A game loop: per-frame inputs"): the
# engine_loop example (samples/examples/engine_loop.rs) at 1, 100, 1,000 and 10,000 instances,
# in phong and in aniso with --samples auto --edge walk, 320 x 240, without the validation layer
# (its per-call checks are a cost of their own, measured on the last two rows). Writes
# docs/engine-loop.md: the CPU ms per frame (making and writing the inputs, recording,
# submitting), the GPU ms of the draw (timestamps), the uploads and the last frame's difference
# from a fresh render. Any failure stops it.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/examples/engine_loop}
OUT=${OUT:-out/engine-loop}
mkdir -p "$OUT"
report=docs/engine-loop.md
{
  echo "<!-- written by docs/engine-loop.sh; do not edit -->"
  echo "| instances | mode | frames | triangles drawn | draw calls | CPU ms median (min, max) | GPU ms median | mesh uploads | uploads after frame 1 | last frame vs fresh render |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
} > "$report.tmp"
run() {
  local n=$1 frames=$2 label=$3; shift 3
  local json="$OUT/$n-${label// /-}.json"
  "$BIN" --instances "$n" --frames "$frames" "$@" --stats "$json" > /dev/null
  python3 - "$json" "$label" <<'PY' | tee -a "$report.tmp"
import json, sys
s = json.load(open(sys.argv[1]))
c, g = s["cpu_ms"], s["gpu_ms"]
gpu = f"{g['median']:.1f}" if g else "n/a"
print(f"| {s['instances']:,} | {sys.argv[2]} | {s['frames']} | {s['triangles_drawn']:,} | "
      f"{s['last_frame_record']['draw_calls']} | {c['median']:.2f} ({c['min']:.2f}, {c['max']:.2f}) | {gpu} | {s['mesh_uploads']} | "
      f"{s['scene_uploads']} | {s['last_frame_max_diff']:.1e} |")
PY
}
for n in 1 100 1000 10000; do
  frames=60
  [ "$n" -eq 10000 ] && frames=10
  run "$n" "$frames" "phong" --mode phong
  run "$n" "$frames" "aniso auto walk" --mode aniso --samples auto --edge walk
done
run 1000 60 "phong, validation on" --mode phong --validation
run 1000 60 "aniso auto walk, validation on" --mode aniso --samples auto --edge walk --validation
device=$(python3 -c "import json; print(json.load(open('$OUT/1000-phong.json'))['device'])")
{
  echo ""
  echo "Device: $device; 320 x 240; two frames in flight; the first frame (warm-up) is not counted."
} >> "$report.tmp"
mv "$report.tmp" "$report"
echo "wrote $report"
