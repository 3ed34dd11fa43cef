"""What the CLI prints on stdout is its own: `--json` output must parse, so a library's INFO lines
(TorchRL logs every buffer it allocates, on stdout) stay out of it."""

from __future__ import annotations

import os
import subprocess
import sys

ALLOCATE_A_BUFFER = """
import swrl_rlpd.cli
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from tensordict import TensorDict
buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(8))
buffer.extend(TensorDict({"x": torch.zeros(4, 1)}, [4]))
print(len(buffer))
"""


def _stdout(env: dict) -> str:
    done = subprocess.run([sys.executable, "-c", ALLOCATE_A_BUFFER], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_torchrl_info_lines_stay_off_the_cli_stdout():
    env = {k: v for k, v in os.environ.items() if k != "RL_LOGGING_LEVEL"}
    assert _stdout(env) == "4\n"


def test_a_users_torchrl_logging_level_wins():
    assert "LazyTensorStorage" in _stdout({**os.environ, "RL_LOGGING_LEVEL": "INFO"})
