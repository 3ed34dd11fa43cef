#!/usr/bin/env bash
# Regenerates the shipped Manual-controller datasets (see datasets/README.md).
# Run from the repository root: bash datasets/regenerate.sh   (PYTHON overrides the interpreter)
set -euo pipefail
PYTHON=${PYTHON:-.venv/bin/python}
export HF_HUB_OFFLINE=1
collect() {  # collect <env id> <episodes> <folder> [demonstrator flags]
  rm -rf "datasets/$3"
  "$PYTHON" -m swrl_rlpd.cli collect --env "$1" --episodes "$2" --out "datasets/$3" --seed 0 --workers 2 --no-progress "${@:4}"
  "$PYTHON" -m swrl_rlpd.cli dataset validate "datasets/$3"
}
collect swrl_rlpd/HandwheelValve-v0 50 handwheel_manual
collect swrl_rlpd/LeverValve-v0 50 lever_manual
collect swrl_rlpd/Door-v0 5 door_manual
collect swrl_rlpd/Drawer-v0 5 drawer_manual
# the exploratory demonstrations of the valves (policies/tilted.py; preset cpu-dagger-nocut-mid-tilted)
collect swrl_rlpd/HandwheelValve-v0 50 handwheel_tilted --rule manual-nocut --demo-tilt 0.3
collect swrl_rlpd/LeverValve-v0 50 lever_tilted --rule manual-nocut --demo-tilt 0.3
# the Manual demonstrations of the valves under the paper's printed delta-F set (preset cpu-dagger-nocut-mid-target-sr4hz-paperforce)
collect swrl_rlpd/HandwheelValve-v0 50 handwheel_paperforce --force-deltas paper
collect swrl_rlpd/LeverValve-v0 50 lever_paperforce --force-deltas paper
