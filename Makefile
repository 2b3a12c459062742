# The two set-up commands: `make serve` and `make test`; each creates .venv first.
# Then `. .venv/bin/activate` puts `graspopt` on the PATH (or call .venv/bin/graspopt).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TYPECHECK := $(VENV)/typecheck/graspopt

.PHONY: venv test fuzz lint typecheck serve bench openapi clean FORCE

SOURCES := delivery solver service
# the package's files, listed: a file added or removed reinstalls (see the strict install below)
FILES := $(VENV)/.files
LISTED := $(sort $(shell find $(SOURCES) -type f \( -name '*.py' -o -name '*.pyx' -o -name '*.pxi' \
	-o -name '*.pyi' -o -name '*.json' -o -name '*.urdf' -o -name '*.html' -o -name '*.js' -o -name '*.css' \)))

venv: $(STAMP)

$(FILES): FORCE
	@mkdir -p $(VENV)
	@echo '$(LISTED)' | cmp -s - $@ || echo '$(LISTED)' > $@

# pip prints each package as it goes (a first install takes a minute or two); it also compiles the
# kernels (solver/kernels/*.pyx, a C compiler is needed), so a change to them reinstalls. Strict
# editable mode links each file into a tree on sys.path, where the import system finds the regular
# package graspopt before a folder named graspopt in the working directory (the lenient mode's
# finder comes after it); it sees edits at once, and a new file after `make venv`.
$(STAMP): pyproject.toml $(FILES) $(wildcard solver/kernels/*.pyx solver/kernels/*.pxi)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install --progress-bar on -e '.[all,test]' --config-settings editable_mode=strict
	touch $(STAMP)

lint: venv
	$(BIN)/ruff check $(SOURCES) tests benchmarks examples
	$(BIN)/ruff format --check $(SOURCES) tests benchmarks examples

# mypy and import-linter read the package under its import name, as the folders are now: a link
# tree graspopt/{cli,…,solver,service} of whole folders (the strict install links file by file)
typecheck: venv
	rm -rf $(TYPECHECK) && mkdir -p $(TYPECHECK)
	for f in $(CURDIR)/delivery/*; do ln -s $$f $(TYPECHECK)/; done
	ln -s $(CURDIR)/solver $(TYPECHECK)/solver
	ln -s $(CURDIR)/service $(TYPECHECK)/service
	$(BIN)/mypy
	PYTHONPATH=$(dir $(TYPECHECK)) $(BIN)/lint-imports

test: lint typecheck
	$(BIN)/python -m pytest

# new random cases for the property tests, pass after pass, for FUZZ_MINUTES (make test's are fixed);
# a find is written to tests/cases/found/, to pin as an @example
FUZZ_MINUTES ?= 10
fuzz: venv
	$(BIN)/python tests/fuzz.py --minutes $(FUZZ_MINUTES)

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
