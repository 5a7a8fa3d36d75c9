# Quick start: `make demo` runs the main job, `make test` runs lint, types and tests.
VENV ?= .venv
PY := $(VENV)/bin/python
OUT ?= out

.PHONY: demo test lint install system-deps bench clean

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[dev]"
	touch $@

install: $(VENV)/.installed

# Headless Chromium for the replay render test (Debian packages; skipped if apt is absent).
system-deps:
	@if command -v apt-get >/dev/null && ! command -v chromium >/dev/null; then \
		apt-get update -qq && apt-get install -y -qq chromium chromium-driver >/dev/null; fi

demo: install
	$(VENV)/bin/udewalk paper --out $(OUT)/paper

lint: install
	$(VENV)/bin/ruff check src tests scripts
	$(VENV)/bin/ruff format --check src tests scripts
	$(VENV)/bin/mypy

test: install system-deps lint
	$(VENV)/bin/pytest -q

bench: install
	$(PY) scripts/bench.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .mypy_cache
