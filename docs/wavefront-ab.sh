#!/bin/bash
# Run from the repository root after `cargo build --release`. The deferred candidate walk's
# two structures timed against each other on the four real meshes at the bench's sizes: per
# configuration, five interleaved rounds of `anisophong render ... --frames 6` with
# --deferred-passes wavefront and fused, each run's fastest frame, the fastest of the five
# rounds (this machine is shared and noisy: the minimum, and only the ratio within a line).
# Prints: scene, options | wavefront ms | fused ms | wavefront / fused.
B=${B:-target/release/anisophong}
m() { grep -o 'min [0-9.]*' | head -1 | cut -d' ' -f2; }
mn() { printf '%s\n' "$@" | sort -g | head -1; }
for scene in "teapot 320 240" "bunny 256 256" "spot 256 256" "suzanne 256 256"; do
  set -- $scene
  for samples in "auto --max-samples 16" "16"; do
    args="samples/scenes/$1.toml --width $2 --height $3 --mode aniso --pipeline deferred --edge walk --frames 6 --samples $samples"
    wf=(); fu=()
    for round in 1 2 3 4 5; do
      wf+=($($B render $args --deferred-passes wavefront 2>&1 | m))
      fu+=($($B render $args --deferred-passes fused 2>&1 | m))
    done
    a=$(mn "${wf[@]}"); b=$(mn "${fu[@]}")
    echo "$1 --samples $samples | $a | $b | $(python3 -c "print(round($a / $b, 2))")"
  done
done
