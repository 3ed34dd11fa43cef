#!/usr/bin/env bash
# Run THERE, on the GPU machine, from the repository root (the device tool's working directory), with
# .whl carried (fetch_wheels.sh). Installs the wheels and this project (its C++ controller built there
# against the carried MuJoCo) into /tmp/site, then runs `swrl-rlpd bench paper`. Writes to $OUT (or
# ./gpu_out): bench_paper.json, nvidia_smi.txt, install.log.
set -euo pipefail
OUT=${OUT:-gpu_out}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)  # absolute: the bench runs from /tmp
PY=${PY:-python3}
SITE=${SITE:-/tmp/site}
export PYTHONUNBUFFERED=1 HF_HUB_OFFLINE=1 RL_LOGGING_LEVEL=WARNING
(nvidia-smi || echo "no nvidia-smi") > "$OUT/nvidia_smi.txt" 2>&1
{
  $PY -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade --target "$SITE" .whl/*.whl
  export PYTHONPATH="$SITE"
  # the image's own torch, numpy and build tools; requires-python pins 3.11, the image has 3.12
  $PY -m pip install -q --no-index --no-deps --no-build-isolation --ignore-requires-python --no-cache-dir \
    --target "$SITE" .
} > "$OUT/install.log" 2>&1 || { tail -n 40 "$OUT/install.log"; exit 1; }
export PYTHONPATH="$SITE"
cd /tmp  # import the installed package, not the source tree (which has no built controller)
$PY -c "import torch; print('torch', torch.__version__, 'cuda', torch.cuda.is_available())"
$PY -m swrl_rlpd.cli bench paper --json ${BENCH_ARGS:-} | tee "$OUT/bench_paper.json"
