# Two commands for a fresh machine: `make demo` and `make test`.
#
# Both install from the lock, constraints.txt: the exact versions the test suite last passed
# with (pyproject.toml keeps open ranges for people who install the package as a library).
# `make test-latest` runs the suite against the newest versions pyproject.toml admits instead;
# `make lock` does the same and, if the suite passes, writes that set to constraints.txt.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
LOCK := constraints.txt
EXTRAS := dev,export,docs,sweep,fmi
# The CPU build: `pip install torch==2.13.0` takes it from this machine's disk, and the lock
# asks for no other; a CUDA build is never pulled.
TORCH := 2.13.0
LATEST := .venv-latest

.PHONY: demo test test-latest latest-venv lock lint bench bench-train clean docs docs-serve

$(BIN)/python:
	$(PY) -m venv $(VENV)

# pip and the build backend from the lock, torch first (its CPU build), then everything else
# and the package itself, built with the locked setuptools (no isolated build environment).
$(STAMP): $(BIN)/python pyproject.toml $(LOCK)
	$(BIN)/pip install --quiet -c $(LOCK) pip setuptools
	$(BIN)/pip install --quiet -c $(LOCK) torch
	$(BIN)/pip install --quiet -c $(LOCK) --no-build-isolation -e '.[$(EXTRAS)]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/suspensionlab reproduce --out results
	$(BIN)/suspensionlab report results/evaluation_paper.json --out results/report.html

# The suite: lint, tests (two workers on this machine, up to four elsewhere), the docs build.
define run_tests
	$(1)/ruff check src tests benchmarks examples
	$(1)/python -m pytest -q -n auto --maxprocesses 4 --dist loadgroup
	NO_MKDOCS_2_WARNING=1 $(1)/mkdocs build --strict --quiet --site-dir $(2)
endef

test: $(STAMP)
	$(call run_tests,$(BIN),site)

# A fresh venv with the newest versions pyproject.toml admits, built anew on every call.
latest-venv:
	rm -rf $(LATEST)
	$(PY) -m venv $(LATEST)
	$(LATEST)/bin/pip install --quiet --upgrade pip setuptools
	$(LATEST)/bin/pip install --quiet torch==$(TORCH)
	$(LATEST)/bin/pip install --quiet --no-build-isolation -e '.[$(EXTRAS)]'

test-latest: latest-venv
	$(call run_tests,$(LATEST)/bin,$(LATEST)/site)

# The newest set, tested, becomes the lock (about ten minutes); the editable package itself
# is left out, torch is written without its local build label (+cpu).
lock: test-latest
	{ echo "# The locked install: what make demo, make test and .ci/run install (pip -c)."; \
	  echo "# Written by 'make lock' on $$(date -u +%F) after the suite passed with it:"; \
	  echo "# $$($(LATEST)/bin/python -c 'import platform as p; print("Python", p.python_version(), "on", p.system(), p.machine())')."; \
	  $(LATEST)/bin/pip freeze --all --exclude-editable | sed 's/^torch==\(.*\)+cpu$$/torch==\1/'; \
	} > $(LOCK).tmp
	mv $(LOCK).tmp $(LOCK)
	@echo "wrote $(LOCK)"

# The documentation site (mkdocs.yml, docs/) into site/; docs-serve rebuilds on change.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

docs-serve: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs serve

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_env.py

# About 15 minutes: 5 seeds of the fast preset, paper-preset episodes, trainer parts.
bench-train: $(STAMP)
	$(BIN)/python benchmarks/bench_train.py

clean:
	rm -rf $(VENV) $(LATEST) build *.egg-info src/*.egg-info
