# modevo — two commands on a fresh Debian machine:
#   make run    install what is missing, build, run the default quick experiment
#   make test   install what is missing, build, check formatting and lints, run every test
SHELL := /bin/bash
CARGO ?= cargo
MODEVO := target/release/modevo

.PHONY: all deps build run test test-python python test-cluster lint bench fuzz clean

all: build

deps:
	@bash scripts/install-deps.sh

build: deps
	$(CARGO) build --release

# The quick experiment end to end (configs/quick.toml, ~4.5 min on 2 cores) into a new
# time-stamped folder under runs/, then its report (figures, tables, renders, index.html).
RUN_STAMP := $(shell date +%Y%m%d-%H%M%S)
RUN_DIR ?= runs/quick-$(RUN_STAMP)
run: build
	$(MODEVO) run --config configs/quick.toml --out $(RUN_DIR)
	$(MODEVO) report $(RUN_DIR) --out $(RUN_DIR)/report
	@echo "robots: $(RUN_DIR)/run_000/robots/   report (plots, renders, summary): $(RUN_DIR)/report/"
	@echo "open in a browser: $(RUN_DIR)/report/index.html"

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --workspace --all-targets -- -D warnings

test: deps lint
	$(CARGO) test --release --no-fail-fast
	@if [ -e MUJOCO_LOG.TXT ]; then echo "MuJoCo wrote MUJOCO_LOG.TXT during the tests" >&2; exit 1; fi
	$(MAKE) --no-print-directory test-python

# The Python package (python/, docs/python.md) built into the virtual environment .venv,
# which this creates; then `source .venv/bin/activate` and `import modevo`.
python: deps
	bash scripts/python-env.sh

# pytest of the Python package against the CLI of the same tree: the binary `cargo test
# --release` builds (a no-op after `make test`'s Rust tests; `cargo build` would rebuild
# dependencies whose features differ without the dev-dependencies).
# A skipped test fails the target (-rs names it and why): the packages the tests import are
# installed by scripts/python-env.sh, so a skip means one is missing.
PYTEST_LOG = $(abspath $(or $(CARGO_TARGET_DIR),target))/pytest.log
test-python: python
	$(CARGO) test --release --no-run -q
	set -o pipefail; MODEVO_BIN=$(abspath $(or $(CARGO_TARGET_DIR),target))/release/modevo .venv/bin/python -m pytest python/tests -q -rs | tee $(PYTEST_LOG)
	@if tail -n 1 $(PYTEST_LOG) | grep -Eq '[0-9]+ skipped'; then echo "pytest skipped tests (SKIPPED above): a package they need is missing from .venv; scripts/python-env.sh (make python) installs it" >&2; exit 1; fi
	@if [ -e MUJOCO_LOG.TXT ]; then echo "MuJoCo wrote MUJOCO_LOG.TXT during the Python tests" >&2; exit 1; fi

# The Slurm scale-out end to end on a real one-host Slurm (root; installs slurmd, slurmctld,
# slurm-client and munge if missing): a job array, requeue and time-limit resumes.
test-cluster: deps
	CARGO=$(CARGO) bash scripts/slurm/test-cluster.sh

bench: build
	$(MODEVO) bench

# The seeded structure-aware fuzzer (docs/fuzz.md) against the release binary: genomes,
# configs, MJCF, CLI values, corrupted run folders, records edited to other valid values,
# device files, killed studies and non-finite values, 10 minutes by default. Fails on a
# crash, panic, hang, diverged study or silent acceptance (FUZZ_ARGS= to report silent
# acceptance without failing). Findings: target/fuzz/findings/.
FUZZ_SECONDS ?= 600
FUZZ_SEED ?= 1
FUZZ_JOBS ?= 1
FUZZ_ARGS ?= --fail-on-silent
# The binary and the example in one build (the example's dev-dependencies unify features,
# so building them apart would compile the crate twice).
fuzz: deps
	$(CARGO) build --release --bin modevo --example fuzz
	$(abspath $(or $(CARGO_TARGET_DIR),target))/release/examples/fuzz --seconds $(FUZZ_SECONDS) --seed $(FUZZ_SEED) --jobs $(FUZZ_JOBS) --keep $(FUZZ_ARGS)

clean:
	$(CARGO) clean
