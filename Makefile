# Two commands do all set-up on a fresh machine: `make run` and `make test`.
# Each creates .venv, installs missing system libraries (apt, when root) and the pinned packages.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
ARGS ?=

.PHONY: run test lint bench screenshot sysdeps venv clean

run: $(STAMP)
	$(PY) main.py $(if $(ARGS),$(ARGS),edit)

test: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m pytest $(ARGS)

lint: $(STAMP)
	$(PY) -m ruff check .

# Every benchmark, three runs of each that prints rows, one table in docs/benchmarks.md;
# `make bench ARGS=--quick` for smaller runs (benchmarks/run_all.py says what each does).
bench: $(STAMP)
	$(PY) benchmarks/run_all.py $(ARGS)

screenshot: $(STAMP)
	$(PY) main.py screenshot docs/screenshot.png --motion resources/motions/kick.json --time 2.6 \
		--touch bodyFront=0.8 --touch RhandFront=0.45

sysdeps:
	@sh scripts/system-deps.sh

venv: $(STAMP)

# Re-created only when pyproject.toml or this set-up changes (or the venv is missing).
# The editable install (`pip install -e .`, no copies: the checkout's own files) makes the project
# importable by every program of the venv, wherever it runs: `.venv/bin/dask scheduler` and
# `.venv/bin/dask worker` unpickle the experiments' tasks, which name sim/, robot/, interpret/.
$(STAMP): pyproject.toml Makefile scripts/system-deps.sh scripts/requirements.py
	@PYTHON=$(PYTHON) sh scripts/system-deps.sh
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check --upgrade pip
	$(PY) scripts/requirements.py > $(VENV)/requirements.txt
	$(PY) -m pip install --quiet --disable-pip-version-check -r $(VENV)/requirements.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --editable .
	@touch $(STAMP)

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
