# Audio-VLA node suite. Quick start: `make demo`, `make test` (each sets itself up first).
VENV := .venv
PY := $(VENV)/bin/python
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: setup demo test lint bench clean

setup:
	@bash tools/setup.sh

demo: setup
	@echo "make demo: runs the 'smoke' profile for 10 s: a synthetic 640x480 camera and 2-channel"
	@echo "contact audio cross process boundaries through the launcher and a topic monitor reports"
	@echo "their rates. The simulated robot and policy are not part of this demo yet."
	@$(VENV)/bin/audio-vla up smoke --duration 10

lint: setup
	@$(VENV)/bin/ruff check src tests tools $(wildcard bench)

test: setup lint
	@$(PY) -m pytest

bench: setup
	@for b in bench/*/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf build $(VENV)
