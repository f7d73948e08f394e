# tether: `make run` runs the paper's scenario end to end; `make test` runs the suite.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
RUNS   ?= runs
DORA   ?= .venv-dora
ARGS   ?=
JOBS   ?= 2
XDIST  := -n $(JOBS) --dist loadgroup

.PHONY: help venv run test test-fast check lint docs proto bench bench-dora sim clean reliability

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-10s %s\n", $$1, $$2}'

# compileall writes the sources' bytecode even where PYTHONDONTWRITEBYTECODE is set, so that no
# process compiles them again (about 0.2 s of each one's start-up); tether.warm fills numba's cache
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test,lint,plots]'
	$(BIN)/python -m compileall -q tether agents world monitor
	$(BIN)/python -m tether.warm
	touch $(STAMP)

venv: $(STAMP) ## create .venv and install the project with its test tools

SCENARIO ?= paper-rng

run: $(STAMP) ## run the paper's scenario (SCENARIO=paper-rng) in separate processes; writes runs/SCENARIO.mcap
	mkdir -p $(RUNS)
	$(BIN)/tether run $(SCENARIO) --agents 2 --out $(RUNS)/$(SCENARIO).mcap --summary $(RUNS)/$(SCENARIO).json $(ARGS)

sim: $(STAMP) ## the same scenario in-process (no bus); writes runs/SCENARIO-sim.json
	mkdir -p $(RUNS)
	$(BIN)/tether sim $(SCENARIO) --summary $(RUNS)/$(SCENARIO)-sim.json $(ARGS)

lint: $(STAMP) ## ruff, the import contracts (core -> wire -> processes), mypy on every package
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python tools/lint_imports.py
	$(BIN)/python tools/typecheck.py

docs: $(STAMP) ## the README's summary and figures from fresh runs of paper-rng and paper (tools/docs.py)
	$(BIN)/python tools/docs.py --runs $(RUNS) $(ARGS)

proto: $(STAMP) ## regenerate monitor/log/tether_pb2.py (and its types, .pyi) from monitor/log/tether.proto
	$(BIN)/python -m grpc_tools.protoc -I monitor/log --python_out=monitor/log --pyi_out=monitor/log monitor/log/tether.proto

test: lint ## lint (once), then the suite but the slow tier and the fault tiers (make reliability), on JOBS=2 workers
	$(BIN)/python -m pytest -m "not slow and not reliability" $(XDIST) $(ARGS)

check: lint ## the edit loop: lint, then the unit tests (no process, no network, nothing slow) on JOBS=2 workers, to the first failure
	$(BIN)/python -m pytest -m "not process and not network and not slow and not reliability" -q -x $(XDIST) $(ARGS)

test-fast: $(STAMP) ## unit tests only
	$(BIN)/python -m pytest -m "not process and not network and not slow and not reliability" $(ARGS)

reliability: $(STAMP) ## the fault and bad-input tests, then the slow tier; docs/reliability.md from their reports
	$(BIN)/python tools/reliability.py $(ARGS)

bench: $(STAMP) ## benchmarks; writes bench/results/*.json
	$(BIN)/python -m bench.steering
	$(BIN)/python -m bench.micro
	$(BIN)/python -m bench.live
	$(BIN)/python -m bench.group
	$(BIN)/python -m bench $(ARGS)
	$(BIN)/python -m bench.plot

$(DORA)/.installed:
	$(PYTHON) -m venv $(DORA)
	$(DORA)/bin/pip install --quiet dora-rs==1.1.0 dora-rs-cli==1.1.0 numpy
	touch $@

bench-dora: $(STAMP) $(DORA)/.installed ## the ceiling's exchange on dora-rs 1.1 (its own venv); writes bench/results/dora.json
	$(BIN)/python -m bench.dora --dora $(DORA)/bin/dora $(ARGS)
	$(BIN)/python -m bench.plot

clean: ## remove the venvs, runs and caches
	rm -rf $(VENV) $(DORA) $(RUNS) .pytest_cache .hypothesis build *.egg-info
