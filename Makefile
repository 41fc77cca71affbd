# Sightline: two commands on a fresh machine with python3 and pip.
#   make        create the environment from uv.lock and run the whole pipeline
#   make test   create the environment and run the test suite
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
CORES ?= all

.PHONY: all env env-cluster run run-slurm report test test-hostile test-slurm lint format dryrun bench clean-outputs regenerate-raw

all: run

$(BIN)/snakemake: uv.lock pyproject.toml
	@$(PYTHON) -m uv --version >/dev/null 2>&1 || $(PYTHON) -m pip install --quiet uv
	$(PYTHON) -m uv sync --frozen --compile-bytecode --python $(PYTHON)
	@$(BIN)/python -m compileall -q workflow/sightline
	@touch $@

env: $(BIN)/snakemake

# the environment plus the SLURM executor plugin (the optional dependency group `cluster`)
env-cluster: env
	$(PYTHON) -m uv sync --frozen --compile-bytecode --python $(PYTHON) --extra cluster

run: env
	$(BIN)/sightline run --cores $(CORES)

# Snakemake's own report of the run: the key outputs with captions (workflow/report/)
report: run
	$(BIN)/snakemake --report reports/report.zip

dryrun: env
	$(BIN)/sightline run --cores $(CORES) --dry-run

test: env
	$(BIN)/python -m pytest -n 2 --dist loadgroup -m "not cluster and not hostile" --durations=15

# hostile inputs in one run beside the bundled sessions, and a full disk (root mounts a tmpfs;
# skipped otherwise): each fails alone, within 3 GB and 10 minutes (docs/reliability.md)
test-hostile: env
	$(BIN)/python -m pytest -p no:xdist -m hostile tests/hostile -v -s

# the pipeline on a one-node SLURM cluster brought up on this machine (root: installs
# slurm-wlm and munge when missing), compared with a local run (docs/cluster.md)
test-slurm: env-cluster
	$(BIN)/python -m pytest -p no:xdist -m cluster tests/cluster -v -s

# the whole pipeline on a SLURM cluster, through profiles/slurm (docs/cluster.md)
run-slurm: env-cluster
	$(BIN)/sightline run --profile profiles/slurm

lint: env
	$(BIN)/ruff check workflow tests scripts
	$(BIN)/ruff format --check workflow tests scripts
	$(BIN)/snakefmt --check Snakefile workflow/rules
	$(BIN)/snakemake --lint

format: env
	$(BIN)/ruff format workflow tests scripts
	$(BIN)/ruff check --fix workflow tests scripts
	$(BIN)/snakefmt Snakefile workflow/rules

bench: env
	$(BIN)/python scripts/bench_all.py

regenerate-raw: env
	$(BIN)/sightline simulate-bundle raw --truth-dir data/truth

clean-outputs:
	rm -rf intermediate reports .snakemake
