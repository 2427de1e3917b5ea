# The two commands of the README. Both set up first (idempotent, seconds when done).
.PHONY: setup run test lint build bench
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
