# Quick start: `make demo` runs the main job, `make test` runs lint, types and tests.
VENV ?= .venv
PY := $(VENV)/bin/python
OUT ?= out

.PHONY: demo test lint install system-deps bench figures push-figures steer-figures stepping-figures clean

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

# Talos walks ten steps on the LIPM plant (UDE+SFC), pushed sideways by 35 N for 0.2 s
# in single support; writes summary.json, trajectory.npz, plots and replay.html.
demo: install
	$(VENV)/bin/udewalk walk --robot talos --controller ude-sfc --steps 10 --step-length 0.2 \
		--push "t=4.6,fx=0,fy=35,duration=0.2" --out $(OUT)/demo

lint: install
	$(VENV)/bin/ruff check src tests scripts examples
	$(VENV)/bin/ruff format --check src tests scripts examples
	$(VENV)/bin/mypy

test: install system-deps lint
	$(VENV)/bin/pytest -q

bench: install
	$(VENV)/bin/udewalk bench
	$(PY) scripts/bench.py

# The README's pictures (a replay frame and a plot) into docs/img; needs chromium.
figures: install system-deps
	$(PY) scripts/readme_figures.py --out docs/img

# The README's standing-push table (force grids, resumable; ~1 h on 2 cores).
push-figures: install
	$(PY) scripts/push_figures.py --stepping off --jobs 2 --out $(OUT)/push_figures

# Issue 14's MuJoCo walks (UDE+SFC): each robot forward at its speed table's pace, Talos
# turning, on a circle, side-stepping and on a command schedule (~10 min on 2 cores).
steer-figures: install
	$(PY) scripts/steer_figures.py --jobs 2 --out $(OUT)/steer_figures

# The README's reactive-stepping grids and pictures (force grids with stepping on and off,
# standing and walking, Talos; the capture-point trace; ~1.5 h on 2 cores).
stepping-figures: install
	$(PY) scripts/stepping_figures.py --robots talos --phases standing walking --out $(OUT)/stepping --img docs/img --trace

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .mypy_cache
