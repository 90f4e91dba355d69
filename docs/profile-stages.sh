#!/bin/bash
# Run from the repository root. Where a frame's CPU time goes on lavapipe (perf, all threads):
# perf samples (4 kHz) per frame by shared object, from a 150-frame run minus a 1-frame run
# of the same render (so that loading, subdivision and pipeline compiles cancel), for Phong
# and the footprint pipeline at K = 1 with each stage. BIN picks the binary (the old one for
# "before": see docs/compare-records.sh). SCENE and SIZE pick the render.
BIN=${BIN:-target/release/anisophong}
SCENE=${SCENE:-bunny}
SIZE=${SIZE:-"256 256"}
set -- $SIZE; W=$1; H=$2
samples() { # perf.data -> "dso=count ..." for the main entries, libc's realloc and memmove apart
  perf report -i "$1" -n --no-children --sort dso,sym 2>/dev/null | grep -v '^#' | grep '%' |
    grep -v -- '--' | awk '{n=$2; d=$3; if (d=="libc.so.6" && ($5=="realloc" || $5 ~ /memmove/)) d="libc:" $5; s[d]+=n} END {for (k in s) print k, s[k]}'
}
for m in "phong|--mode phong" "K=1 geometry|--mode aniso --samples 1 --stage geometry" "K=1 storage|--mode aniso --samples 1 --stage storage"; do
  label=${m%%|*}; args=${m#*|}
  perf record -q -o /tmp/prof-long.data $BIN render samples/scenes/$SCENE.toml --width $W --height $H $args --frames 150 >/dev/null 2>&1
  perf record -q -o /tmp/prof-short.data $BIN render samples/scenes/$SCENE.toml --width $W --height $H $args --frames 1 >/dev/null 2>&1
  join -a1 -e0 -o 0,1.2,2.2 <(samples /tmp/prof-long.data | sort) <(samples /tmp/prof-short.data | sort) |
    awk -v l="$label" '{d=($2-$3)/149; if (d>=2) printf "%s|%s|%.0f\n", l, $1, d}' | sort -t'|' -k3 -nr
done
