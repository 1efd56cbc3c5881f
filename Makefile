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

# Today: the smoke scene (the benchmark snake, 10 s) until the experiment runner lands.
run: build
	$(MODEVO) sim benches/models/snake5.xml --seconds 10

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
