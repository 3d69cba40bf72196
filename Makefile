PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
export MUJOCO_GL ?= egl
# torch for the learning stack (softenvs[agents]): the CPU build. Where pip would otherwise pick
# a CUDA build, point it at a CPU wheel index, e.g. make test TORCH_PIP_ARGS="--index-url URL".
TORCH ?= torch==2.13.0
TORCH_PIP_ARGS ?=

.PHONY: demo test install install-dev bench clean

# core: the envs and the measurement loop (no torch, Ray, Minari or pyserial)
$(VENV)/.core: pyproject.toml setup.py
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e .
	touch $@

# everything the test suite needs: CPU torch first, so nothing pulls a CUDA build
$(VENV)/.dev: $(VENV)/.core
	$(BIN)/pip install -q $(TORCH_PIP_ARGS) $(TORCH)
	$(BIN)/pip install -q -e '.[dev]'
	touch $@

install: $(VENV)/.core
install-dev: $(VENV)/.dev

demo: install
	$(BIN)/softenvs demo --out demo_out --force

test: install-dev
	$(BIN)/python -m pytest -q -n auto --dist worksteal

bench: install
	$(BIN)/python bench/bench_quasistatic.py

clean:
	rm -rf $(VENV) demo_out
