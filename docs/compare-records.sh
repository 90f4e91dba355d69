#!/bin/bash
# Run from the repository root. OLD: an anisophong binary built from 4344194 (the records in
# a storage buffer, the object in a storage buffer, the geometry stage always emitting the
# enlarged triangle): git worktree add /tmp/oldtree 4344194 && (cd /tmp/oldtree &&
# CARGO_TARGET_DIR=/tmp/oldtarget cargo build --release -p anisophong-samples --bin anisophong).
# Interleaved, 3 rounds, GPU ms medians of 20 frames: Phong (linear) and the footprint
# pipeline (hybrid, Jacobian) at K = 1 and K = 16 with each stage, old and new binary.
# Prints one line per scene and round: scene round, then for old and new: phong K1-geometry
# K1-storage K16-geometry K16-storage.
OLD=${OLD:-/tmp/oldtarget/release/anisophong}
NEW=${NEW:-target/release/anisophong}
med() { "$@" --frames 20 | sed -E 's/.*median ([0-9.]+).*/\1/'; }
for sc in "wavy-grazing 320 160" "far-sphere 128 128" "teapot 320 240" "bunny 256 256" "suzanne 256 256" "dense-grid 160 100"; do
  set -- $sc; s=samples/scenes/$1.toml; w=$2; h=$3
  for r in 1 2 3; do
    line="$1 $r"
    for bin in $OLD $NEW; do
      line="$line $(med $bin render $s --width $w --height $h --mode phong)"
      for k in 1 16; do
        for st in geometry storage; do
          line="$line $(med $bin render $s --width $w --height $h --mode aniso --samples $k --stage $st)"
        done
      done
    done
    echo "$line"
  done
done
