# Two entry points do all set-up on a fresh machine (Python 3.11 + pip):
#   make demo   -- venv, install, fly the paper scenario on the c172p (and its kinematic twin)
#   make test   -- venv, install, lint, full test suite (real JSBSim, MCAP, Dask)
#   make test-fast -- the tests without JSBSim flights (the edit loop)
#   make docs   -- the documentation site (mkdocs build --strict into site/; part of make test)
#   make golden -- fly the golden cases again and rewrite tests/golden/*.json (meant moves only)
#   make mutate -- mutation testing (mutmut, not in CI: slow), kill rate per module
#   make stress -- Ctrl-C at 200 random moments of real runs (not in CI: about 15 min)
#   make dist   -- the wheel and the sdist in dist/ (python -m build)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
OUT    ?= out/demo

.PHONY: demo test test-fast lint docs bench golden mutate stress dist clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,parquet,docs]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/dnfsim run scenarios/paper.toml --aircraft c172p --out $(OUT)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# strict: a broken link, reference or docstring fails the build (and so `make test`); the
# two variables silence the MkDocs-2 notices that mkdocs-material and its plugins print
# (no --quiet: it hides the warnings that --strict counts, and the build passes)
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 DISABLE_MKDOCS_2_WARNING=true $(BIN)/mkdocs build --strict

# two passes (docs/testing.md, "Two workers"): the tests spread over JOBS pytest-xdist
# workers (a module's tests that share a flight stay on one worker: tests/conftest.py), then
# the `serial` ones alone, which must not share a core (live streaming, Ctrl-C, Dask)
JOBS ?= 2
# the bytecode of the tests' processes (pytest's assertion-rewritten test modules included)
# cached in the venv, also where PYTHONDONTWRITEBYTECODE is set (container images set it):
# there every pytest process compiled and rewrote all the test modules again, 8 s of each
# collection against 4 s from the cache; the source tree stays free of __pycache__
PYTEST := env -u PYTHONDONTWRITEBYTECODE PYTHONPYCACHEPREFIX="$(CURDIR)/$(VENV)/pycache" \
	$(BIN)/python -m pytest -q
test: lint docs
	$(PYTEST) -n $(JOBS) --dist loadgroup -m "not serial"
	$(PYTEST) -m serial

# the edit loop's tier: everything but the JSBSim flights and the slow packaging tests, in
# one pass (its few `serial` tests on one worker, one after the other, beside the rest)
test-fast: $(STAMP)
	$(PYTEST) -n $(JOBS) --dist loadgroup -m "not jsbsim and not slow"

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

# GOLDEN: case names (e.g. "demo ladder-wind"); empty: every case of tests/golden/__init__.py
GOLDEN ?=
golden: $(STAMP)
	$(BIN)/python -m tests.golden $(GOLDEN)

# MUTANTS: mutant names or globs (e.g. "nav.finish*"); empty: every module of [tool.mutmut]
MUTANTS ?=
mutate: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[test,parquet,mutate]"
	nice $(BIN)/mutmut run --max-children 2 $(MUTANTS)
	$(BIN)/python tests/mutation_report.py

# STRESS: its options (e.g. "--runs 50 --window 1.5 2.7")
STRESS ?=
stress: $(STAMP)
	$(BIN)/python -m tests.stress_ctrl_c $(STRESS)

dist: $(STAMP)
	$(BIN)/python -m build --outdir dist

clean:
	rm -rf $(VENV) out build dist site mutants .pytest_cache .ruff_cache .hypothesis
