# Two commands set everything up: `make demo` and `make test`. Both create .venv when it is missing.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

export HF_HUB_OFFLINE := 1
export HF_DATASETS_OFFLINE := 1
export MUJOCO_GL ?= egl

.PHONY: demo test install bench clean

$(PY):
	$(PYTHON) -m venv $(VENV)

# Build dependencies live in the venv so the editable C++ build can be redone without isolation.
$(STAMP): $(PY) pyproject.toml CMakeLists.txt
	$(PY) -m pip install "scikit-build-core>=0.10" "pybind11>=2.12" "mujoco==4.0.1" cmake ninja
	$(PY) -m pip install --no-build-isolation -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/swrl-rlpd demo

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(VENV)/bin/swrl-rlpd bench all

clean:
	rm -rf build runs/demo
