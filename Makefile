# cspr: the two commands a fresh machine needs are `make run` (main job on
# the shipped default design) and `make test` (everything CI checks).
CARGO ?= cargo
DESIGN ?= designs/prototype-mm.json
POINTS ?= designs/prototype-mm.points.json

.PHONY: all build run analyse test lint fmt bench bench-criterion clean

all: build

build:
	$(CARGO) build --release --locked

# Main job (for now: analyse the default design; the optimiser comes later).
run: analyse
analyse: build
	@mkdir -p reports
	./target/release/cspr analyse $(DESIGN) --points $(POINTS) --out reports/prototype-mm.analyse.json
	@echo "wrote reports/prototype-mm.analyse.json"

# The test command (.ci/run calls exactly this): format, lints, all tests.
test: lint
	$(CARGO) test --release --locked

lint:
	$(CARGO) fmt --check
	$(CARGO) clippy --release --locked --all-targets -- -D warnings

fmt:
	$(CARGO) fmt

bench: build
	./target/release/cspr bench

bench-criterion:
	$(CARGO) bench --locked --bench kernels

clean:
	$(CARGO) clean
