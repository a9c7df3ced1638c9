# sphflow: `make run` sets everything up and runs the Sod experiment; `make test` tests it.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
# unit tests: kernels, neighbours, integrator, EOS, Riemann, volume solvers, surface helpers,
# config composition, the package's layers
FAST   := tests/test_kernels.py tests/test_neighbours.py tests/test_integrator.py tests/test_eos.py \
          tests/test_riemann.py tests/test_volume_solvers.py tests/test_surface_units.py \
          tests/test_cli.py::test_compose_time_errors tests/test_cli.py::test_build_time_errors \
          tests/test_cli.py::test_overrides_from_the_issue_compose tests/test_architecture.py

.PHONY: help install run test test-fast test-full bench bench-engine analysis lint clean clean-cache

help:  ## this list
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | expand -t 14

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	@touch $(STAMP)

install: $(STAMP)  ## create .venv and install sphflow with its test tools

run: $(STAMP)  ## run the Sod experiment; prints where run.nc and the picture went
	$(BIN)/python -m sphflow +experiment=sod

# three workers on two cores: a worker waits while another process compiles a kernel it needs
# (engine.jit.CacheLock) or while its subprocesses and dask workers start; the third keeps
# both cores busy (cold cache 2026-12-18: 9:10 with -n 2, 7:59 with -n 3 --dist worksteal)
XDIST  := -n 3 --dist worksteal

test: $(STAMP)  ## the test suite on both cores (slow checks excluded)
	$(BIN)/python -m pytest $(XDIST) --durations=25

test-fast: $(STAMP)  ## unit tests only (under a minute with a warm numba cache)
	$(BIN)/python -m pytest $(FAST)

test-full: $(STAMP)  ## the suite with the slow checks
	$(BIN)/python -m pytest $(XDIST) -m "slow or not slow"

lint: $(STAMP)  ## ruff check and ruff format --check
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

bench: $(STAMP)  ## issue 18's figures beside SWIFT's: one table, printed and saved to docs/bench_table.md
	$(BIN)/python -m analysis.bench_table

bench-engine: $(STAMP)  ## speed and memory per scheme and solver (analysis/bench.py), printed and saved
	$(BIN)/python -m analysis.bench

analysis: $(STAMP)  ## the analysis sweeps at their stated size, collected, every figure rendered
	$(BIN)/python -m analysis.make_all

clean:  ## remove run outputs (keeps the numba cache)
	rm -rf runs outputs multirun .pytest_cache bench_results
	find . -path ./$(VENV) -prune -o -name '*.egg-info' -prune -exec rm -rf {} +

clean-cache:  ## remove the numba cache (compiled kernels)
	find sphflow tests -name '*.nbi' -delete -o -name '*.nbc' -delete -o -name 'sphflow-compile.lock' -delete
	rm -rf .numba_cache
