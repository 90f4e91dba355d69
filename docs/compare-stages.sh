#!/bin/bash
# Run from the repository root. OLD: an anisophong binary built from f060ac4 (before the
# per-triangle records): git worktree add /tmp/oldtree f060ac4 && (cd /tmp/oldtree &&
# CARGO_TARGET_DIR=/tmp/oldtarget cargo build --release -p anisophong-samples --bin anisophong).
# Prints: scene round phong old-K1 geometry-K1 storage-K1 old-K16 geometry-K16 storage-K16 (GPU ms).
# Interleaved comparison: the footprint pipeline before the per-triangle records (old binary)
# and after (new binary, both stages), K = 1 (phong quadratic) and K = 16, 20 frames each.
OLD=${OLD:-/tmp/oldtarget/release/anisophong}
NEW=${NEW:-target/release/anisophong}
med() { "$@" --frames 20 | sed -E 's/.*median ([0-9.]+).*/\1/'; }
for sc in "samples/scenes/wavy-grazing.toml 320 160" "samples/scenes/teapot.toml 320 240" "samples/scenes/bunny.toml 256 256" "samples/scenes/dense-grid.toml 160 100"; do
  set -- $sc; s=$1; w=$2; h=$3
  for r in 1 2 3; do
    p=$(med $NEW render $s --width $w --height $h --mode phong)
    o1=$(med $OLD render $s --width $w --height $h --mode phong --normals quadratic)
    g1=$(med $NEW render $s --width $w --height $h --mode phong --normals quadratic --stage geometry)
    s1=$(med $NEW render $s --width $w --height $h --mode phong --normals quadratic --stage storage)
    o16=$(med $OLD render $s --width $w --height $h --mode aniso --samples 16)
    g16=$(med $NEW render $s --width $w --height $h --mode aniso --samples 16 --stage geometry)
    s16=$(med $NEW render $s --width $w --height $h --mode aniso --samples 16 --stage storage)
    echo "$(basename $s .toml) $r $p $o1 $g1 $s1 $o16 $g16 $s16"
  done
done
