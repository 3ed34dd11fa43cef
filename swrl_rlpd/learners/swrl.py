"""SwRL training: one policy per task subspace, learning side by side from the same env steps.

Trainers (`swrl-rlpd train <name>`), all on the SwRL envs' Dict action (force index + S_R box);
their policies, keys and acting live in swrl_policy.py, their run config and CLI in
swrl_config.py, the presets in presets.py, the demonstrations' loading in offline_data.py, where
and when the updates run in update_rounds.py, what every off-policy loop shares in offpolicy.py:
- `swrl`: the S_K policy (discrete TQC over the delta-F index, reward R_SK) and the S_R policy
  (continuous TQC over the S_R accelerations, reward R_SR). Each has its own actor, critics,
  online buffer and offline buffer; they read the same observation and one env step feeds both;
  every `update_every` steps each gets `updates_per_round` updates, the two policies in parallel
  (`parallel_learners`, default): S_K's in a learner process and S_R's in the trainer's own
  process meanwhile (`learner_backend="process"`, the default on CPU, learner_process.py: no
  shared GIL) or a thread each (on a GPU, inside an executor's worker, or `--learner-backend
  thread`); either way the same weights as one after the other. With `act_while_learning` the
  env steps on through the next `update_every` steps while a round runs, acting with copies of
  the actors from before it (one round stale): other weights than the default loop's, the same
  with every backend.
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
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from tqdm import tqdm

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.config import save_config
from swrl_rlpd.datasets import schema
from swrl_rlpd.datasets.replay import EPISODE_INDEX, MixedReplay, online_buffer
from swrl_rlpd.envs.articulated_env import EnvConfig
from swrl_rlpd.interrupts import signals_deferred
from swrl_rlpd.learners.checkpoint import (
    CONFIG,
    load_checkpoint,
    refill_replay,
    replay_rows,
    save_checkpoint,
)
from swrl_rlpd.learners.learner_process import LearnerDied
from swrl_rlpd.learners.offline_data import default_datasets, default_offline_ratio, load_offline
from swrl_rlpd.learners.offpolicy import (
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
    dagger_rule_for,
    demonstrations_for,
    env_settings_for,
    policy_overrides,
)
from swrl_rlpd.learners.swrl_config import (  # add_arguments: the CLI entry, beside main
    LEARNER_BACKENDS,
    RESUMABLE,
    TRAINERS,
    SwRLConfig,
    add_arguments,  # noqa: F401
    config_from_args,
)
from swrl_rlpd.learners.swrl_policy import (
    POLICIES,
    SwRLPolicy,
    build_agents,
    buffer_keys,
    continuous_to_force_index,
    force_index_to_continuous,
)
from swrl_rlpd.learners.tqc import TQCConfig
from swrl_rlpd.learners.update_rounds import UpdateRounds, learner_kind
from swrl_rlpd.policies.manual import ManualPolicy

LOG_FIELDS = (
    "episode", "env_step", "return_sk", "return_sr", "length", "final_joint_pos", "articulated",
    "termination", "loss_critic_sk", "loss_actor_sk", "loss_critic_sr", "loss_actor_sr",
    "loss_critic_vanilla", "loss_actor_vanilla", "time_s",
)


# --- the trainer ---------------------------------------------------------------------------------
def _object_of(env: gym.Env) -> str:
    return str(env.unwrapped.object_name)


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
        self.rounds: UpdateRounds | None = None  # train() makes them, on the learners it chooses
        self._held: list[TensorDict] = []  # transitions stepped during a round: stored when it ends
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
        self.datasets = tuple(run.dataset) or default_datasets(self.object_name, demonstrations_for(run), run.preset)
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

    def _offline_data(self) -> TensorDict:
        """The demonstrations with the keys this trainer's policies read: the Manual rule's choice
        for the DAgger-labelled ones, the concatenated action for vanilla."""
        data = load_offline(self.datasets, self.env, self.env_config, self.run.env)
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
        if self.rounds is not None and self.rounds.in_flight:  # learners may be reading the storage: it stays as drawn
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
        """Start an update round (`update_round` without the wait): every batch's indices drawn
        here, in the order the sequential loop draws them."""
        batches: dict[str, list] = {n: [] for n in self.names}
        for _ in range(self.updates_per_round):
            for n in self.names:
                c = self.agents[n].config
                if c.obs_norm and self.updates[n] == 0 and not batches[n]:
                    self._fit_obs_norm(n)
                batches[n].append(self.replays[n].draw(c.batch_size, chunks=c.utd))
        self.rounds.submit(batches)

    def finish_round(self) -> dict[str, float]:
        """Wait for the round in flight (a learner's death or exception surfaces here and drops the
        transitions stepped meanwhile: the run stops), then store those; {} when none is in flight."""
        if self.rounds is None or not self.rounds.in_flight:
            return {}
        try:
            results = self.rounds.wait()
        except Exception:
            self._held = []
            raise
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
        if self.rounds is not None:
            self.rounds.pull_state()  # the optimizer and generator states of learner processes live there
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
        kind = learner_kind(run.parallel_learners, len(self.names), run.act_while_learning,
                            run.learner_backend, self.device)
        self.rounds = UpdateRounds(kind, self.agents, self.replays, run.torch_threads)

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

    def _stop_learners(self) -> None:
        """An update in flight finishes before the save (so the transitions stepped meanwhile are
        saved too); learner processes hand their state over when they still can."""
        try:
            self.finish_round()
        except (LearnerDied, RuntimeError):
            pass  # reported already, by the loop's own wait
        self.rounds.close()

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
            "learners": self.rounds.kind,
        }


# --- CLI -----------------------------------------------------------------------------------------
def main(args: argparse.Namespace) -> int:
    run, agent_config = config_from_args(args)
    summary = SwRLTrainer(args.trainer, run, agent_config).train()
    print(json.dumps(summary))
    return 0
