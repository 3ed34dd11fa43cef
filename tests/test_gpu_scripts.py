"""benchmarks/gpu/: the scripts parse, and the wheels they carry to the GPU machine are the versions
this project pins (a drifted pin would benchmark another MuJoCo or TorchRL than the one it runs)."""

import re
import subprocess
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
GPU = ROOT / "benchmarks" / "gpu"


@pytest.mark.parametrize("script", ["fetch_wheels.sh", "run_paper_bench.sh"])
def test_gpu_script_parses(script):
    result = subprocess.run(["bash", "-n", str(GPU / script)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_carried_wheels_are_the_pinned_versions():
    carried = dict(re.findall(r"([A-Za-z0-9_.-]+)==([0-9][^\s\\]*)", (GPU / "fetch_wheels.sh").read_text()))
    pinned = dict(
        re.match(r"([A-Za-z0-9_.-]+)==(.+)", dep).groups()
        for dep in tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
        if "==" in dep
    )
    shared = {"mujoco", "torchrl", "tensordict"}
    assert shared <= set(carried) and shared <= set(pinned)
    assert {k: carried[k] for k in shared} == {k: pinned[k] for k in shared}
    assert carried["mujoco-core"] == pinned["mujoco"]  # MuJoCo 4's library and headers come in mujoco-core
