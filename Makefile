# The two set-up commands: `make serve` and `make test`; each creates .venv first.
# Then `. .venv/bin/activate` puts `graspopt` on the PATH (or call .venv/bin/graspopt).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TYPECHECK := $(VENV)/typecheck/graspopt

.PHONY: venv test lint typecheck serve bench openapi clean

venv: $(STAMP)

# pip prints each package as it goes (a first install takes a minute or two); it also compiles the
# kernels (solver/kernels/*.pyx, a C compiler is needed), so a change to them reinstalls
$(STAMP): pyproject.toml $(wildcard solver/kernels/*.pyx solver/kernels/*.pxi)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install --progress-bar on -e '.[test,urdf,ray]'
	touch $(STAMP)

lint: venv
	$(BIN)/ruff check solver service tests benchmarks examples
	$(BIN)/ruff format --check solver service tests benchmarks examples

# mypy checks the package under its import name: a link tree graspopt/{solver,service}
typecheck: venv
	mkdir -p $(TYPECHECK)
	ln -sfn $(CURDIR)/solver $(TYPECHECK)/solver
	ln -sfn $(CURDIR)/service $(TYPECHECK)/service
	$(BIN)/mypy

test: lint typecheck
	$(BIN)/python -m pytest

# Exactly what the Dockerfile runs; host, port and workers come from GRASPOPT_* (default 127.0.0.1:8000).
serve: venv
	$(BIN)/graspopt serve

bench: venv
	$(BIN)/graspopt bench
	$(BIN)/python benchmarks/load_test.py

openapi: venv
	$(BIN)/python -m graspopt.service.openapi

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
