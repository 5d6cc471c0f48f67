# Two commands for a fresh machine: `make run` (the main job on the shipped defaults) and
# `make test` (lint + the whole test suite). Each creates .venv and installs pinned dependencies.
VENV   ?= .venv
PYTHON ?= python3
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-core

.PHONY: run test bench clean

$(STAMP): requirements.txt requirements-dev.txt setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-dev.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -e .
	touch $(STAMP)

run: $(STAMP)
	$(VENV)/bin/tether-sim cable --top 300 900 --wind 20 --heave 2 10 --duration 60 --json

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) bench/bench_cable.py

clean:
	rm -rf $(VENV) build *.egg-info
