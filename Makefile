# Two commands set everything up: `make demo` and `make test`. Both create .venv when it is missing.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

export HF_HUB_OFFLINE := 1
export HF_DATASETS_OFFLINE := 1
export MUJOCO_GL ?= egl

.PHONY: demo test install rebuild bench clean

# The venv's own build tools are made current before anything is built: the venv module bundles an
# old setuptools (65.x) that rejects today's sdist metadata (PEP 639 licence strings, e.g. evdev).
$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip "setuptools>=77" wheel

# Third-party sdists build in isolation, each with the build tools it declares; the project itself
# builds in isolation from its own build-system.requires (the pinned mujoco). The build tools are
# also installed into the venv so that `make rebuild` can redo the C++ build quickly afterwards.
$(STAMP): $(PY) pyproject.toml CMakeLists.txt
	$(PY) -m pip install "scikit-build-core>=0.10" "pybind11>=2.12" "mujoco==4.0.1" cmake ninja
	$(PY) -m pip install -e ".[test,planning,minari]"
	touch $(STAMP)

install: $(STAMP)

# Recompile the C++ controller after editing it (no dependency resolution, no isolation).
rebuild: $(STAMP)
	$(PY) -m pip install --no-build-isolation --no-deps -e .

demo: $(STAMP)
	$(VENV)/bin/swrl-rlpd demo

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(VENV)/bin/swrl-rlpd bench all

clean:
	rm -rf build runs/demo
