#!/bin/bash
# The pipeline cache file's effect (issue 39, item 1): the CPU milliseconds spent creating the
# pipelines of one `render` (its stats' setup.pipeline_ms: shaderc's compiles and the driver's),
# without a cache file (`--pipeline-cache none`) and with one a first run wrote, five
# interleaved rounds each, the median and the range. Run from the repository root after
# `cargo build --release`. Mesa keeps a shader cache of its own in ~/.cache/mesa_shader_cache,
# warm in both columns alike.
BIN=${BIN:-target/release/anisophong}
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
ms() { "$BIN" render teapot --width 64 --height 48 "$@" --stats "$DIR/s.json" > /dev/null &&
  python3 -c "import json,sys; print(json.load(open('$DIR/s.json'))['setup']['pipeline_ms'])"; }
stat() { python3 -c "import statistics,sys; v=sorted(map(float,sys.argv[1:])); print(f'{statistics.median(v):.0f} ({v[0]:.0f}-{v[-1]:.0f})')" "$@"; }
echo "| technique | pipelines | without a cache file, ms | with one, ms |"
echo "|---|---|---|---|"
for t in "phong:--mode phong" "aniso K=16:--mode aniso" "deferred walk K=16:--mode aniso --pipeline deferred --edge walk" "ssaa 2x2 + taa:--mode ssaa --samples 2 --taa --frames 2"; do
  label=${t%%:*}; args=${t#*:}
  rm -f "$DIR/p.bin"; ms $args --pipeline-cache "$DIR/p.bin" > /dev/null
  cold=(); warm=()
  for r in 1 2 3 4 5; do
    cold+=("$(ms $args --pipeline-cache none)")
    warm+=("$(ms $args --pipeline-cache "$DIR/p.bin")")
  done
  n=$(python3 -c "import json; print(json.load(open('$DIR/s.json'))['setup']['pipelines_built'])")
  echo "| $label | $n | $(stat "${cold[@]}") | $(stat "${warm[@]}") |"
done
