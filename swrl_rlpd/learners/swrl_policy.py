"""Acting with SwRL's subspace policies, and loading them from a checkpoint for evaluation.

- the policies each trainer learns (`POLICIES`) and their TensorDict keys (`KEYS`): `sk` (the
  discrete force index, R_SK), `sr` (the S_R accelerations, R_SR), `vanilla` (the vanilla baseline's
  one continuous action [force, redundant], R_SK + R_SR);
- the vanilla baseline's force mapping (defined in `envs/flat_action.py`): the force coordinate u in [-1, 1] maps to the K indices by
  equal bins, index = min(floor((u + 1) / 2 * K), K - 1); a force index enters its buffer as the
  bin centre -1 + (2 i + 1) / K;
- `build_agents` (one TQC agent per policy), `SwRLPolicy` (acting; a missing S_K policy is the
  Manual force rule, a missing S_R policy zero accelerations) and `load_policy` (a checkpoint as an
  evaluation policy).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Optional

import gymnasium as gym
import numpy as np
import torch

from swrl_rlpd.datasets import schema
from swrl_rlpd.envs.flat_action import (  # noqa: F401  (swrl.py imports them from here)
    continuous_to_force_index,
    force_index_to_continuous,
)
from swrl_rlpd.learners.checkpoint import CONFIG, load_checkpoint
from swrl_rlpd.learners.tqc import TQCAgent, TQCConfig
from swrl_rlpd.policies.manual import ManualPolicy

# trainer -> the policies it trains
POLICIES = {"swrl": ("sk", "sr"), "vanilla": ("vanilla",), "swrl-sr": ("sr",), "swrl-sk": ("sk",)}


# --- policies: keys, spaces, agents ------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class PolicyKeys:
    action: str
    reward: str


KEYS = {
    "sk": PolicyKeys(schema.TD_ACTION_FORCE, schema.TD_REWARD_SK),
    "sr": PolicyKeys(schema.TD_ACTION_REDUNDANT, schema.TD_REWARD_SR),
    "vanilla": PolicyKeys(schema.TD_ACTION, schema.TD_REWARD),
}


def policy_space(name: str, action_space: gym.spaces.Dict) -> gym.spaces.Space:
    if name == "sk":
        return action_space["force"]
    if name == "sr":
        return action_space["redundant"]
    n_r = action_space["redundant"].shape[0]
    return gym.spaces.Box(-1.0, 1.0, (1 + n_r,), dtype=np.float32)


def buffer_keys(name: str) -> list:
    k = KEYS[name]
    return [schema.TD_OBS, k.action, ("next", schema.TD_OBS), ("next", k.reward), ("next", schema.TD_TERMINATED)]


def build_agents(
    names: tuple[str, ...],
    env: gym.Env,
    agent_config: TQCConfig,
    device: torch.device,
    overrides: Optional[dict[str, dict]] = None,
) -> dict[str, TQCAgent]:
    """One TQC agent per policy: the shared config, its keys, and its `overrides` entry."""
    overrides = overrides or {}
    return {
        n: TQCAgent(
            env.observation_space,
            policy_space(n, env.action_space),
            dataclasses.replace(
                agent_config, action_key=KEYS[n].action, reward_key=KEYS[n].reward, **overrides.get(n, {})
            ),
            device,
        )
        for n in names
    }


class SwRLPolicy:
    """Acting with trained subspace policies: `act(obs) -> {"force", "redundant"}`. A missing S_K
    policy is replaced by the Manual force rule, a missing S_R policy by zero accelerations."""

    def __init__(self, agents: dict[str, TQCAgent], env: gym.Env, deterministic: bool = True):
        self.agents, self.deterministic = agents, deterministic
        self.n_force = int(env.action_space["force"].n)
        self.n_redundant = int(env.action_space["redundant"].shape[0])
        self.manual = ManualPolicy(env) if "sk" not in agents and "vanilla" not in agents else None
        self.max_steps = int(env.unwrapped.max_steps)

    def reset(self) -> None:
        """A new episode: the policies see the whole 10-frame window every step, so only coloured
        acting noise (`TQCConfig.noise_beta`) starts over."""
        for agent in self.agents.values():
            agent.start_episode(self.max_steps)

    def act(self, obs: np.ndarray) -> dict:
        if "vanilla" in self.agents:
            u = self.agents["vanilla"].act(obs, self.deterministic)
            return {"force": continuous_to_force_index(u[0], self.n_force), "redundant": u[1:].astype(np.float32)}
        if "sk" in self.agents:
            force = self.agents["sk"].act(obs, self.deterministic)
        else:
            force = self.manual.force_index(np.asarray(obs)[-1])
        if "sr" in self.agents:
            redundant = self.agents["sr"].act(obs, self.deterministic).astype(np.float32)
        else:
            redundant = np.zeros(self.n_redundant, dtype=np.float32)
        return {"force": int(force), "redundant": redundant}


def _checkpoint_config(checkpoint: str | Path, method: str) -> tuple[Path, dict]:
    """The `checkpoint/` folder (given it or its run folder) and its config."""
    directory = Path(checkpoint)
    if not (directory / "model.safetensors").exists() and (directory / "checkpoint").is_dir():
        directory = directory / "checkpoint"
    if not (directory / CONFIG).is_file():
        raise FileNotFoundError(f"no SwRL checkpoint in {checkpoint} (train one with `swrl-rlpd train {method}`)")
    return directory, json.loads((directory / CONFIG).read_text())


def trained_env_settings(checkpoint: str | Path, method: str) -> dict:
    """The `EnvConfig` fields the checkpoint's policies were trained with (presets.env_settings_for),
    e.g. a tighter S_R clamp; empty for checkpoints made before they were recorded (the defaults)."""
    return dict(_checkpoint_config(checkpoint, method)[1].get("env", {}))


def load_policy(method: str, checkpoint: str | Path, env: gym.Env, deterministic: bool = True) -> SwRLPolicy:
    """An evaluation policy for `method` from a `checkpoint/` folder or its run folder (the actions'
    mode, or samples with `deterministic=False`).
    `swrl-sr` / `swrl-sk` may also come from a full SwRL checkpoint (its S_R / S_K policy alone)."""
    need = POLICIES
    if method not in need:
        raise ValueError(f"load_policy handles {', '.join(need)}, not {method!r}")
    directory, config = _checkpoint_config(checkpoint, method)
    env_object = str(env.unwrapped.object_name)
    if config.get("object") not in (None, env_object):
        raise ValueError(
            f"checkpoint {directory} was trained on the {config['object']}, not the {env_object}: "
            "evaluate it with the env it was trained on"
        )
    have = tuple(config["policies"])
    missing = [n for n in need[method] if n not in have]
    if missing:
        raise ValueError(
            f"checkpoint {directory} was trained by `train {config['trainer']}` (policies {list(have)}); "
            f"method {method!r} needs {list(need[method])}"
        )
    agent_config = TQCConfig(**{
        k: tuple(v) if isinstance(v, list) else v for k, v in config["agent"].items()
    })
    agents = build_agents(have, env, agent_config, torch.device("cpu"), config.get("policy_overrides"))
    expected = {f"{n}.{k}": v for n, a in agents.items() for k, v in a.state_dict().items()}
    weights, _ = load_checkpoint(directory, config, expected)
    for n, a in agents.items():
        a.load_state_dict({k[len(n) + 1:]: v for k, v in weights.items() if k.startswith(n + ".")})
    return SwRLPolicy({n: agents[n] for n in need[method]}, env, deterministic=deterministic)
