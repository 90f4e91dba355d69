# Anisophong: `make demo` renders the default scene, `make test` runs every check.
# Both first install what is missing (`make deps`).
SHELL := /bin/bash
CARGO ?= cargo
DEBS := mesa-vulkan-drivers vulkan-validationlayers libvulkan1 libshaderc-dev glslang-dev spirv-tools fonts-dejavu-core xvfb xauth
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
BIN := target/release/anisophong

.PHONY: deps build demo grazing bench bench-quick deferred-check stability stages large engine-loop test fmt clippy

deps:
	@missing=""; for p in $(DEBS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; \
	fi
	@command -v $(CARGO) >/dev/null || { echo "cargo not found: install Rust from https://rustup.rs"; exit 1; }
	@$(CARGO) fmt --version >/dev/null 2>&1 || rustup component add rustfmt
	@$(CARGO) clippy --version >/dev/null 2>&1 || rustup component add clippy

build: deps
	$(CARGO) build --release --workspace

demo: build
	@mkdir -p out
	$(BIN) render teapot --mode gouraud --out out/teapot-gouraud.png --stats out/teapot-gouraud.json --frames 10
	$(BIN) render teapot --mode phong --out out/teapot-phong.png --stats out/teapot-phong.json --frames 10
	$(BIN) render teapot --mode aniso --samples 16 --out out/teapot-aniso.png --exr out/teapot-aniso.exr --stats out/teapot-aniso.json --frames 10
	$(BIN) render textured-plane --mode aniso --samples 16 --out out/textured-plane-aniso.png --stats out/textured-plane-aniso.json --frames 10
	@echo "images: out/teapot-gouraud.png out/teapot-phong.png out/teapot-aniso.png out/textured-plane-aniso.png (+ .json stats, out/teapot-aniso.exr)"

grazing: build
	@mkdir -p out
	$(CARGO) run --release -q -p anisophong-samples --bin grazing -- --out docs/grazing.png --frames 20

# The speed/accuracy benchmark: docs/tradeoff.{csv,json,png}, contact sheets,
# docs/benchmarks/tradeoff.md and textures.md, BENCHMARKS.md's trade table.
bench: build
	$(CARGO) run --release -q -p anisophong-samples --bin bench

# A smoke run (under a minute): out/bench-quick/tradeoff.csv with a row per method.
bench-quick: build
	$(CARGO) run --release -q -p anisophong-samples --bin bench -- --quick

# The deferred pipeline's criteria on this device (issue 26: deferred walking against SSAA
# and forward walking, in one run): out/deferred-check/deferred-verdict.md. On a machine with
# several devices, DEVICE=NAME picks the one whose name contains NAME.
deferred-check: build
	$(CARGO) run --release -q -p anisophong-samples --bin bench -- --deferred-check $(if $(DEVICE),--device "$(DEVICE)")

# The footprint pipeline's two stages against Phong, on every shipped scene and a dense grid.
stages: build
	$(CARGO) run --release -q -p anisophong-samples --bin stages

# The game loop's cost per frame at 1 to 10,000 instances: docs/engine-loop.md.
engine-loop: build
	$(CARGO) build --release -q -p anisophong-samples --example engine_loop
	bash docs/engine-loop.sh

# Scenes past one descriptor range (600k and 2M triangles): docs/large-scenes.md.
large: build
	bash docs/large-scenes.sh

# The numerical-stability report: docs/stability.md and docs/stability-bary.png.
stability: build
	$(CARGO) run --release -q -p anisophong-tests --bin stability-report

fmt:
	$(CARGO) fmt --all -- --check

# The workspace with every feature (the tests' engine internals, the research examples), and
# the engine alone as a library caller gets it (its default features).
clippy:
	$(CARGO) clippy --release --workspace --all-targets --all-features -- -D warnings
	$(CARGO) clippy --release -p anisophong --lib -- -D warnings

test: deps fmt clippy
	ANISOPHONG_VALIDATION=1 $(CARGO) test --release --workspace --all-features
	$(MAKE) --no-print-directory bench-quick
	@rows=$$(tail -n +2 out/bench-quick/tradeoff.csv | wc -l); \
	if [ "$$rows" -lt 68 ]; then echo "bench-quick: $$rows rows in out/bench-quick/tradeoff.csv, expected one per method (68)"; exit 1; fi; \
	echo "bench-quick: $$rows rows (one per method) in out/bench-quick/tradeoff.csv"
