# arso: developer entry points.
#
# Rust side: rust-test, nostd, firmware, firmware-arm, bench-build, bench, callgrind, sizes.
# Python side (venv, develop, pytest, paper) and the umbrella `test`: see the section below.

VENV ?= .venv
PY = $(VENV)/bin/python
CARGO ?= cargo

# The C compiler for the firmware host test (gcc unless CC is set explicitly).
ifeq ($(origin CC),default)
CC = gcc
endif
CFLAGS ?= -std=c11 -O2 -Wall -Wextra -Werror -pedantic
# libm for the test's own sinf/cosf; the Rust staticlib itself needs no system library.
LDLIBS ?= -lm

FIRMWARE_DIR := examples/firmware
FIRMWARE_MANIFEST := $(FIRMWARE_DIR)/Cargo.toml
FIRMWARE_LIB := $(FIRMWARE_DIR)/target/release/libarso_firmware.a
FIRMWARE_TEST := $(FIRMWARE_DIR)/target/test_firmware

# Step counts whose difference gives instructions per step under callgrind.
CALLGRIND_N1 ?= 10000
CALLGRIND_N2 ?= 110000

.PHONY: rust-test nostd firmware firmware-arm firmware-arm-table bench-build bench callgrind sizes fuzz cargo-fuzz

# --- Python and umbrella targets ------------------------------------------------------------

PYTHON ?= python3
STAMP := $(VENV)/.requirements-installed

.PHONY: help test venv develop pytest explore doctest lint typecheck stubtest paper figures package-check

# This list: each documented target with the first sentence of the comment above it.
help:
	@awk '/^# / && !/^# ---/ { doc = doc " " substr($$0, 3); next } \
	     /^[A-Z_]+ *[:?]?=/ { next } \
	     /^[a-z][a-z-]*:/ && doc { split($$0, t, ":"); s = substr(doc, 2); \
	         if (match(s, /\. /)) s = substr(s, 1, RSTART); printf "  %-18s  %s\n", t[1], s } \
	     { doc = "" }' $(MAKEFILE_LIST)

# Everything CI runs: Rust tests, the no_std and firmware builds, the benches built, the
# Python package built into $(VENV) and its tests, docstring examples, lint, type check and
# stub check, and the packaging checks.
test: rust-test nostd firmware firmware-arm bench-build pytest doctest lint typecheck stubtest package-check

# $(VENV) with the pinned requirements (re-made when they change).
venv: $(STAMP)
$(STAMP): requirements.txt requirements-dev.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-dev.txt
	touch $@

# Build the extension (release) and install the package, editable, into $(VENV).
develop: venv
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --release --quiet

# The Python tests (tests/).
pytest: develop
	$(PY) -m pytest

# The property tests with fresh random examples, EXPLORE_FACTOR times as many as CI draws
# (hypothesis profile `explore` of tests/conftest.py; not part of `test`). pytest's
# `-m hypothesis` selects every @given test; EXPLORE_TESTS narrows the run to some modules.
EXPLORE_FACTOR ?= 25
EXPLORE_TESTS ?= tests
explore: develop
	EXPLORE_FACTOR=$(EXPLORE_FACTOR) HYPOTHESIS_PROFILE=explore nice -n 19 $(PY) -m pytest -q -m hypothesis \
		$(EXPLORE_TESTS)

# The Examples sections of the package's docstrings, run (the deprecated module aliases
# are left out: importing them only warns).
DEPRECATED_MODULES := place design kalman plot
doctest: develop
	$(PY) -m pytest -p no:cacheprovider --doctest-modules python/arso \
		$(foreach m,$(DEPRECATED_MODULES),--ignore=python/arso/$(m).py)

# ruff on the Python package (configuration in pyproject.toml).
lint: venv
	$(VENV)/bin/ruff check python/arso

# mypy on the Python package.
typecheck: develop
	$(PY) -m mypy python/arso
	$(PY) -m mypy --strict tests/typecheck_usage.py

# What would be published: wheel < 2 MB with both licence files and Cargo.toml's version,
# licences in the sdist and `cargo package --list`, `cargo publish --dry-run` (offline).
# Reuses the release build of `develop`.
package-check: develop
	$(PY) .ci/package_check.py

# The stub python/arso/_core.pyi against the compiled module (no allowlist: nothing to excuse).
stubtest: develop
	$(PY) -m mypy.stubtest arso._core

# The paper's experiment in simulation: figures, tables and report in out/paper.
paper: develop
	$(VENV)/bin/arso paper --out out/paper

# The figures README.md shows, docs/figures, made anew: `make paper`'s and `arso control`'s.
figures: paper
	$(VENV)/bin/arso control --quiet --out out/control
	cp out/paper/fig4.png docs/figures/fig4.png
	cp out/paper/fig5.png docs/figures/fig5.png
	cp out/paper/reaction_force.png docs/figures/reaction_force.png
	cp out/paper/summary_plot.png docs/figures/summary_plot.png
	cp out/control/move_friction.png docs/figures/control_friction.png

# --- Rust ----------------------------------------------------------------------------------

# Unit, integration, property and allocation tests, examples and benches built and run once
# in test mode; then the doctests (not part of --all-targets).
rust-test:
	$(CARGO) test --all-targets
	$(CARGO) test --doc

# The core with neither std nor alloc.
nostd:
	$(CARGO) build --no-default-features --lib

# The #![no_std] staticlib (debug: proves no std is linked, since the crate defines its own
# panic handler; release: what firmware links), then the C host test against the release
# archive, built without and with the `stability-check` feature (ARSO_INIT_REQUIRE_STABLE
# refused, then honoured). (The debug archive is not linked: on a host target the prebuilt
# `core` carries unwinding references to `rust_eh_personality` that only the optimised LTO
# build drops; embedded targets' `core` is built with panic=abort and has none.)
firmware:
	$(CARGO) build --manifest-path $(FIRMWARE_MANIFEST) --locked
	$(CARGO) build --manifest-path $(FIRMWARE_MANIFEST) --locked --release
	$(CC) $(CFLAGS) -DARSO_TEST_STABILITY_CHECK=0 -I$(FIRMWARE_DIR)/include $(FIRMWARE_DIR)/c/test_firmware.c \
		$(FIRMWARE_LIB) $(LDLIBS) -o $(FIRMWARE_TEST)
	./$(FIRMWARE_TEST)
	$(CARGO) build --manifest-path $(FIRMWARE_MANIFEST) --locked --release --features stability-check \
		--target-dir $(FIRMWARE_DIR)/target/stability-check
	$(CC) $(CFLAGS) -DARSO_TEST_STABILITY_CHECK=1 -I$(FIRMWARE_DIR)/include $(FIRMWARE_DIR)/c/test_firmware.c \
		$(FIRMWARE_DIR)/target/stability-check/release/libarso_firmware.a $(LDLIBS) -o $(FIRMWARE_TEST)-stability-check
	./$(FIRMWARE_TEST)-stability-check

# The firmware on a Cortex-M4F in QEMU: bit-exact against the host, instructions per step
# (two methods), flash/RAM/stack, no panic path (examples/firmware/arm/run.sh; installs
# Debian's ARM toolchain and QEMU when missing). Needs the package for arso.to_c.
firmware-arm: develop
	bash $(FIRMWARE_DIR)/arm/run.sh $(PY)

# The opt-level table of docs/firmware.md for the Cortex-M4F (about 8 minutes; not part of `test`).
firmware-arm-table: develop
	bash $(FIRMWARE_DIR)/arm/opt_table.sh $(PY)

# Benches use the `profiling` profile (release + debug info, so perf/callgrind can annotate).
bench-build:
	$(CARGO) bench --no-run --profile profiling

# Coverage-guided fuzzing with cargo-fuzz (`cargo install cargo-fuzz`; libFuzzer needs the
# unstable flags that RUSTC_BOOTSTRAP unlocks on a stable toolchain). Not part of `test`.
FUZZ_SECONDS ?= 60
cargo-fuzz:
	cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run step -s none corpus/step -- -max_total_time=$(FUZZ_SECONDS) -max_len=4096
	cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run constructors -s none corpus/constructors -- -max_total_time=$(FUZZ_SECONDS) -max_len=128

# Longer run of the fault-injection property tests (the fuzzing CI runs with 256 cases).
FUZZ_CASES ?= 20000
fuzz:
	ARSO_FUZZ_CASES=$(FUZZ_CASES) $(CARGO) test --release --test faults -- --nocapture

# Criterion benches (about a minute: 0.5 s warm-up and 2 s measurement each).
bench:
	$(CARGO) bench --profile profiling

# Instructions per step of the 8-state f32 estimator (valgrind).
callgrind:
	bash benches/callgrind.sh $(CALLGRIND_N1) $(CALLGRIND_N2)

# size_of the 8-state f32 estimator types (and f64 / 6 states for comparison).
sizes:
	$(CARGO) run --release --quiet --example sizes
