"""`swrl-rlpd bench paper`: the paper preset on the device `--device auto` picks (CUDA where there is
one), the figures a GPU is wanted for: each policy's gradient updates/s, env steps/s of a short SwRL
training with both policies updating, and the hours 1e6 env steps would take at that pace.

The preset is `paper` (LSTM 256, actor [256, 256], critics 5 x [512, 512, 512] x 25 quantiles, batch
256, one update of each policy per env step), on the door, which the paper trains without
demonstrations: the bench reads no dataset, so it needs no LeRobot on the machine it runs on, and an
update costs the same on every object (the same window, the same networks). The two policies learn
in parallel the way a run on that device does (learner threads on a GPU, learner processes on a
CPU). The run is sized for a few minutes on a GPU (3,000 env steps, 2,745 updates of each policy);
`--quick` (400 env steps) is for a CPU, where an update of both policies takes about 0.7 s.

Keys: `device` and `device_name` (the card, or the CPU), `torch`, `torch_cuda` (the CUDA version
torch was built with); `sk_updates_per_s` and `sr_updates_per_s` (one policy's update timed alone
on batches of its own replay, after the training run, the metrics read back each time so a GPU's
queue is drained); `env_steps_per_s` (the whole training run, the 256 steps before learning
included); `s_per_learning_step` (the learning phase's pace: one update round plus one env step and
its bookkeeping, from the run's own timers) and `hours_per_1m_steps` projected from it;
`sim_fraction`, `learners`.
"""

from __future__ import annotations

import platform
import tempfile
from pathlib import Path

import torch

from swrl_rlpd.bench.train import ms_per_update
from swrl_rlpd.learners.offpolicy import resolve_device
from swrl_rlpd.learners.presets import agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig

ENV = "swrl_rlpd/Door-v0"
LEARNING_STARTS = 256
SIZES = {False: (3_000, 50), True: (400, 5)}  # by --quick: (env steps trained, updates timed per policy)


def device_name(device: torch.device) -> str:
    """The card's name, or the CPU's model as Linux reports it."""
    if device.type == "cuda":
        return torch.cuda.get_device_name(device)
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def run(quick: bool = False) -> dict:
    steps, n_timed = SIZES[quick]
    resolved = resolve_device("auto")
    with tempfile.TemporaryDirectory() as tmp:
        config = SwRLConfig(
            env=ENV, steps=steps, out=str(Path(tmp) / "run"), preset="paper", learning_starts=LEARNING_STARTS,
            checkpoint_every=10 * steps, device=str(resolved), quiet=True,
        )
        trainer = SwRLTrainer("swrl", config, agent_config_for(config.preset))
        summary = trainer.train()
        updates = {name: ms_per_update(trainer, name, n_timed) for name in trainer.names}
    rounds = max(summary["updates"]["sk"] // trainer.updates_per_round, 1)
    # the learning phase, per env step: a round every update_every steps, plus the step's own share
    s_per_step = summary["learn_s"] / rounds / trainer.update_every + (summary["wall_s"] - summary["learn_s"]) / steps
    return {
        "preset": "paper",
        "env": ENV,
        "device": str(resolved),
        "device_name": device_name(resolved),
        "torch": torch.__version__,
        "torch_cuda": torch.version.cuda,
        "env_steps": summary["env_steps"],
        "updates_per_policy": summary["updates"]["sk"],
        "learners": summary["learners"],
        **{f"{name}_updates_per_s": 1000.0 / ms for name, ms in updates.items()},
        "env_steps_per_s": summary["env_steps_per_s"],
        "s_per_learning_step": s_per_step,
        "hours_per_1m_steps": 1e6 * s_per_step / 3600,
        "sim_fraction": summary["sim_fraction"],
    }
