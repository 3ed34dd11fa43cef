"""`swrl-rlpd train tqc --env <gymnasium id> --steps N --out runs/<name>`: TQC on any Gymnasium env
with a Box or Discrete action space (online data only), to check the learner on standard tasks.

The run folder holds `config.json`, `log.csv` (one row per finished episode: step, return, losses),
`eval.json` (deterministic returns at the end) and `checkpoint/` (written every `checkpoint_every`
steps, at exit and on SIGINT/SIGTERM, the replay buffer's rows included, as one atomic unit). `--resume` continues from the checkpoint: the episode
that was running when it was written is dropped and a new one starts.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from tqdm import tqdm

from swrl_rlpd.config import add_dataclass_args, dataclass_from_args, save_config
from swrl_rlpd.datasets import schema
from swrl_rlpd.datasets.replay import MixedReplay, online_buffer
from swrl_rlpd.interrupts import signals_deferred
from swrl_rlpd.learners.checkpoint import (
    load_checkpoint,
    refill_replay,
    replay_rows,
    save_checkpoint,
)
from swrl_rlpd.learners.offpolicy import (
    RESUMABLE_RUN_FIELDS,
    THREADS_HELP,
    check_run_folder,
    open_log,
    resolve_device,
    saving_on_exit,
    target_queue,
    transition,
)
from swrl_rlpd.learners.tqc import DEFAULT_NOISE_STEPS, TQCAgent, TQCConfig

LOG_FIELDS = ("step", "episode", "episode_return", "episode_length", "loss_critic", "loss_actor", "entropy", "alpha", "time_s")
# fields a resumed run may change; everything else must match the checkpoint
RESUMABLE = tuple(f"run.{k}" for k in RESUMABLE_RUN_FIELDS + ("threads", "eval_episodes"))


@dataclasses.dataclass
class TrainTQCConfig:
    env: str = dataclasses.field(default="Pendulum-v1", metadata={"help": "Gymnasium id (module:Id works)"})
    steps: int = dataclasses.field(default=20_000, metadata={"help": "total env steps"})
    out: str = dataclasses.field(default="runs/tqc", metadata={"help": "run folder"})
    seed: int = 0
    learning_starts: int = dataclasses.field(default=1_000, metadata={"help": "random-action steps before learning"})
    buffer_size: int = 1_000_000
    checkpoint_every: int = 10_000
    eval_episodes: int = dataclasses.field(default=5, metadata={"help": "deterministic episodes at the end"})
    device: str = dataclasses.field(default="auto", metadata={"help": "auto (CUDA if present), cpu, cuda"})
    threads: int = dataclasses.field(default=1, metadata={"help": THREADS_HELP})
    resume: bool = dataclasses.field(default=False, metadata={"help": "continue the run in --out"})
    quiet: bool = dataclasses.field(default=False, metadata={"help": "no progress bar"})


def evaluate(agent: TQCAgent, env_id: str, episodes: int, seed: int) -> list[float]:
    """Returns of `episodes` deterministic episodes."""
    env = gym.make(env_id)
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(agent.act(obs, deterministic=True))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    env.close()
    return returns


def _run_config(run: TrainTQCConfig, agent: TQCConfig) -> dict:
    return {"run": dataclasses.asdict(run), "agent": dataclasses.asdict(agent)}


def train(run: TrainTQCConfig, agent_config: TQCConfig = TQCConfig()) -> tuple[TQCAgent, dict]:
    """Train (or resume) one run; returns the agent and a summary dict."""
    for name in ("steps", "buffer_size", "checkpoint_every", "threads"):
        if getattr(run, name) < 1:
            raise ValueError(f"--{name.replace('_', '-')} must be >= 1, got {getattr(run, name)}")
    if agent_config.action_repeat > 1:
        raise ValueError("--action-repeat is a setting of the SwRL S_R policy (train swrl --sr-action-repeat); "
                         "train tqc decides every env step: leave it at 1")
    out = Path(run.out)
    ckpt_dir = out / "checkpoint"
    check_run_folder(out, run.resume)
    try:
        env = gym.make(run.env)
    except gym.error.Error as err:
        raise ValueError(f"--env {run.env}: {err}") from err
    if not isinstance(env.action_space, (gym.spaces.Box, gym.spaces.Discrete)):
        raise ValueError(
            f"{run.env} has a {type(env.action_space).__name__} action space; `train tqc` handles Box or "
            "Discrete (use `train swrl` for the SwRL envs)"
        )
    torch.set_num_threads(run.threads)
    torch.manual_seed(run.seed)
    env.action_space.seed(run.seed)
    agent = TQCAgent(env.observation_space, env.action_space, agent_config, resolve_device(run.device))
    # RAM up to 2 GiB of transitions (flat observations need little), a memmap beyond
    obs_floats = int(np.prod(env.observation_space.shape))
    transition_bytes = 4 * (2 * obs_floats + int(np.prod(env.action_space.shape or (1,))) + 1) + 3
    buffer = online_buffer(
        run.buffer_size, memmap_above=max(200_000, 2**31 // transition_bytes), scratch_dir=out / "replay_memmap"
    )
    replay = MixedReplay(buffer, None, ratio=0.0)
    c = agent_config
    queue = target_queue(c)  # n-step sums or Monte-Carlo returns: stored once known
    config = _run_config(run, agent_config)
    step, episode, elapsed = 0, 0, 0.0
    if run.resume:
        weights, state = load_checkpoint(ckpt_dir, config, agent.state_dict(), ignore=RESUMABLE)
        agent.load_state_dict(weights)
        agent.load_optimizer_state_dict(state["optimizers"])
        step, episode, elapsed = state["step"], state["episode"], state["time_s"]
        torch.set_rng_state(state["torch_rng"])
        env.action_space.np_random.bit_generator.state = state["action_space_rng"]
        refill_replay(buffer, ckpt_dir, "online")
    out.mkdir(parents=True, exist_ok=True)
    save_config(run, out / "run_config.json")
    save_config(agent_config, out / "agent_config.json")

    def checkpoint() -> None:
        state = {
            "optimizers": agent.optimizer_state_dict(),
            "step": step,
            "episode": episode,
            "time_s": elapsed + time.monotonic() - t0,
            "torch_rng": torch.get_rng_state(),
            "action_space_rng": env.action_space.np_random.bit_generator.state,
        }
        save_checkpoint(ckpt_dir, agent.state_dict(), config, state, {"online": replay_rows(buffer)})

    log_file, log = open_log(out / "log.csv", LOG_FIELDS, run.resume)
    t0 = time.monotonic()
    episode_steps = (env.spec.max_episode_steps if env.spec else None) or DEFAULT_NOISE_STEPS
    agent.start_episode(episode_steps)
    obs, _ = env.reset(seed=run.seed + episode)
    ep_return, ep_length, metrics = 0.0, 0, {}
    bar = tqdm(total=run.steps, initial=step, disable=run.quiet, desc=f"tqc {run.env}", unit="step")

    def save_at_exit() -> None:
        if step % run.checkpoint_every:  # not just written by the loop
            checkpoint()

    try:
        with saving_on_exit(save_at_exit):  # Ctrl-C and SIGTERM save too; a failure keeps the last one
            while step < run.steps:
                action = env.action_space.sample() if step < run.learning_starts else agent.act(obs)
                next_obs, reward, terminated, truncated, _ = env.step(action)
                step_td = transition(obs, next_obs, {schema.TD_ACTION: agent.action_to_policy(action)},
                                     {schema.TD_REWARD: reward}, terminated, truncated)
                for row in queue.push(step_td, terminated or truncated) if queue is not None else (step_td,):
                    buffer.add(row)
                ep_return += float(reward)
                ep_length += 1
                step += 1
                if step > run.learning_starts and len(buffer):
                    with signals_deferred():  # an interrupt lands after the update: a checkpoint holds whole ones
                        metrics = agent.update(replay.sample(agent_config.batch_size, chunks=agent_config.utd))
                    if not all(np.isfinite(list(metrics.values()))):
                        raise FloatingPointError(
                            f"non-finite losses {metrics} at step {step}: training stopped; the last good "
                            f"checkpoint in {ckpt_dir} is kept"
                        )
                if terminated or truncated:
                    episode += 1
                    row = dict(step=step, episode=episode, episode_return=ep_return, episode_length=ep_length)
                    row.update({k: metrics.get(k, "") for k in ("loss_critic", "loss_actor", "entropy", "alpha")})
                    row["time_s"] = round(elapsed + time.monotonic() - t0, 3)
                    log.writerow(row)
                    log_file.flush()
                    bar.set_postfix(ret=f"{ep_return:.1f}")
                    agent.start_episode(episode_steps)
                    obs, _ = env.reset(seed=run.seed + episode)
                    ep_return, ep_length = 0.0, 0
                else:
                    obs = next_obs
                if step % run.checkpoint_every == 0:
                    with signals_deferred():
                        checkpoint()
                bar.update(1)
    finally:
        bar.close()
        log_file.close()
        env.close()
    returns = evaluate(agent, run.env, run.eval_episodes, seed=10_000 + run.seed) if run.eval_episodes else []
    summary = {"step": step, "episodes": episode, "eval_returns": returns,
               "eval_mean_return": float(np.mean(returns)) if returns else None}
    (out / "eval.json").write_text(json.dumps(summary, indent=2) + "\n")
    return agent, summary


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_dataclass_args(parser, TrainTQCConfig)
    add_dataclass_args(parser, TQCConfig)


def main(args: argparse.Namespace) -> int:
    run = dataclass_from_args(TrainTQCConfig, args)
    agent_config = dataclass_from_args(TQCConfig, args)
    _, summary = train(run, agent_config)
    print(json.dumps(summary))
    return 0
