# The two set-up commands: `make serve` and `make test`; each creates .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv test lint serve bench openapi clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,urdf]'
	touch $(STAMP)

test: venv
	$(BIN)/ruff check solver service tests benchmarks examples
	$(BIN)/ruff format --check solver service tests benchmarks examples
	$(BIN)/mypy
	$(BIN)/python -m pytest

# Exactly what the Dockerfile runs; host, port and workers come from GRASPOPT_* (default 127.0.0.1:8000).
serve: venv
	$(BIN)/graspopt serve

bench: venv
	$(BIN)/graspopt bench
	$(BIN)/python benchmarks/load_test.py

openapi: venv
	$(BIN)/python -m service.openapi

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
