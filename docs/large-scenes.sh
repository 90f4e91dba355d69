#!/usr/bin/env bash
# Scenes past one descriptor range (docs/benchmarks/large-scenes.md, "Scenes past one descriptor range"): each
# large scene of samples/scenes/large in phong and aniso (K = 4: geometry stage, storage stage,
# walking), validation on, 5 timed frames after a warm-up. Writes docs/large-scenes.md: GPU ms
# (median), the upload's CPU ms (records and vertex streams included), the process's peak RSS,
# and each per million triangles. Any validation message or failure stops it.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/anisophong}
OUT=${OUT:-out/large}
mkdir -p "$OUT"
report=docs/large-scenes.md
{
  echo "<!-- written by docs/large-scenes.sh; do not edit -->"
  echo "| scene | triangles | mode | GPU ms | upload ms | peak RSS MiB | GPU ms / M tri | upload ms / M tri | RSS MiB / M tri |"
  echo "|---|---|---|---|---|---|---|---|---|"
} > "$report.tmp"
device=""
for scene in grid-600k teapots-96 grid-2m; do
  for mode in "phong" "aniso --samples 4" "aniso --samples 4 --stage storage" "aniso --samples 4 --edge walk"; do
    json="$OUT/$scene.json"
    rss=$( { /usr/bin/time -f "%M" "$BIN" render "samples/scenes/large/$scene.toml" --mode $mode \
      --frames 5 --validation --stats "$json" > /dev/null; } 2>&1 | tail -1 )
    row=$(python3 - "$json" "$rss" "$scene" "$mode" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
rss = int(sys.argv[2]) / 1024
m = s["triangles"] / 1e6
gpu = s["gpu_ms"]["median_ms"]
up = s["setup"]["upload_ms"]
assert s["validation"]["errors"] == 0 and s["validation"]["warnings"] == 0, s["validation"]
print(f"| {sys.argv[3]} | {s['triangles']:,} | {sys.argv[4]} | {gpu:.1f} | {up:.0f} | {rss:.0f} | "
      f"{gpu / m:.1f} | {up / m:.0f} | {rss / m:.0f} |")
print(s["device"], file=sys.stderr)
PY
)
    echo "$row" | tee -a "$report.tmp"
  done
done
device=$(python3 -c "import json; print(json.load(open('$OUT/grid-2m.json'))['device'])")
echo "" >> "$report.tmp"
echo "Device: $device; 320 x 200; validation layer on (0 messages)." >> "$report.tmp"
mv "$report.tmp" "$report"
echo "wrote $report"
