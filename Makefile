# modevo — two commands on a fresh Debian machine:
#   make run    install what is missing, build, run the default quick experiment
#   make test   install what is missing, build, check formatting and lints, run every test
SHELL := /bin/bash
CARGO ?= cargo
MODEVO := target/release/modevo

.PHONY: all deps build run test lint bench clean

all: build

deps:
	@bash scripts/install-deps.sh

build: deps
	$(CARGO) build --release

# The quick experiment end to end (configs/quick.toml, ~2 min on 2 cores) into a new
# time-stamped folder under runs/, then its report (figures, tables, renders).
RUN_STAMP := $(shell date +%Y%m%d-%H%M%S)
RUN_DIR ?= runs/quick-$(RUN_STAMP)
run: build
	$(MODEVO) run --config configs/quick.toml --out $(RUN_DIR)
	$(MODEVO) report $(RUN_DIR) --out $(RUN_DIR)/report
	@echo "robots: $(RUN_DIR)/run_000/robots/   report (plots, renders, summary): $(RUN_DIR)/report/"

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --all-targets -- -D warnings

test: deps lint
	$(CARGO) test --release
	@if [ -e MUJOCO_LOG.TXT ]; then echo "MuJoCo wrote MUJOCO_LOG.TXT during the tests" >&2; exit 1; fi

bench: build
	$(MODEVO) bench

clean:
	$(CARGO) clean
