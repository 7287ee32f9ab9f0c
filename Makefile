# precrash: the two commands of the README.
#   make run   creates .venv, installs precrash, runs the paper's study on the embedded default case set
#   make test  installs the test extras, runs `make lint`, then the test suite
#   make lint  ruff (lint and import order) and mypy; `make lint-fix` applies ruff's safe fixes
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
PIP    := $(BIN)/python -m pip install --quiet --disable-pip-version-check -c constraints.txt
OUT    ?= results/paper
# numba's compiled-kernel cache lives next to the sources; keep it inside the checkout.
export NUMBA_CACHE_DIR ?= $(CURDIR)/.venv/numba-cache

.PHONY: run test test-all test-lowest wheel-check lint lint-fix install install-test bench profile clean chromium

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed: $(BIN)/python pyproject.toml constraints.txt
	$(PIP) -e .
	touch $@

$(VENV)/.installed-test: $(VENV)/.installed
	$(PIP) -e '.[test]'
	touch $@

install: $(VENV)/.installed
install-test: $(VENV)/.installed-test

run: install
	$(BIN)/precrash run --preset paper --out $(OUT)

# Debian's chromium for the browser tests (no `playwright install`): CI runs as root on a fresh
# Debian machine, elsewhere apt-get runs through sudo. Under `make test` the browser tests fail
# (not skip) when it is missing.
chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update && $$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends chromium; }

# ruff and mypy read their settings from pyproject.toml ([tool.ruff], [tool.mypy]).
lint: install-test
	$(BIN)/ruff check .
	$(BIN)/mypy

lint-fix: install-test
	$(BIN)/ruff check --fix .

# `make test` leaves out the tests marked `slow` (the full-length engine comparisons and campaigns);
# `make test-all` runs every test.
# The suite starts some hundreds of interpreters: they keep precrash's compiled bytecode
# (__pycache__, ignored by git) even where the environment says not to write it
# (PYTHONDONTWRITEBYTECODE), instead of each compiling its modules again (0.2 to 0.3 s a process).
test test-all: export PYTHONDONTWRITEBYTECODE =

test: install-test chromium lint
	PRECRASH_REQUIRE_BROWSER=1 $(BIN)/python -m pytest -n 2 --dist loadgroup -q -m "not slow"

test-all: install-test chromium lint
	PRECRASH_REQUIRE_BROWSER=1 $(BIN)/python -m pytest -n 2 --dist loadgroup -q

# The lowest declared versions (pyproject.toml's lower bounds, as exact pins) in a venv of their
# own, running the CLI smoke tests against the installed (not editable) package.
LOWEST ?= .venv-lowest
test-lowest:
	rm -rf $(LOWEST) && $(PYTHON) -m venv $(LOWEST)
	$(PYTHON) tools/lowest_constraints.py > $(LOWEST)/lowest.txt
	echo "pytest==8.0.0" >> $(LOWEST)/lowest.txt
	$(LOWEST)/bin/python -m pip install --quiet --disable-pip-version-check -c $(LOWEST)/lowest.txt . pytest
	$(LOWEST)/bin/python -m pip list --disable-pip-version-check 2>/dev/null | grep -iE '^(numpy|numba|pandas|pyarrow|matplotlib|typer|click|rich|pydantic|shapely|defusedxml|tomli.w) '
	NUMBA_CACHE_DIR=$(CURDIR)/$(LOWEST)/numba-cache $(LOWEST)/bin/python -m pytest -q -p no:cacheprovider tests/test_cli_smoke.py

# The wheel installed in a fresh venv outside the checkout runs `make run`'s study.
wheel-check:
	bash tools/wheel_check.sh

bench: install
	$(BIN)/python benchmarks/engine.py
	$(BIN)/python benchmarks/study.py
	$(BIN)/python benchmarks/load.py src/precrash/data/default_cases.npz

# where the time of `make run` goes, cold and warm, side by side with PROFILE_BASELINE (the
# version before the speed work of issue 14)
PROFILE_BASELINE ?= ec96011
profile: install
	$(BIN)/python benchmarks/run_profile.py --baseline $(PROFILE_BASELINE)

clean:
	rm -rf $(VENV) $(LOWEST) results .pytest_cache
