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
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

test: venv
	$(BIN)/ruff check solver service tests benchmarks
	$(BIN)/ruff format --check solver service tests benchmarks
	$(BIN)/python -m pytest

serve: venv
	$(BIN)/graspopt serve --host 127.0.0.1 --port 8000

bench: venv
	$(BIN)/graspopt bench

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
