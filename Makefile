# One-command set-up: `make example` installs and runs the built-in example,
# `make test` installs with the test extras and runs the whole test suite,
# `make bench` runs the benchmarks under benchmarks/.
PYTHON ?= python3
VENV ?= .venv
BIN = $(VENV)/bin

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

install: $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"

example: install
	$(BIN)/landlab-avalanche example

test: install
	$(BIN)/python -m pytest -n 2 -m "slow or not slow"  # the default run plus the slow cases

bench: install
	$(BIN)/python -m pip install --quiet -e ".[test,bench]"
	$(BIN)/python benchmarks/run_all.py  # prints the tables quoted in the README's performance section

.PHONY: install example test bench
