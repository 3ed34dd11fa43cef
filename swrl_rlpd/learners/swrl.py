"""SwRL training: one policy per task subspace, learning side by side from the same env steps.

Trainers (`swrl-rlpd train <name>`), all on the SwRL envs' Dict action (force index + S_R box);
their policies, keys and acting live in swrl_policy.py, the presets in presets.py, what every
off-policy loop shares in offpolicy.py:
- `swrl`: the S_K policy (discrete TQC over the delta-F index, reward R_SK) and the S_R policy
  (continuous TQC over the S_R accelerations, reward R_SR). Each has its own actor, critics,
  online buffer and offline buffer; they read the same observation and one env step feeds both;
  every `update_every` steps each gets `updates_per_round` updates, the two policies in parallel
  (`parallel_learners`, default): in a learner process each (`learner_backend="process"`, the
  default on CPU, learner_process.py: no shared GIL) or a thread each (on a GPU, inside an
  executor's worker, or `--learner-backend thread`); either way the same weights as one after the
  other. With `act_while_learning` the env steps on through
  the next `update_every` steps while a round runs, acting with copies of the actors from before
  it (one round stale): other weights than the default loop's, the same with every backend.
- `vanilla`: the paper's "RL" baseline, one continuous TQC over the concatenated action
  [force, redundant] with reward R_SK + R_SR (the force bins: swrl_policy.py).
- `swrl-sr`: the S_R policy alone, the force from the Manual rule (policies/manual.py).
- `swrl-sk`: the S_K policy alone, the S_R accelerations held at 0 (as Manual does).

The algorithm, as in the loop below: act with both policies (stochastic), step the env, store the
transition in every policy's online buffer, and, once `learning_starts` transitions are in, update
each policy on batches of its `MixedReplay` (RLPD: `offline_ratio` of every batch from the Manual
data, the rest online; the S_K actor may add behaviour cloning on the offline rows, preset
`cpu-bc`).

Offline Manual data: each policy samples `offline_ratio` of every batch from the datasets given
with `--dataset` (on the valve tasks, the shipped `datasets/<object>_manual` when none is given).
By default 0.5 on the valve tasks, 0 on the others; `--offline-ratio-sk` / `--offline-ratio-sr`
set it per policy (vanilla uses the S_K value), 0 for online data only. A dataset of another
object is refused.

Run folder: `config.json` (trainer, run and agent configs), `train_log.csv` (one row per episode:
return_sk, return_sr, length, final object joint position, termination, losses),
`train_summary.json` (steps, wall time, time in simulation vs learning), `checkpoint/` (weights,
optimizer and RNG state and the online buffers' filled rows, one atomic unit; every
`checkpoint_every` steps, at exit, and on SIGINT or SIGTERM) so `--resume` continues the same run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Optional

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from tqdm import tqdm

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.config import add_dataclass_args, dataclass_from_args, save_config
from swrl_rlpd.datasets import schema
from swrl_rlpd.datasets.lerobot_io import read_collection_meta
from swrl_rlpd.datasets.replay import EPISODE_INDEX, MixedReplay, load_many, online_buffer
from swrl_rlpd.datasets.shipped import shipped_dataset
from swrl_rlpd.envs.articulated_env import EnvConfig
from swrl_rlpd.envs.objects import get_object
from swrl_rlpd.envs.rewards import relabel_alive
from swrl_rlpd.executor import in_worker
from swrl_rlpd.interrupts import signals_deferred
from swrl_rlpd.learners.checkpoint import (
    CONFIG,
    load_checkpoint,
    refill_replay,
    replay_rows,
    save_checkpoint,
)
from swrl_rlpd.learners.learner_process import LearnerDied, LearnerProcess
from swrl_rlpd.learners.offpolicy import (
    RESUMABLE_RUN_FIELDS,
    check_run_folder,
    offline_targets,
    open_log,
    resolve_device,
    saving_on_exit,
    target_queue,
    transition,
)
from swrl_rlpd.learners.presets import (
    PRESETS,
    agent_config_for,
    dagger_rule_for,
    demonstrations_for,
    policy_overrides,
    env_settings_for,
)
from swrl_rlpd.learners.swrl_policy import (
    POLICIES,
    SwRLPolicy,
    buffer_keys,
    build_agents,
    continuous_to_force_index,
    force_index_to_continuous,
)
from swrl_rlpd.learners.tqc import TQCConfig
from swrl_rlpd.policies.manual import ManualPolicy

TRAINERS = tuple(POLICIES)
LEARNER_BACKENDS = ("process", "thread")

@dataclasses.dataclass
class SwRLConfig:
    env: str = dataclasses.field(default="swrl_rlpd/HandwheelValve-v0", metadata={"help": "SwRL env id"})
    steps: int = dataclasses.field(default=100_000, metadata={"help": "total env steps"})
    out: str = dataclasses.field(default="runs/swrl", metadata={"help": "run folder"})
    dataset: tuple[str, ...] = dataclasses.field(
        default=(), metadata={"help": "Manual-controller LeRobot datasets for the offline buffers"}
    )
    offline_ratio_sk: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "offline share of S_K batches (default 0.5 on valves with a dataset, else 0)"}
    )
    offline_ratio_sr: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "offline share of S_R batches (default as for S_K)"}
    )
    preset: str = dataclasses.field(
        default="cpu", metadata={"help": f"a preset of learners/presets.py, one of {', '.join(PRESETS)}: 'cpu' is "
                                         "the paper's recipe at CPU size, 'paper' the paper's sizes and cadence, for a GPU"}
    )
    update_every: Optional[int] = dataclasses.field(
        default=None, metadata={"help": "env steps between update rounds (default from the preset)"}
    )
    updates_per_round: Optional[int] = dataclasses.field(
        default=None, metadata={"help": "gradient updates per policy per round (default from the preset)"}
    )
    episode_time_limit: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "seconds of articulation per training episode (default: the object's)"}
    )
    sk_init_alpha: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "initial temperature of the S_K policy (default from the preset)"}
    )
    sr_init_alpha: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "initial temperature of the S_R policy (default from the preset)"}
    )
    sr_actor_init_std: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "S_R actor starts at mean 0 with this std (default from the preset)"}
    )
    sk_bc_weight: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "behaviour-cloning weight of the S_K actor on offline rows (default from the preset)"}
    )
    sr_bc_weight: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "behaviour-cloning weight of the S_R actor on offline rows (default from the preset)"}
    )
    sr_bc_q_filter: Optional[bool] = dataclasses.field(
        default=None, metadata={"help": "clone the S_R actor only on the offline rows where its critic values the "
                                         "demonstrated action at least as high as its own (Q-filter; default from the preset)"}
    )
    sr_gamma: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "discount of the S_R policy's critic (default from the preset, else 0.99)"}
    )
    sr_mc_bound: Optional[bool] = dataclasses.field(
        default=None, metadata={"help": "lift the S_R critic's targets to at least each row's Monte-Carlo return "
                                         "(MCAC; datasets/mc_returns.py; default from the preset)"}
    )
    sr_action_repeat: Optional[int] = dataclasses.field(
        default=None, metadata={"help": "the S_R policy decides every k env steps and holds its action in between "
                                         "(k-step transitions; TQCConfig.action_repeat; default from the preset, else 1)"}
    )
    sr_noise_beta: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "temporal colour of the S_R policy's acting noise, power ~ 1/f^beta "
                                         "(0 white, TQC's; 1 pink; default from the preset, else 0)"}
    )
    sk_bc_rows: Optional[str] = dataclasses.field(
        default=None,
        metadata={"help": "rows of the S_K behaviour cloning: 'offline' (the demonstrations) or 'all' (every row, "
                  "toward the Manual rule's choice in its observation, DAgger-style; default from the preset)"},
    )
    vanilla_bc_rows: Optional[str] = dataclasses.field(
        default=None,
        metadata={"help": "rows of the vanilla baseline's behaviour cloning: 'offline' (the demonstrations) or 'all' "
                  "(its force coordinate also on every row, toward the Manual rule's choice, as --sk-bc-rows all "
                  "labels S_K; its S_R accelerations stay cloned on the demonstrations only; default 'offline')"},
    )
    sr_alive: Optional[str] = dataclasses.field(
        default=None,
        metadata={"help": "when R_SR is paid: 'always' (the paper) or 'progress' (only while the object "
                  "moves; envs/rewards.py); the offline rows are relabelled to match (default from the preset)"},
    )
    sr_max_rot_offset: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "rad, clamp on the accumulated S_R rotation (EnvConfig.max_rot_offset; default "
                                         "from the preset, else 0.6); its checkpoints are evaluated with it"}
    )
    sr_max_trans_offset: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "m, clamp on the accumulated S_R translation (EnvConfig.max_trans_offset; "
                                         "default from the preset, else 0.1); its checkpoints are evaluated with it"}
    )
    sr_action: Optional[str] = dataclasses.field(
        default=None, metadata={"help": "what the S_R action means: 'acceleration' (the paper) or 'target' (the S_R pose "
                                         "as a fraction of the offset clamp, reached by the planner's PD loop; "
                                         "EnvConfig.sr_action); default from the preset, else 'acceleration'"}
    )
    learning_starts: int = dataclasses.field(default=1_000, metadata={"help": "online steps before updates"})
    buffer_size: Optional[int] = dataclasses.field(
        default=None, metadata={"help": "online rows per policy (default: --steps, so every online step stays, as in "
                                         "RLPD and the paper: 1e6 rows for 1e6 steps); a resumed run may raise it"},
    )
    checkpoint_every: int = 10_000
    seed: int = 0
    device: str = dataclasses.field(default="auto", metadata={"help": "auto (CUDA if present), cpu, cuda"})
    torch_threads: int = dataclasses.field(
        default=1,
        metadata={"help": "torch intra-op threads (1: these small networks gain little from 2 threads, "
                  "and lose 5-10x when the cores are shared)"},
    )
    parallel_learners: bool = dataclasses.field(
        default=True,
        metadata={"help": "update the policies at the same time, one core each; the same results as "
                  "one after the other (--no-parallel-learners)"},
    )
    learner_backend: str = dataclasses.field(
        default="process",
        metadata={"help": "parallel learners in 'process'es (one per policy; threads instead on a GPU or inside an "
                  "executor's worker: a local pool's or Ray's) or 'thread's (the GIL serialises their Python halves)"},
    )
    act_while_learning: bool = dataclasses.field(
        default=False,
        metadata={"help": "step the env through the next update_every steps while the learners run a round, "
                  "acting with the actors as they were before it (one round stale; bench train measures the "
                  "gain); not the weights of the default loop, but the same ones with every backend"},
    )
    resume: bool = dataclasses.field(default=False, metadata={"help": "continue the run in --out"})
    quiet: bool = dataclasses.field(default=False, metadata={"help": "no progress bar"})


# fields a resumed run may change; everything else must match the checkpoint
RESUMABLE = tuple(f"run.{k}" for k in RESUMABLE_RUN_FIELDS + ("torch_threads", "parallel_learners", "learner_backend"))
LOG_FIELDS = (
    "episode", "env_step", "return_sk", "return_sr", "length", "final_joint_pos", "articulated",
    "termination", "loss_critic_sk", "loss_actor_sk", "loss_critic_sr", "loss_actor_sr",
    "loss_critic_vanilla", "loss_actor_vanilla", "time_s",
)


# --- the trainer ---------------------------------------------------------------------------------
def _object_of(env: gym.Env) -> str:
    return str(env.unwrapped.object_name)


def default_offline_ratio(given: Optional[float], object_name: str, has_dataset: bool) -> float:
    if given is not None:
        return float(given)
    return 0.5 if has_dataset and get_object(object_name).offline_data_by_default else 0.0


class SwRLTrainer:
    """Builds env, agents and buffers for one trainer (`swrl`, `vanilla`, `swrl-sr`, `swrl-sk`)."""

    def __init__(self, trainer: str, run: SwRLConfig, agent_config: TQCConfig):
        if trainer not in TRAINERS:
            raise ValueError(f"unknown trainer {trainer!r}; choose one of {', '.join(TRAINERS)}")
        if run.preset not in PRESETS:
            raise ValueError(f"unknown preset {run.preset!r}; choose one of {', '.join(PRESETS)}")
        self.trainer, self.run, self.agent_config = trainer, run, agent_config
        preset = PRESETS[run.preset]
        self.update_every = run.update_every or preset["update_every"]
        self.updates_per_round = run.updates_per_round or preset["updates_per_round"]
        if self.update_every < 1 or self.updates_per_round < 1:
            raise ValueError("update_every and updates_per_round must be >= 1")
        if run.learner_backend not in LEARNER_BACKENDS:
            raise ValueError(f"--learner-backend must be one of {', '.join(LEARNER_BACKENDS)}, got {run.learner_backend!r}")
        if run.buffer_size is None:
            run = self.run = dataclasses.replace(run, buffer_size=run.steps)
        for name in ("steps", "buffer_size", "checkpoint_every", "torch_threads"):
            if getattr(run, name) < 1:
                raise ValueError(f"--{name.replace('_', '-')} must be >= 1, got {getattr(run, name)}")
        self.out = Path(run.out)
        self.env_settings = env_settings_for(run)
        self.env_config = EnvConfig(time_limit=run.episode_time_limit, **self.env_settings)
        try:
            self.env = gym.make(run.env, config=self.env_config)
        except gym.error.Error as err:
            raise ValueError(f"--env {run.env}: {err}") from err
        if not isinstance(self.env.action_space, gym.spaces.Dict):
            raise ValueError(f"{run.env} is not a SwRL env (Dict action force + redundant); use `train tqc`")
        self.object_name = _object_of(self.env)
        self.device = resolve_device(run.device)
        torch.set_num_threads(run.torch_threads)
        torch.manual_seed(run.seed)
        self.names = POLICIES[trainer]
        self.policy_overrides = {n: v for n, v in policy_overrides(run).items() if n in self.names}
        self.agents = build_agents(self.names, self.env, agent_config, self.device, self.policy_overrides)
        for i, n in enumerate(self.names):  # each update's noise from its own stream: thread-order free
            self.agents[n].use_generator(1_000 * run.seed + i + 1)
        self.policy = SwRLPolicy(self.agents, self.env, deterministic=False)
        self._learners = None  # parallel_learners: a thread pool made in train(), or a LearnerProcess per policy
        self.learners_used: str | None = None  # train() decides: "sequential", "process" or "thread"
        self._round = None  # the update round in flight (act_while_learning) and its learners' handles
        self._held: list[TensorDict] = []  # transitions stepped meanwhile: stored when the round ends
        self._round_done: dict[str, dict] = {}  # its policies that have finished
        self.n_force = int(self.env.action_space["force"].n)
        # policies cloned toward the Manual rule on every row store its choice in each transition
        self.expert_labelled = tuple(n for n in self.names if self.agents[n].config.bc_rows == "all")
        if set(self.expert_labelled) - {"sk", "vanilla"}:
            raise ValueError("bc_rows='all' clones toward the Manual force rule, which only the S_K policy and the "
                             "vanilla baseline's force coordinate act in: set it for sk or vanilla, not "
                             f"{sorted(set(self.expert_labelled) - {'sk', 'vanilla'})}")
        self.expert = (ManualPolicy(self.env, near_limit_cut=dagger_rule_for(run) == "manual")
                       if self.expert_labelled else None)
        self.keys = {n: buffer_keys(n) + ([schema.TD_EXPERT_ACTION] if n in self.expert_labelled else [])
                     for n in self.names}
        # n-step and mc_bound policies store each transition once what their targets need is known
        self.target_queues = {n: q for n, a in self.agents.items() if (q := target_queue(a.config)) is not None}
        self.datasets = tuple(run.dataset) or self._shipped_dataset()
        ratios = {
            "sk": default_offline_ratio(run.offline_ratio_sk, self.object_name, bool(self.datasets)),
            "sr": default_offline_ratio(run.offline_ratio_sr, self.object_name, bool(self.datasets)),
        }
        ratios["vanilla"] = ratios["sk"]
        offline = self._offline_data() if any(ratios[n] > 0 for n in self.names) else None
        self.buffers = {
            n: online_buffer(run.buffer_size, scratch_dir=self.out / f"replay_memmap_{n}") for n in self.names
        }
        self.replays = {}
        self._offline_frames = {}  # input statistics for obs_norm come from these when a policy has offline data
        for n in self.names:
            offline_n = None
            if ratios[n] > 0:
                data = offline_targets(offline.select(*self.keys[n]), offline[EPISODE_INDEX], self.agents[n].config)
                offline_n = TensorDictReplayBuffer(storage=LazyTensorStorage(len(data)))
                offline_n.extend(data)
                self._offline_frames[n] = data[schema.TD_OBS]
            self.replays[n] = MixedReplay(self.buffers[n], offline_n, ratios[n])
        self.ratios = {n: ratios[n] for n in self.names}
        self.step = self.episode = 0
        self.updates = {n: 0 for n in self.names}
        self.timing = {"sim_s": 0.0, "learn_s": 0.0, "act_s": 0.0, "prior_wall_s": 0.0}

    def _shipped_dataset(self) -> tuple[str, ...]:
        """The valve tasks use shipped data by default when none is given: the Manual dataset, or the
        one the preset's `demonstrations` names."""
        if not get_object(self.object_name).offline_data_by_default:
            return ()
        kind = demonstrations_for(self.run)
        shipped = shipped_dataset(self.object_name, kind)
        if shipped is None and kind != "manual":
            raise FileNotFoundError(
                f"preset {self.run.preset!r} mixes in datasets/{self.object_name}_{kind}, which is missing: "
                "rebuild the shipped datasets with `bash datasets/regenerate.sh`, or name one with --dataset"
            )
        return (str(shipped),) if shipped else ()

    def _offline_data(self) -> TensorDict:
        if not self.datasets:
            raise ValueError(
                "an offline ratio above 0 needs Manual data: pass --dataset datasets/<name> "
                "or set --offline-ratio-sk 0 --offline-ratio-sr 0"
            )
        for root in self.datasets:
            recorded = read_collection_meta(root).get("object_name")
            if recorded and recorded != self.object_name:
                raise ValueError(
                    f"--dataset {root} holds {recorded} episodes, but --env {self.run.env} is the {self.object_name}: "
                    f"offline data must come from the env it is mixed into (datasets/{self.object_name}_manual)"
                )
        data = load_many(self.datasets, self.env.observation_space, self.env.action_space)
        nxt, cfg = data["next"], self.env_config
        if cfg.sr_action == "target":
            moving = int((data[schema.TD_ACTION_REDUNDANT] != 0).any(-1).sum())
            if moving:
                raise ValueError(
                    f"the S_R actions of {', '.join(map(str, self.datasets))} are accelerations ({moving} rows are not 0), "
                    "but this run reads S_R actions as pose targets (sr_action 'target'): only demonstrations that "
                    "hold the grasp pose (datasets/<object>_manual) mean the same in both; use those, or "
                    "--sr-action acceleration"
                )
        nxt[schema.TD_REWARD_SR] = relabel_alive(
            nxt[schema.TD_REWARD_SR], nxt[schema.TD_REWARD_SK], nxt[schema.TD_OBJECT_JOINT_VEL],
            self.env.unwrapped.velocity_band, cfg.sr_alive, cfg.terminal_reward,
        )
        nxt[schema.TD_REWARD] = nxt[schema.TD_REWARD_SK] + nxt[schema.TD_REWARD_SR]
        if self.expert is not None:
            data[schema.TD_EXPERT_ACTION] = self._expert_labels(data[schema.TD_OBS][:, -1])
        if "vanilla" in self.names:
            force = force_index_to_continuous(data[schema.TD_ACTION_FORCE], self.n_force).unsqueeze(-1)
            data[schema.TD_ACTION] = torch.cat([force, data[schema.TD_ACTION_REDUNDANT]], dim=-1)
        return data

    # transitions --------------------------------------------------------------------------------
    def transition(self, obs, action: dict, next_obs, info: dict, terminated: bool, truncated: bool) -> TensorDict:
        """The one env step as the buffers store it (every policy's action and reward keys)."""
        force = torch.tensor(int(action["force"]), dtype=torch.int64)
        redundant = torch.as_tensor(np.asarray(action["redundant"]), dtype=torch.float32)
        r_sk, r_sr = float(info["reward_sk"]), float(info["reward_sr"])
        # vanilla stores the continuous force it sampled, the other trainers the index's bin centre
        force_u = action["force_u"] if "force_u" in action else float(force_index_to_continuous(force, self.n_force))
        actions = {
            schema.TD_ACTION_FORCE: force,
            schema.TD_ACTION_REDUNDANT: redundant,
            schema.TD_ACTION: torch.cat([torch.tensor([force_u]), redundant]),
        }
        if self.expert is not None:  # the rule's choice in this observation (the window's newest frame)
            actions[schema.TD_EXPERT_ACTION] = self._expert_labels(torch.as_tensor(np.asarray(obs)[-1:]))[0]
        rewards = {schema.TD_REWARD_SK: r_sk, schema.TD_REWARD_SR: r_sr, schema.TD_REWARD: r_sk + r_sr}
        return transition(obs, next_obs, actions, rewards, terminated, truncated)

    def _expert_labels(self, frames: torch.Tensor) -> torch.Tensor:
        """The Manual rule's force choice for each newest frame [T, F]: its index (S_K), or for the
        vanilla baseline its bin centre [T, 1], the label of the force coordinate alone."""
        index = self.expert.force_indices(frames)
        if "vanilla" in self.expert_labelled:
            return force_index_to_continuous(index, self.n_force).to(torch.float32).unsqueeze(-1)
        return index

    def act(self, obs) -> dict:
        """A stochastic env action; vanilla also returns the sampled continuous force `force_u`."""
        if "vanilla" in self.agents:
            u = self.agents["vanilla"].act(obs)
            return {
                "force": continuous_to_force_index(u[0], self.n_force),
                "redundant": u[1:].astype(np.float32),
                "force_u": float(u[0]),
            }
        return self.policy.act(obs)

    def add(self, td: TensorDict) -> None:
        if self._round is not None:  # learner processes may be reading the storage: it stays as drawn
            self._held.append(td)
            return
        episode_over = bool(td["next", schema.TD_DONE])
        for n in self.names:
            row = td.select(*self.keys[n])
            if n in self.target_queues:
                for complete in self.target_queues[n].push(row, episode_over):
                    self.buffers[n].add(complete)
            else:
                self.buffers[n].add(row)

    def _fit_obs_norm(self, name: str) -> None:
        """obs_norm: fit a policy's input statistics once, before its first update, on its offline
        frames or else on the online frames gathered so far (learning_starts of them)."""
        buffer = self.buffers[name]
        frames = self._offline_frames.get(name)
        if frames is None:
            frames = buffer.storage[: len(buffer)][schema.TD_OBS]
        self.agents[name].fit_obs_norm(frames)

    def update_round(self) -> dict[str, float]:
        """`updates_per_round` updates of every policy, waited for. The batches' indices are drawn
        here, in the order the sequential loop draws them; each policy's updates then run in its own
        thread or process (with `parallel_learners`) or one policy after the other, each gathering
        its rows itself. An update reads only its batch and its own agent (its noise from the
        agent's generator), so every way gives the same weights."""
        self.submit_round()
        return self.finish_round()

    def submit_round(self) -> None:
        """Start an update round (`update_round` without the wait)."""
        processes = isinstance(self._learners, dict)
        batches: dict[str, list] = {n: [] for n in self.names}
        for _ in range(self.updates_per_round):
            for n in self.names:
                c = self.agents[n].config
                if c.obs_norm and self.updates[n] == 0 and not batches[n]:
                    self._fit_obs_norm(n)
                batches[n].append(self.replays[n].draw(c.batch_size, chunks=c.utd))
        if processes and not self._learners:  # forked now that the online storage is allocated
            self._learners = {n: LearnerProcess(n, self.agents[n], self.replays[n], self.run.torch_threads)
                              for n in self.names}

        def learn(name: str) -> dict[str, float]:
            # the rows are gathered here, in the policy's own thread: the storage is not written
            # while a round is in flight (`add` holds the new transitions)
            for drawn in batches[name]:
                metrics = self.agents[name].update(self.replays[name].gather(drawn))
            return metrics

        if isinstance(self._learners, dict):  # learner processes
            for n in self.names:
                self._learners[n].submit(batches[n])
            self._round = {n: self._learners[n].result for n in self.names}
        elif self._learners is not None:
            self._round = {n: self._learners.submit(learn, n).result for n in self.names}
        else:  # one policy after the other, now
            done = {n: learn(n) for n in self.names}
            self._round = {n: (lambda n=n: done[n]) for n in self.names}

    def finish_round(self) -> dict[str, float]:
        """Wait for the round in flight (a learner's death or exception surfaces here), then store
        the transitions stepped meanwhile; {} when none is in flight."""
        if self._round is None:
            return {}
        for n in list(self._round):  # an interrupt between two waits leaves only the other to wait for
            try:
                self._round_done[n] = self._round[n]()
            except Exception:  # the learner failed or died: the run stops, without this round
                self._round, self._round_done, self._held = None, {}, []
                raise
            del self._round[n]
        results, self._round, self._round_done = self._round_done, None, {}
        held, self._held = self._held, []
        for td in held:
            self.add(td)
        out: dict[str, float] = {}
        for n, m in results.items():
            self.updates[n] += self.updates_per_round
            out[f"loss_critic_{n}"], out[f"loss_actor_{n}"] = m["loss_critic"], m["loss_actor"]
        return out

    # checkpoints --------------------------------------------------------------------------------
    def full_config(self) -> dict:
        return {
            "trainer": self.trainer,
            "policies": list(self.names),
            "run": dataclasses.asdict(self.run),
            "agent": dataclasses.asdict(self.agent_config),
            "policy_overrides": self.policy_overrides,
            "env": self.env_settings,  # evaluation acts through the same S_R interface
            "update_every": self.update_every,
            "updates_per_round": self.updates_per_round,
            "offline_ratio": self.ratios,
            "datasets": list(self.datasets),
            "object": self.object_name,
        }

    def weights(self) -> dict[str, torch.Tensor]:
        return {f"{n}.{k}": v for n, a in self.agents.items() for k, v in a.state_dict().items()}

    def save(self, wall_s: float) -> None:
        if isinstance(self._learners, dict):
            for learner in self._learners.values():
                learner.pull_state()  # the optimizer and generator states live in the processes
        state = {
            "optimizers": {n: a.optimizer_state_dict() for n, a in self.agents.items()},
            "step": self.step,
            "episode": self.episode,
            "updates": dict(self.updates),
            "timing": {**self.timing, "prior_wall_s": wall_s},
            "torch_rng": torch.get_rng_state(),
        }
        replay = {n: replay_rows(b) for n, b in self.buffers.items()}
        save_checkpoint(self.out / "checkpoint", self.weights(), self.full_config(), state, replay)

    def restore(self) -> None:
        weights, state = load_checkpoint(self.out / "checkpoint", self.full_config(), self.weights(), ignore=RESUMABLE)
        for n, a in self.agents.items():
            a.load_state_dict({k[len(n) + 1:]: v for k, v in weights.items() if k.startswith(n + ".")})
            a.load_optimizer_state_dict(state["optimizers"][n])
            refill_replay(self.buffers[n], self.out / "checkpoint", n)
        self.step, self.episode = state["step"], state["episode"]
        self.updates = dict(state["updates"])
        self.timing = dict(state["timing"])
        torch.set_rng_state(state["torch_rng"])

    # the loop -----------------------------------------------------------------------------------
    def train(self) -> dict:
        run, out = self.run, self.out
        check_run_folder(out, run.resume)
        if run.resume:
            self.restore()
        out.mkdir(parents=True, exist_ok=True)
        (out / CONFIG).write_text(json.dumps(self.full_config(), indent=2, default=str) + "\n")
        save_config(self.agent_config, out / "agent_config.json")
        log_file, log = open_log(out / "train_log.csv", LOG_FIELDS, run.resume)
        prior_wall = self.timing["prior_wall_s"]
        t0 = time.monotonic()
        wall = lambda: prior_wall + time.monotonic() - t0  # noqa: E731
        bar = tqdm(total=run.steps, initial=self.step, disable=run.quiet, desc=f"{self.trainer} {self.object_name}", unit="step")
        self.learners_used = self._choose_learners()
        if self.learners_used == "process":
            self._learners = {}  # a LearnerProcess per policy, forked at the first update round
        elif self.learners_used == "thread":
            threads = run.torch_threads
            self._learners = ThreadPoolExecutor(len(self.names), thread_name_prefix="learner",
                                                initializer=lambda: torch.set_num_threads(threads))

        def save_at_exit() -> None:
            if self.step % run.checkpoint_every:  # not just written by the loop
                self.save(wall())

        for agent in self.agents.values():
            agent.act_with_snapshot(run.act_while_learning)
        try:
            with saving_on_exit(save_at_exit):  # Ctrl-C and SIGTERM save too; a failure keeps the last one
                try:
                    self._loop(log, log_file, bar, wall)
                finally:
                    self._stop_learners()
        finally:
            for agent in self.agents.values():
                agent.act_with_snapshot(False)  # whoever acts with the trained agents next gets its last weights
            bar.close()
            log_file.close()
            self.env.close()
        summary = self.summary(wall())
        (out / "train_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        return summary

    def _choose_learners(self) -> str:
        """Where the policies' updates run: "sequential" (one after the other, in the loop),
        "process" (a learner process each) or "thread" (a thread each: on a GPU, or inside an
        executor's worker, which may not fork)."""
        run = self.run
        # a single policy (vanilla, swrl-sr, swrl-sk) gains from a learner of its own only beside the env steps
        if not run.parallel_learners or (len(self.names) == 1 and not run.act_while_learning):
            return "sequential"
        if run.learner_backend == "process" and self.device.type == "cpu" and not in_worker():
            return "process"
        return "thread"

    def _stop_learners(self) -> None:
        """An update in flight finishes before the save; learner processes hand their state over
        first (when they still can: after a death the run stops without saving)."""
        try:
            self.finish_round()  # so that the transitions stepped meanwhile are saved too
        except (LearnerDied, RuntimeError):
            pass  # reported already, by the loop's own wait
        learners, self._learners = self._learners, None
        if isinstance(learners, dict):
            for learner in learners.values():
                try:
                    learner.pull_state()
                except (LearnerDied, RuntimeError):
                    pass
                learner.close()
        elif learners is not None:
            learners.shutdown(wait=True)

    def _reset(self):
        self.policy.reset()
        return self.env.reset(seed=self.run.seed + self.episode)

    def _loop(self, log, log_file, bar, wall) -> None:
        """Env steps until `run.steps`: act, step, store, update every `update_every` steps, log
        each finished episode, checkpoint every `checkpoint_every` steps."""
        run = self.run
        obs, info = self._reset()
        start_pos, ret_sk, ret_sr, length, losses = float(info["joint_pos"]), 0.0, 0.0, 0, {}
        while self.step < run.steps:
            t = time.perf_counter()
            action = self.act(obs)
            t_act = time.perf_counter()
            next_obs, _, terminated, truncated, info = self.env.step({"force": action["force"], "redundant": action["redundant"]})
            t_sim = time.perf_counter()
            self.add(self.transition(obs, action, next_obs, info, terminated, truncated))
            t_stored = time.perf_counter()
            self.step += 1
            ret_sk += float(info["reward_sk"])
            ret_sr += float(info["reward_sr"])
            length += 1
            # env steps in every buffer: n-step buffers fill n - 1 steps late, one of held actions
            # (action_repeat k) holds a row per k steps
            stored = min(len(self.buffers[n]) * self.agents[n].config.action_repeat for n in self.names)
            if stored >= max(run.learning_starts, 1) and self.step % self.update_every == 0:
                if run.act_while_learning:  # the next update_every steps run during this round
                    losses = self.finish_round() or losses
                    for agent in self.agents.values():
                        agent.sync_snapshot()
                    self.submit_round()
                else:
                    losses = self.update_round()
                bad = sorted(k for k, v in losses.items() if not math.isfinite(v))
                if bad:
                    raise FloatingPointError(
                        f"non-finite {', '.join(bad)} at env step {self.step}: training stopped; the last "
                        f"good checkpoint in {self.out / 'checkpoint'} is kept (check the data for NaN/inf, "
                        "or lower --lr)"
                    )
            t_learn = time.perf_counter()
            self.timing["act_s"] += t_act - t
            self.timing["sim_s"] += t_sim - t_act
            self.timing["learn_s"] += t_learn - t_stored
            if terminated or truncated:
                self.episode += 1
                pos = float(info["joint_pos"])
                row = dict(
                    episode=self.episode, env_step=self.step, return_sk=ret_sk, return_sr=ret_sr,
                    length=length, final_joint_pos=pos, articulated=pos - start_pos,
                    termination=info["termination"], time_s=round(wall(), 3),
                )
                row.update({k: losses.get(k, "") for k in LOG_FIELDS if k.startswith("loss_")})
                log.writerow(row)
                log_file.flush()
                bar.set_postfix(R_sk=f"{ret_sk:.0f}", R_sr=f"{ret_sr:.0f}", moved=f"{pos - start_pos:.2f}")
                obs, info = self._reset()
                start_pos, ret_sk, ret_sr, length = float(info["joint_pos"]), 0.0, 0.0, 0
            else:
                obs = next_obs
            if self.step % run.checkpoint_every == 0:
                with signals_deferred():
                    losses = self.finish_round() or losses  # a checkpoint holds no round in flight
                    self.save(wall())
            bar.update(1)

    def summary(self, wall_s: float) -> dict:
        t = self.timing
        busy = t["sim_s"] + t["learn_s"] + t["act_s"]
        return {
            "trainer": self.trainer,
            "env": self.run.env,
            "env_steps": self.step,
            "episodes": self.episode,
            "updates": dict(self.updates),
            "wall_s": wall_s,
            "env_steps_per_s": self.step / wall_s if wall_s > 0 else float("nan"),
            "sim_s": t["sim_s"],
            "learn_s": t["learn_s"],
            "act_s": t["act_s"],
            "sim_fraction": t["sim_s"] / busy if busy > 0 else float("nan"),
            "device": str(self.device),
            "learners": self.learners_used,
        }


# --- CLI -----------------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_dataclass_args(parser, SwRLConfig)
    group = parser.add_argument_group("TQC overrides (default: the preset's values)")
    for field in ("features", "lstm_hidden", "actor_hidden", "critic_hidden", "n_critics", "n_quantiles",
                  "drop_per_critic", "batch_size", "utd", "lr", "gamma", "n_step", "tau", "layer_norm", "obs_norm",
                  "obs_norm_min_std", "discrete_entropy_scale"):
        typ = {f.name: f for f in dataclasses.fields(TQCConfig)}[field]
        flag = "--" + field.replace("_", "-")
        if field in ("actor_hidden", "critic_hidden"):
            group.add_argument(flag, type=int, nargs="+", default=None)
        elif field in ("layer_norm", "obs_norm"):
            group.add_argument(flag, action=argparse.BooleanOptionalAction, default=None)
        else:
            group.add_argument(flag, type=type(typ.default), default=None)


def config_from_args(args: argparse.Namespace) -> tuple[SwRLConfig, TQCConfig]:
    run = dataclass_from_args(SwRLConfig, args)
    agent_fields = {f.name for f in dataclasses.fields(TQCConfig)}
    overrides = {
        k: tuple(v) if isinstance(v, list) else v
        for k, v in vars(args).items()
        if k in agent_fields and v is not None
    }
    return run, agent_config_for(run.preset, **overrides)


def main(args: argparse.Namespace) -> int:
    run, agent_config = config_from_args(args)
    summary = SwRLTrainer(args.trainer, run, agent_config).train()
    print(json.dumps(summary))
    return 0
