# cspr: the two commands a fresh machine needs are `make run` (main job:
# optimise the shipped default spec) and `make test` (everything CI checks).
CARGO ?= cargo
DESIGN ?= designs/prototype-mm.json
POINTS ?= designs/prototype-mm.points.json
# the default optimisation spec (make run)
SPEC ?= designs/prototype-mm-opt.json
# every optimisation spec (a "family" section) and its report (make optimise)
OPT_SPECS := $(shell grep -l '"family"' designs/*.json)
OPT_REPORTS := $(patsubst designs/%.json,reports/%.json,$(OPT_SPECS))
# and the one-page HTML report of each, beside it
OPT_PAGES := $(OPT_REPORTS:.json=.html)
# the binary, wherever cargo puts it (CARGO_TARGET_DIR is honoured)
BIN ?= $(or $(CARGO_TARGET_DIR),target)/release/cspr

# a recipe that fails (e.g. an interrupted optimisation, exit 130) leaves no
# target behind that a later make would take as up to date
.DELETE_ON_ERROR:

.PHONY: all build browser run optimise analyse workspace plots examples schemas reference test test-full mutants injected tools openscad ezdxf lint doc fmt bench bench-criterion bench-numpy clean

all: build

build:
	$(CARGO) build --release --locked

# The binary when it is missing (a report rule asked for it directly).
$(BIN):
	$(CARGO) build --release --locked

# Main job: optimise the default spec -> reports/prototype-mm-opt.json and its
# plots in reports/prototype-mm-opt/ (always rerun; `make optimise` is incremental).
run: build
	@mkdir -p reports
	$(BIN) optimise $(SPEC) --out reports/$(notdir $(SPEC))

# Every optimisation spec in designs/ -> reports/STEM.json (+ plots) and
# reports/STEM.html (the one-page report), redone only when its spec or the
# binary changed; `make -j optimise` runs them in
# parallel. Exit code 3 (no feasible design; the report says so) is a result,
# not a failure of the batch.
optimise: build
	@$(MAKE) --no-print-directory $(OPT_REPORTS) $(OPT_PAGES)

# The report is written under a temporary name and moved into place only when
# cspr finished (0, or 3: infeasible): an interrupted run leaves no report
# that a later make would take as up to date, however make itself was stopped.
reports/%.json: designs/%.json $(BIN)
	@mkdir -p reports
	@rm -f $@.part
	$(BIN) optimise $< --out $@.part --plots $(basename $@); code=$$?; \
	if [ $$code -eq 0 ] || [ $$code -eq 3 ]; then mv -f $@.part $@; else rm -f $@.part; exit $$code; fi

# The one-page HTML report of a report (cspr writes it atomically: an
# interrupted run leaves none).
reports/%.html: reports/%.json $(BIN)
	$(BIN) html $< --out $@

# Regenerate the JSON Schemas in schemas/ from the Rust types (a test checks
# that the committed files match).
schemas: build
	$(BIN) schemas --out-dir schemas

# The key reference docs/reference/{specs,reports}.md, regenerated from the
# schemas (tests/reference.rs compares them otherwise)
reference:
	CSPR_WRITE_REFERENCE=1 $(CARGO) test --release --locked --test reference

analyse: build
	@mkdir -p reports
	$(BIN) analyse $(DESIGN) --points $(POINTS) --out reports/prototype-mm.analyse.json
	@echo "wrote reports/prototype-mm.analyse.json"

# Workspace summary of the default design (grid, limits, wrench set from its spec).
workspace: build
	@mkdir -p reports
	$(BIN) workspace $(DESIGN) --out reports/prototype-mm.workspace.json --grid-out reports/prototype-mm.grid.csv
	@echo "wrote reports/prototype-mm.workspace.json and reports/prototype-mm.grid.csv"

# Figures of the default design: a profile along the central vertical line
# (like the paper's Fig. 3) and sigma_r / sigma_p maps at z = -900 mm (Figs. 2, 4).
plots: build
	@mkdir -p reports/prototype-mm
	$(BIN) profile $(DESIGN) --x 0 --y 0 --z-min -3000 --z-max -50 \
		--out reports/prototype-mm/profile.json --plot reports/prototype-mm/profile.svg
	$(BIN) map $(DESIGN) --z -900 --box2d=-1400,-1000,1400,1400 --n 241,217 \
		--out reports/prototype-mm/map.json --plot reports/prototype-mm
	@echo "wrote reports/prototype-mm/{profile.svg,sigma_r.png,sigma_p.png}"

# Refresh the figures shown in the README (deliberately committed).
examples: plots
	@mkdir -p reports/examples
	cp reports/prototype-mm/profile.svg reports/prototype-mm/sigma_r.png reports/prototype-mm/sigma_p.png reports/examples/

# The test command (.ci/run calls exactly this): format, lints, all tests
# (tests/html.rs needs the headless browser, tests/export.rs openscad and
# ezdxf: `browser`, `openscad` and `ezdxf` install them when missing).
test: lint browser openscad ezdxf
	$(CARGO) test --release --locked

# Everything `make test` runs, then the heavier tests marked #[ignore] (none
# of them is needed for a landing; each names what it adds).
test-full: test
	$(CARGO) test --release --locked -- --ignored

# The mutation pass: cargo-mutants (installed when missing) on the functions
# the current work touches, each with its tests, in a worktree of HEAD
# (tests/mutation-pass lists the groups; results in target/mutants-out/).
# Slow: about a minute per mutant on 2 cores. Not part of `make test`.
mutants:
	tests/mutation-pass

# The recorded bugs of tests/injected/*.patch, each applied and its tests
# expected to fail (src/ must be committed; every patch is taken back).
injected:
	tests/injected/replay

# rustfmt and clippy are rustup components, not crates: add them when missing
tools:
	@$(CARGO) fmt --version >/dev/null 2>&1 && $(CARGO) clippy --version >/dev/null 2>&1 || \
	{ command -v rustup >/dev/null 2>&1 || { echo "make test needs rustfmt and clippy: install them with your toolchain (rustup component add rustfmt clippy)"; exit 1; }; \
	  echo "adding the rustfmt and clippy components (rustup component add rustfmt clippy)"; rustup component add rustfmt clippy; }

# The headless browser of tests/html.rs: the Debian package chromium, added
# with apt-get when missing (as root, else through sudo); without apt-get, or
# when the install fails, make stops naming the package.
CHROMIUM ?= chromium
SUDO := $(shell [ "$$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1 && echo sudo)
browser:
	@command -v $(CHROMIUM) >/dev/null 2>&1 || { \
	  command -v apt-get >/dev/null 2>&1 || { echo "make test needs a headless browser, the Debian package chromium (no apt-get here: install chromium, or set CHROMIUM=/path/to/chromium)"; exit 1; }; \
	  echo "adding the headless browser for tests/html.rs (apt-get install -y chromium)"; \
	  { $(SUDO) apt-get update && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y chromium; } || \
	  { echo "could not install the package chromium (needed by tests/html.rs): install it, or set CHROMIUM=/path/to/chromium"; exit 1; }; \
	  command -v $(CHROMIUM) >/dev/null 2>&1 || { echo "$(CHROMIUM) still not found after apt-get install -y chromium: set CHROMIUM=/path/to/chromium"; exit 1; }; }

# tests/export.rs renders the OpenSCAD export with openscad (a Debian
# package): installed here when missing; without it that test fails naming it
openscad:
	@command -v openscad >/dev/null 2>&1 || { \
	  command -v apt-get >/dev/null 2>&1 || { echo "make test needs openscad, the Debian package openscad (tests/export.rs renders the .scad export): install it with your package manager"; exit 1; }; \
	  echo "adding openscad for tests/export.rs (apt-get install -y openscad)"; \
	  { $(SUDO) apt-get update && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y openscad; } || \
	  { echo "could not install the package openscad (needed by tests/export.rs): install it"; exit 1; }; }

# tests/export.rs audits the DXF export with ezdxf (Python): a virtualenv in
# the target directory, created with ezdxf pinned when it is missing or holds
# another version; without it that test fails naming `make ezdxf`.
EZDXF_VERSION ?= 1.4.5
VENV := $(or $(CARGO_TARGET_DIR),target)/venv
ezdxf:
	@$(VENV)/bin/python -c 'import sys, ezdxf; sys.exit(ezdxf.__version__ != "$(EZDXF_VERSION)")' 2>/dev/null || { \
	  echo "adding ezdxf for tests/export.rs ($(VENV): python3 -m venv, pip install ezdxf==$(EZDXF_VERSION))"; \
	  python3 -m venv $(VENV) && $(VENV)/bin/python -m pip install --quiet ezdxf==$(EZDXF_VERSION); } || \
	  { echo "could not install ezdxf==$(EZDXF_VERSION) into $(VENV) (needed by tests/export.rs): it needs python3 with its venv module (Debian: python3-venv) and pip's index"; exit 1; }

lint: tools
	$(CARGO) fmt --check
	$(CARGO) clippy --release --locked --all-targets -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --release --no-deps --locked

# API docs alone (target/doc/cspr/index.html), broken intra-doc links as errors.
doc:
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --no-deps --locked

fmt:
	$(CARGO) fmt

bench: build
	$(BIN) bench

# The vectorised numpy evaluation of the same 10^6-point workspace summary
# (needs python3 with numpy).
bench-numpy:
	python3 bench/numpy_workspace.py

bench-criterion:
	$(CARGO) bench --locked --bench kernels

clean:
	$(CARGO) clean
