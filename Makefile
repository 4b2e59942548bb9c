# cdprstiff: `make paper` runs the main job, `make test` passes the tests (both set up .venv).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
N      ?=
MUTANTS_ARGS ?=
SHELL  := /bin/bash

.PHONY: help install paper paper-check figures test lint bench mutants clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*##' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  %-12s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[dev,dask]'
	touch $(STAMP)

install: $(STAMP)  ## create .venv and install cdprstiff with the test tools and dask

paper: $(STAMP)  ## sweep the paper's six cases into results/paper/ and print Tables 3 and 4 beside the published ones
	$(BIN)/cdprstiff paper $(if $(N),--n $(N))

paper-check: $(STAMP)  ## as paper, and fail if any value leaves its tolerance (the CI job)
	mkdir -p results
	set -o pipefail; $(BIN)/cdprstiff paper --check --converge $(if $(N),--n $(N)) | tee results/paper-tables.txt

figures: $(STAMP)  ## redraw the README's figures in docs/figures/ (the paper's at n = 801, and the new classes)
	$(BIN)/python scripts/figures.py --out docs/figures

test: $(STAMP)  ## run the test suite
	$(BIN)/python -m pytest

lint: $(STAMP)  ## ruff check and format check
	$(BIN)/ruff check cdprstiff tests scripts
	$(BIN)/ruff format --check cdprstiff tests scripts

bench: $(STAMP)  ## kernel and end-to-end benchmarks (prints a table; about 16 minutes, 3.4 GB at its peak)
	$(BIN)/python scripts/bench.py

mutants: $(STAMP)  ## mutation testing with cosmic-ray, every campaign of cosmic-ray.toml, survivors by module (hours; the kernel alone 40 to 50 minutes; not part of test)
	$(BIN)/python -c 'import cosmic_ray' 2>/dev/null || $(BIN)/python -m pip install -q -e '.[mutation]'
	nice -n 10 $(BIN)/python scripts/mutants.py run $(MUTANTS_ARGS)

clean:  ## remove results and caches (keeps .venv)
	rm -rf results .pytest_cache .ruff_cache .hypothesis
