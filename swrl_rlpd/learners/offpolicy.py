"""What every off-policy training loop here shares (`train tqc` and the four SwRL trainers).

- `resolve_device`: `auto` picks CUDA when there is one;
- `check_run_folder`: a run folder holds one run; `--resume` needs its checkpoint, a new run must
  not overwrite one;
- `open_log`: the per-episode CSV log, continued on resume;
- `transition`: one env step as the replay buffers store it (observation, actions and rewards
  under the given keys, flags under `next`);
- `target_queue` / `offline_targets`: what a policy's targets need stored with each transition
  beyond the step itself (n-step sums, datasets/nstep.py; Monte-Carlo returns,
  datasets/mc_returns.py), for the online stream and for whole offline episodes;
- `saving_on_exit`: the loop body runs with SIGTERM treated as Ctrl-C; when it ends normally or
  by a signal, the checkpoint is written with further signals held back; when it fails (a
  non-finite loss, a learner's exception), nothing is written and the last good checkpoint stays.
"""

from __future__ import annotations

import contextlib
import csv
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDict

from swrl_rlpd.datasets import schema
from swrl_rlpd.datasets.mc_returns import EpisodeQueue, with_mc_returns
from swrl_rlpd.datasets.nstep import HeldActionQueue, NStepQueue, held_action_transitions, n_step_transitions
from swrl_rlpd.interrupts import signals_deferred, terminate_as_interrupt
from swrl_rlpd.learners.checkpoint import checkpoint_dir
from swrl_rlpd.learners.tqc import TQCConfig

# Small networks gain nothing from more threads, and on a busy machine OpenMP's spinning threads
# make an update 10-40x slower (measured: 2.8 ms with 1 thread, 104 ms with 2 on 2 shared cores).
THREADS_HELP = "torch CPU threads (1 is fastest for small nets and on shared machines)"
# run-config fields every resumed run may change (each trainer adds its own); the buffer may grow
# (checkpoint.refill_replay refuses one too small for the rows saved)
RESUMABLE_RUN_FIELDS = ("steps", "out", "checkpoint_every", "resume", "device", "quiet", "buffer_size")


def resolve_device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def check_run_folder(out: Path, resume: bool) -> None:
    present = checkpoint_dir(out / "checkpoint").exists()
    if present and not resume:
        raise FileExistsError(f"{out} already holds a run: pass --resume to continue it, or choose another --out")
    if resume and not present:
        raise FileNotFoundError(f"--resume: no checkpoint in {out / 'checkpoint'}")


def open_log(path: Path, fields: tuple[str, ...], resume: bool):
    """(file, csv.DictWriter): a new log with its header, or the existing one continued on resume."""
    new = not (resume and path.exists())
    log_file = path.open("w" if new else "a", newline="")
    writer = csv.DictWriter(log_file, fieldnames=fields)
    if new:
        writer.writeheader()
    return log_file, writer


def transition(obs, next_obs, actions: dict[str, torch.Tensor], rewards: dict[str, float],
               terminated: bool, truncated: bool) -> TensorDict:
    """One step: `actions` (key -> tensor) beside the observation, `rewards` (key -> value) and the
    flags under `next` (datasets/schema.py keys)."""
    as_obs = lambda o: torch.as_tensor(np.asarray(o), dtype=torch.float32)  # noqa: E731
    flag = lambda b: torch.tensor([bool(b)])  # noqa: E731
    nxt = {key: torch.tensor([float(value)]) for key, value in rewards.items()}
    nxt.update({
        schema.TD_OBS: as_obs(next_obs),
        schema.TD_TERMINATED: flag(terminated),
        schema.TD_TRUNCATED: flag(truncated),
        schema.TD_DONE: flag(terminated or truncated),
    })
    return TensorDict({schema.TD_OBS: as_obs(obs), **actions, "next": nxt}, batch_size=[])


def target_queue(config: TQCConfig) -> NStepQueue | HeldActionQueue | EpisodeQueue | None:
    """The queue an online transition passes through before it is stored, for a policy whose
    targets look past its step (n_step > 1, action_repeat > 1, mc_bound); None where the step is
    stored as it comes."""
    if config.action_repeat > 1:
        return HeldActionQueue(config.reward_key, config.gamma, config.action_repeat)
    if config.n_step > 1:
        return NStepQueue(config.reward_key, config.gamma, config.n_step)
    if config.mc_bound:
        return EpisodeQueue(config.reward_key, config.gamma)
    return None


def offline_targets(data: TensorDict, episode_index: torch.Tensor, config: TQCConfig) -> TensorDict:
    """Offline transitions [T] (whole episodes in order) as `target_queue` would store them."""
    if config.action_repeat > 1:
        return held_action_transitions(data, episode_index, config.reward_key, config.action_key,
                                       config.gamma, config.action_repeat)
    if config.n_step > 1:
        return n_step_transitions(data, episode_index, config.reward_key, config.gamma, config.n_step)
    if config.mc_bound:
        return with_mc_returns(data, episode_index, config.reward_key, config.gamma)
    return data


@contextlib.contextmanager
def saving_on_exit(save: Callable[[], None]):
    """Run the loop; then `save()` (signals held back) unless the loop failed. A KeyboardInterrupt
    (Ctrl-C, or SIGTERM inside) is saved and raised again; any other exception is raised without
    saving, so the last good checkpoint stays as it was."""
    with terminate_as_interrupt():
        try:
            yield
        except KeyboardInterrupt:
            with signals_deferred(reraise=False):
                save()
            raise
    with signals_deferred():
        save()
