# Audio-VLA node suite. Quick start: `make demo`, `make test` (each sets itself up first).
VENV := .venv
PY := $(VENV)/bin/python
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: setup demo test lint bench clean

setup:
	@bash tools/setup.sh

demo: setup
	@echo "make demo: 45 s of the 'workcell-policy' profile: the MuJoCo workcell (the Piper behind"
	@echo "piper-sim's CAN emulation on an SLCAN pty, rendered cameras, contact audio), the real"
	@echo "driver executing action chunks, the policy on the shipped checkpoints/workcell-eawm-tiny"
	@echo "erasing the whiteboard, and tcr_node scoring it; the run ends with its summary."
	@$(VENV)/bin/audio-vla up workcell-policy --duration 45

lint: setup
	@$(VENV)/bin/ruff check src tests tools $(wildcard bench)

test: setup lint
	@$(PY) -m pytest

bench: setup
	@for b in bench/*/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf build $(VENV)
