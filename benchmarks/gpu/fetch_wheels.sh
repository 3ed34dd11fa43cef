#!/usr/bin/env bash
# Run HERE (a machine with PyPI), before a GPU call: downloads into .whl/ the wheels of the packages
# `swrl-rlpd bench paper` needs that the GPU image lacks (benchmarks/gpu/README.md), for that image's
# Python (3.12 by default; PYTHON_VERSION=3.11 for a local rehearsal). About 13 MB.
set -euo pipefail
cd "$(dirname "$0")/../.."
PYTHON_VERSION=${PYTHON_VERSION:-3.12}
PIP=${PIP:-python3 -m pip}
grep -qx '/.whl/' .git/info/exclude 2>/dev/null || echo '/.whl/' >> .git/info/exclude
rm -rf .whl && mkdir .whl
# the versions this project pins (pyproject.toml) and the ones its venv resolved for their needs
$PIP download -q --no-deps --only-binary=:all: --python-version "$PYTHON_VERSION" --implementation cp \
  --platform manylinux_2_28_x86_64 --platform manylinux_2_27_x86_64 --platform manylinux_2_17_x86_64 \
  --platform manylinux2014_x86_64 -d .whl \
  mujoco==4.0.1 mujoco-core==4.0.1 glfw==2.11.1 gymnasium==1.4.0 farama-notifications==0.0.6 \
  tensordict==0.11.0 torchrl==0.11.1 pyvers==0.2.3 orjson==3.13.0 importlib_metadata==10.2.0 lazy-importer==0.1.0
du -sh .whl
