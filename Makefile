# softsole — two commands: `make demo` (the main job) and `make test` (the suite).
# `make lint` runs ruff and mypy (and `make test` runs it first).
# All create .venv with python3 -m venv and install the package with its test
# extras on first use; nothing else needs to be installed by hand.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.softsole-installed
export MPLBACKEND := Agg

.PHONY: demo lint test bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/softsole demo --out out --overwrite

# ruff (lint rules and format) and mypy, configured in pyproject.toml; `test` runs them first so a
# lint or type error fails the suite before pytest starts.
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

test: $(STAMP) lint
	$(PY) -m pytest -q -n auto --dist loadscope --durations=15

bench: $(STAMP)
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf out .pytest_cache
