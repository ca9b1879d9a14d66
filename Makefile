# One-command set-up: `make example` installs and runs the built-in example,
# `make test` installs with the test extras and runs the whole test suite,
# `make bench` runs the benchmarks under benchmarks/, `make docs` builds the
# documentation into docs/_build/html (open docs/_build/html/index.html).
# The install steps run only when the environment is missing or what the package
# is built from changed (pyproject.toml, setup.py, the Cython sources).
PYTHON ?= python3
VENV ?= .venv
BIN = $(VENV)/bin
SOURCES = pyproject.toml setup.py $(wildcard landlab_avalanche/*.pxd landlab_avalanche/*/*.pyx landlab_avalanche/*/*.pxd)

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# stamps: the package as installed for the example, the tests and the benchmarks
$(VENV)/.installed: $(SOURCES) | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: $(SOURCES) | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $@ $(VENV)/.installed

$(VENV)/.installed-bench: $(SOURCES) | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test,bench]"
	touch $@ $(VENV)/.installed-test $(VENV)/.installed

# the docs build executes the notebooks, and tests/test_notebooks.py reuses that run:
# one environment for both, so that `make docs test` (as .ci/run) installs once
$(VENV)/.installed-docs: $(SOURCES) | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test,docs]"
	touch $@ $(VENV)/.installed-test $(VENV)/.installed

install: $(VENV)/.installed-test

example: $(VENV)/.installed
	$(BIN)/landlab-avalanche example

test: $(VENV)/.installed-test
	$(BIN)/python -m pytest -n 2 -m "slow or not slow"  # the default run plus the slow cases

bench: $(VENV)/.installed-bench
	$(BIN)/python benchmarks/run_all.py  # prints the tables kept in benchmarks/RESULTS.md

# warnings are errors; --keep-going reports them all before failing
docs: $(VENV)/.installed-docs
	$(BIN)/python -m sphinx -b html -W --keep-going -j auto docs docs/_build/html

.PHONY: install example test bench docs
