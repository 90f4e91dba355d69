#!/bin/bash
# Run from the repository root after `cargo build --release`. Each wavefront pass's GPU time
# (`render --stats`: gpu_passes_ms, the median over 6 frames after a warm-up; the smallest of
# three runs per pass), with the visibility pass ("draw"), on the four real meshes at the
# bench's sizes, at K = 16 and with --samples auto up to 16.
B=${B:-target/release/anisophong}
out=$(mktemp -d)
for scene in "teapot 320 240" "bunny 256 256" "spot 256 256" "suzanne 256 256"; do
  set -- $scene
  for samples in "16" "auto --max-samples 16"; do
    for run in 1 2 3; do
      $B render samples/scenes/$1.toml --width $2 --height $3 --mode aniso --pipeline deferred \
        --edge walk --deferred-passes wavefront --frames 6 --samples $samples \
        --stats "$out/$run.json" > /dev/null 2>&1 || { echo "render failed: $1 $samples"; exit 1; }
    done
    python3 - "$1 --samples $samples" "$out" <<'PY'
import json, sys
runs = [json.load(open(f"{sys.argv[2]}/{i}.json")) for i in (1, 2, 3)]
names = ["draw", "pixels", "samples", "walks", "resolve"]
best = {n: min(r["gpu_passes_ms"][n]["median_ms"] for r in runs) for n in names}
total = min(r["gpu_ms"]["median_ms"] for r in runs)
print(f"| {sys.argv[1]} | " + " | ".join(f"{best[n]:.1f}" for n in names) + f" | {total:.1f} |")
PY
  done
done
