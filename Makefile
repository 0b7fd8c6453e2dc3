# Two entry points do all set-up on a fresh machine (Python 3.11 + pip):
#   make demo   -- venv, install, fly the paper scenario on the c172p (and its kinematic twin)
#   make test   -- venv, install, lint, full test suite (real JSBSim, MCAP, Dask)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
OUT    ?= out/demo

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,parquet]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/dnfsim run scenarios/paper.toml --aircraft c172p --out $(OUT)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

test: lint
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) out build .pytest_cache .ruff_cache .hypothesis
