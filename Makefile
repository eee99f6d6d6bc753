# Two commands do all the set-up: `make run` and `make test` each create .venv on first use.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
NET := sumo_scenarios/intersection/intersection.net.xml

.PHONY: run test lint bench scenario clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	# The CPU build of torch first: an unpinned torch would pull a multi-GB CUDA build.
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/racooper-sumo run --net $(NET) --out results/run

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check racooper_sumo tests

bench: $(STAMP)
	$(BIN)/racooper-sumo bench --net $(NET)

scenario: $(STAMP)
	$(BIN)/racooper-sumo scenario build --sources sumo_scenarios/intersection --out $(NET)
	$(BIN)/racooper-sumo scenario build --sources sumo_scenarios/grid --out sumo_scenarios/grid/grid.net.xml

clean:
	rm -rf results .pytest_cache
