#!/bin/bash
# Run from the repository root. Renders the configurations below with two builds and compares
# the EXRs byte for byte: the check that a change of structure (render paths, barriers,
# pipeline cache) left every image as it was. OLD: an anisophong binary of the commit before,
# e.g. git worktree add /tmp/oldtree dce2a73 && (cd /tmp/oldtree &&
# CARGO_TARGET_DIR=/tmp/oldtarget cargo build --release -p anisophong-samples --bin anisophong).
# Prints one line per configuration (same / DIFFERENT) and the count; exits 1 on a difference.
OLD=${OLD:-/tmp/oldtarget/release/anisophong}
NEW=${NEW:-target/release/anisophong}
out=$(mktemp -d)
i=0; same=0; different=0
while IFS= read -r cfg; do
  i=$((i + 1))
  $OLD render $cfg --exr "$out/old-$i.exr" > "$out/old-$i.log" 2>&1 || { echo "old failed: $cfg"; exit 2; }
  $NEW render $cfg --exr "$out/new-$i.exr" > "$out/new-$i.log" 2>&1 || { echo "new failed: $cfg"; exit 2; }
  if cmp -s "$out/old-$i.exr" "$out/new-$i.exr"; then
    same=$((same + 1)); echo "same: $cfg"
  else
    different=$((different + 1)); echo "DIFFERENT: $cfg"
  fi
done <<'CONFIGURATIONS'
teapot --width 160 --height 120 --mode phong --taa --frames 6
teapot --width 160 --height 120 --mode aniso --samples 4 --taa --frames 6
bunny --width 128 --height 128 --mode aniso --pipeline deferred --edge walk --samples 16
teapot --width 160 --height 120 --mode aniso --pipeline deferred --edge walk --samples 16 --msaa 4
teapot --width 160 --height 120 --mode aniso --pipeline deferred --edge walk --samples auto --taa --frames 4
teapot --width 160 --height 120 --mode ssaa --samples 3
teapot --width 160 --height 120 --mode aniso --samples 16 --msaa 4 --edge walk
wavy-grazing --width 160 --height 80 --mode aniso --samples 16
bunny --width 128 --height 128 --mode phong --pipeline deferred
spot --width 160 --height 120 --mode aniso --samples auto --edge walk
CONFIGURATIONS
rm -rf "$out"
echo "$same of $i the same byte for byte, $different different"
[ "$different" -eq 0 ]
