"""The paper's BC baseline: LSTM features + a 2-layer MLP, a classification head for the force index
and a regression head (tanh, actions in [-1, 1]) for the redundant action, trained on LeRobot
datasets read through datasets/replay.py.

`swrl-rlpd train bc --dataset datasets/<name> [more ...] --out runs/<name>` holds out whole episodes
for validation and writes `log.csv` and `loss.png` (per-epoch losses and held-out force accuracy)
and `checkpoint/`. `BCPolicy.load(run_dir).act(obs)` returns {"force": int, "redundant": array}
like the env policies.

What makes it generalise from a few demonstrations (the Manual labels are sharp thresholds on the
newest frame's velocity estimate and joint positions, and the data crowd around those thresholds):
- inputs are scaled per feature by the mean and std of the training frames (kept in the checkpoint,
  so the policy scales at act time as in training); the std is floored (`min_std`) so that
  near-constant features (a TCP height, a fixed rotation entry) are not blown up to the scale of
  the informative ones: the frame's features are already bounded to O(1) ranges;
- the newest frame also goes straight to the MLP, beside the LSTM features;
- Gaussian noise on the scaled inputs during training (`obs_noise`) blurs the small per-episode
  details (case parameters) that a net otherwise memorises to tell its few episodes apart.
Held-out force accuracy with these settings: docs/design_notes.md (BC).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
from pathlib import Path
from typing import Optional

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDict
from torch import nn
from tqdm import trange

from swrl_rlpd.config import add_dataclass_args, dataclass_from_args
from swrl_rlpd.datasets import schema
from swrl_rlpd.datasets.lerobot_io import read_collection_meta
from swrl_rlpd.datasets.replay import EPISODE_INDEX, dataset_spaces, load_many
from swrl_rlpd.learners.checkpoint import CONFIG, load_checkpoint, save_checkpoint
from swrl_rlpd.learners.networks import LSTMFeatures, Standardize, mlp
from swrl_rlpd.learners.offpolicy import THREADS_HELP, resolve_device

LOG_FIELDS = ("epoch", "train_loss", "val_loss", "val_force_accuracy", "val_redundant_mse")


@dataclasses.dataclass
class BCConfig:
    dataset: tuple[str, ...] = dataclasses.field(
        default=("datasets/handwheel_manual",), metadata={"help": "LeRobot dataset folder(s)"}
    )
    out: str = dataclasses.field(default="runs/bc", metadata={"help": "run folder"})
    env: Optional[str] = dataclasses.field(
        default=None, metadata={"help": "check the datasets against this env's spaces (default: the first dataset's)"}
    )
    n_force: int = dataclasses.field(default=4, metadata={"help": "force choices (when no --env is given)"})
    epochs: int = 60
    batch_size: int = 256
    lr: float = 1e-3
    lstm_hidden: int = 256
    hidden: tuple[int, ...] = dataclasses.field(default=(256, 256), metadata={"help": "the MLP after the LSTM"})
    min_std: float = dataclasses.field(
        default=0.3, metadata={"help": "floor of the per-feature std the inputs are divided by"}
    )
    obs_noise: float = dataclasses.field(
        default=0.3, metadata={"help": "std of the Gaussian noise on the scaled inputs in training (0: none)"}
    )
    redundant_weight: float = dataclasses.field(default=1.0, metadata={"help": "weight of the redundant MSE"})
    val_fraction: float = dataclasses.field(default=0.2, metadata={"help": "episodes held out for validation"})
    seed: int = 0
    device: str = dataclasses.field(default="auto", metadata={"help": "auto (CUDA if present), cpu, cuda"})
    threads: int = dataclasses.field(default=1, metadata={"help": THREADS_HELP})
    quiet: bool = dataclasses.field(default=False, metadata={"help": "no progress bar"})


class BCNet(nn.Module):
    def __init__(self, obs_shape: tuple[int, int], n_force: int, n_redundant: int, lstm_hidden: int, hidden: tuple[int, ...]):
        super().__init__()
        frame = obs_shape[-1]
        self.normalize = Standardize(frame)
        self.features = LSTMFeatures(obs_shape, lstm_hidden)
        self.trunk = nn.Sequential(mlp(lstm_hidden + frame, tuple(hidden[:-1]), hidden[-1]), nn.ReLU())
        self.force_head = nn.Linear(hidden[-1], n_force)
        self.redundant_head = nn.Linear(hidden[-1], n_redundant)

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Raw observation window [B, HISTORY, F] -> (force logits [B, K], redundant action [B, n_R] in [-1, 1])."""
        return self.heads(self.normalize(obs))

    def heads(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The same from an already scaled window (training scales the dataset once)."""
        # the labels depend on the newest frame: it reaches the MLP directly, not only through the LSTM
        h = self.trunk(torch.cat([self.features(x), x[..., -1, :]], dim=-1))
        return self.force_head(h), torch.tanh(self.redundant_head(h))


def _losses(
    net: BCNet, batch: TensorDict, redundant_weight: float, noise: float = 0.0
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """On a batch whose observations are already scaled."""
    x = batch[schema.TD_OBS]
    if noise:
        x = x + noise * torch.randn_like(x)
    logits, redundant = net.heads(x)
    force = batch[schema.TD_ACTION_FORCE]
    ce = nn.functional.cross_entropy(logits, force)
    mse = nn.functional.mse_loss(redundant, batch[schema.TD_ACTION_REDUNDANT])
    correct = (logits.argmax(-1) == force).float().sum()
    return ce + redundant_weight * mse, mse, correct


def split_episodes(data: TensorDict, val_fraction: float, seed: int) -> tuple[TensorDict, TensorDict]:
    """Hold out whole episodes (frames of one episode are strongly correlated)."""
    episodes = torch.unique(data[EPISODE_INDEX])
    if len(episodes) < 2:
        raise ValueError(f"BC needs at least 2 episodes for a validation split, the datasets hold {len(episodes)}")
    if not 0.0 < val_fraction < 1.0:
        raise ValueError(f"val_fraction must be in (0, 1), got {val_fraction}")
    n_val = min(max(1, round(val_fraction * len(episodes))), len(episodes) - 1)
    perm = episodes[torch.randperm(len(episodes), generator=torch.Generator().manual_seed(seed))]
    is_val = torch.isin(data[EPISODE_INDEX], perm[:n_val])
    return data[~is_val], data[is_val]


def _spaces(config: BCConfig) -> tuple[gym.spaces.Box, gym.spaces.Dict]:
    if config.env is None:
        return dataset_spaces(config.dataset[0], config.n_force)
    env = gym.make(config.env)
    return env.observation_space, env.action_space


def _plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    epochs = [r["epoch"] for r in rows]
    fig, (ax_loss, ax_acc) = plt.subplots(1, 2, figsize=(9, 3.5))
    ax_loss.plot(epochs, [r["train_loss"] for r in rows], label="train")
    ax_loss.plot(epochs, [r["val_loss"] for r in rows], label="validation")
    ax_loss.set(xlabel="epoch", ylabel="loss (CE + w MSE)", yscale="log")
    ax_loss.legend()
    ax_acc.plot(epochs, [r["val_force_accuracy"] for r in rows])
    ax_acc.set(xlabel="epoch", ylabel="held-out force accuracy", ylim=(0, 1))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _net_config(config: BCConfig, obs_space: gym.spaces.Box, action_space: gym.spaces.Dict) -> dict:
    objects = sorted({read_collection_meta(root).get("object_name") or "?" for root in config.dataset})
    return {
        "bc": dataclasses.asdict(config),
        "object": objects[0] if len(objects) == 1 else None,
        "obs_shape": list(obs_space.shape),
        "n_force": int(action_space["force"].n),
        "n_redundant": int(action_space["redundant"].shape[0]),
    }


def train_bc(config: BCConfig) -> tuple["BCPolicy", dict]:
    """Train; returns the policy and the last epoch's metrics."""
    for name in ("epochs", "batch_size", "threads"):
        if getattr(config, name) < 1:
            raise ValueError(f"--{name.replace('_', '-')} must be >= 1, got {getattr(config, name)}")
    torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    device = resolve_device(config.device)
    obs_space, action_space = _spaces(config)
    data = load_many(config.dataset, obs_space, action_space)
    train_data, val_data = split_episodes(data, config.val_fraction, config.seed)
    meta = _net_config(config, obs_space, action_space)
    net = BCNet(tuple(obs_space.shape), meta["n_force"], meta["n_redundant"], config.lstm_hidden, config.hidden)
    # each frame of an episode ends exactly one window: the newest frames are all the training frames
    net.normalize.fit(train_data[schema.TD_OBS][:, -1], config.min_std)
    net = net.to(device)
    with torch.no_grad():
        for part in (train_data, val_data):
            part[schema.TD_OBS] = net.normalize(part[schema.TD_OBS].to(device)).cpu()
    optimizer = torch.optim.Adam(net.parameters(), lr=config.lr)
    # cosine decay to 0: the last epochs settle instead of jumping between solutions
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, T_max=config.epochs)
    val_data = val_data.to(device)
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    with (out / "log.csv").open("w", newline="") as f:
        log = csv.DictWriter(f, fieldnames=LOG_FIELDS)
        log.writeheader()
        for epoch in trange(1, config.epochs + 1, disable=config.quiet, desc="bc", unit="epoch"):
            net.train()
            total = 0.0
            for idx in torch.randperm(len(train_data)).split(config.batch_size):
                loss, _, _ = _losses(net, train_data[idx].to(device), config.redundant_weight, config.obs_noise)
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                optimizer.step()
                total += float(loss.detach()) * len(idx)
            if not math.isfinite(total):
                raise FloatingPointError(
                    f"the BC training loss went non-finite in epoch {epoch}: stopped, no checkpoint written "
                    "(check the dataset with `swrl-rlpd dataset validate`, or lower --lr)"
                )
            schedule.step()
            net.eval()
            with torch.no_grad():
                val_loss, val_mse, correct = _losses(net, val_data, config.redundant_weight)
            row = dict(
                epoch=epoch,
                train_loss=total / len(train_data),
                val_loss=float(val_loss),
                val_force_accuracy=float(correct) / len(val_data),
                val_redundant_mse=float(val_mse),
            )
            rows.append(row)
            log.writerow(row)
            f.flush()
    _plot(rows, out / "loss.png")
    save_checkpoint(out / "checkpoint", net.state_dict(), meta, {"optimizer": optimizer.state_dict(), "epoch": config.epochs})
    return BCPolicy(net.cpu()), rows[-1]


class BCPolicy:
    """`act(obs_window) -> {"force": int, "redundant": np.ndarray}` (deterministic: argmax force)."""

    def __init__(self, net: BCNet):
        self.net = net.eval()

    @classmethod
    def load(cls, run_or_checkpoint: str | Path, object_name: str | None = None) -> "BCPolicy":
        """The policy of a BC run; with `object_name`, one trained on another object is refused."""
        directory = Path(run_or_checkpoint)
        if (directory / "checkpoint").is_dir():
            directory = directory / "checkpoint"
        if not (directory / CONFIG).is_file():
            raise FileNotFoundError(f"no BC checkpoint in {run_or_checkpoint} (train one with `swrl-rlpd train bc`)")
        meta = json.loads((directory / CONFIG).read_text())
        if "bc" not in meta:
            raise ValueError(f"{directory} is not a BC checkpoint (its config has no 'bc' section)")
        if object_name and meta.get("object") not in (None, "?", object_name):
            raise ValueError(
                f"BC checkpoint {directory} was trained on {meta['object']} data, not the {object_name}: "
                "evaluate it with the env of its dataset"
            )
        bc = meta["bc"]
        net = BCNet(tuple(meta["obs_shape"]), meta["n_force"], meta["n_redundant"], bc["lstm_hidden"], tuple(bc["hidden"]))
        weights, _ = load_checkpoint(directory, meta, net.state_dict())
        net.load_state_dict(weights)
        return cls(net)

    def reset(self) -> None:
        """The network reads the whole window every step: nothing to clear."""

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> dict:
        logits, redundant = self.net(torch.as_tensor(np.asarray(obs), dtype=torch.float32).unsqueeze(0))
        return {"force": int(logits[0].argmax()), "redundant": redundant[0].numpy().astype(np.float32)}

    __call__ = act


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_dataclass_args(parser, BCConfig)


def main(args: argparse.Namespace) -> int:
    _, metrics = train_bc(dataclass_from_args(BCConfig, args))
    print(json.dumps(metrics))
    return 0
