# tether: `make run` runs the paper's scenario end to end; `make test` runs the suite.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
RUNS   ?= runs
ARGS   ?=

.PHONY: help venv run test test-fast bench sim clean

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-10s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test,plots]'
	touch $(STAMP)

venv: $(STAMP) ## create .venv and install the project with its test tools

run: $(STAMP) ## run the paper scenario in separate processes; writes runs/paper.mcap
	mkdir -p $(RUNS)
	$(BIN)/tether run paper --agents 2 --out $(RUNS)/paper.mcap --summary $(RUNS)/paper.json $(ARGS)

sim: $(STAMP) ## run the paper scenario in-process (no bus); writes runs/paper-sim.json
	mkdir -p $(RUNS)
	$(BIN)/tether sim paper --summary $(RUNS)/paper-sim.json $(ARGS)

test: $(STAMP) ## run the whole test suite (unit tests and real-process tests)
	$(BIN)/python -m pytest $(ARGS)

test-fast: $(STAMP) ## unit tests only
	$(BIN)/python -m pytest -m "not process and not network and not slow" $(ARGS)

bench: $(STAMP) ## benchmarks; writes bench/results/*.json
	$(BIN)/python -m bench.steering
	$(BIN)/python -m bench.micro
	$(BIN)/python -m bench $(ARGS)

clean: ## remove the venv, runs and caches
	rm -rf $(VENV) $(RUNS) .pytest_cache .hypothesis build *.egg-info
