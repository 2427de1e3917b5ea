# The two commands of the README. Both set up first (idempotent, seconds when done).
.PHONY: setup run test lint build bench wheels
PY := .venv/bin/python
export PATH := $(CURDIR)/.venv/bin:$(PATH)

setup:
	@bash scripts/setup.sh

run: setup
	$(PY) -m harness.cli run

test: setup
	$(PY) -m ruff check .
	$(PY) -m pytest -n 2 -q

build: setup
	$(PY) -m harness.cli build

bench: setup
	$(PY) -m harness.cli bench

# The two wheels a user installs into their own environment (README: "lutao in your own project").
wheels: setup
	rm -rf dist
	$(PY) -m build --wheel --no-isolation -o dist lutgen
	$(PY) -m build --wheel --no-isolation -o dist .
