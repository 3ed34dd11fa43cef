"""The Manual demonstrations as the SwRL trainers' offline rows: which datasets a run mixes in by
default, what share of each batch they fill, and loading them checked against the env they are
mixed into (its object, its joint damping, its S_R action meaning) with R_SR relabelled to the run's `sr_alive`, and,
for an env that observes the force, its force slots rebuilt from the recorded force choices."""

from __future__ import annotations

from typing import Optional

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDict

from swrl_rlpd.datasets import schema
from swrl_rlpd.datasets.lerobot_io import read_collection_meta
from swrl_rlpd.datasets.replay import EPISODE_INDEX, episode_windows, load_many
from swrl_rlpd.datasets.shipped import shipped_dataset
from swrl_rlpd.envs.articulated_env import EnvConfig, task_fields_of
from swrl_rlpd.envs.objects import get_object
from swrl_rlpd.envs.observation import FRAME_SIZE, force_slots
from swrl_rlpd.envs.rewards import relabel_alive


def default_offline_ratio(given: Optional[float], object_name: str, has_dataset: bool) -> float:
    if given is not None:
        return float(given)
    return 0.5 if has_dataset and get_object(object_name).offline_data_by_default else 0.0


def default_datasets(object_name: str, demonstrations: str, preset: str) -> tuple[str, ...]:
    """The valve tasks use shipped data when none is given: the Manual dataset, or the one the
    preset's `demonstrations` names."""
    if not get_object(object_name).offline_data_by_default:
        return ()
    shipped = shipped_dataset(object_name, demonstrations)
    if shipped is None and demonstrations != "manual":
        raise FileNotFoundError(
            f"preset {preset!r} mixes in datasets/{object_name}_{demonstrations}, which is missing: "
            "rebuild the shipped datasets with `bash datasets/regenerate.sh`, or name one with --dataset"
        )
    return (str(shipped),) if shipped else ()


def load_offline(datasets: tuple[str, ...], env: gym.Env, env_config: EnvConfig, env_id: str) -> TensorDict:
    """Every row of `datasets`, refused when they come from another object, another force rule or
    act in another S_R interface; R_SR relabelled as the run pays it, R the sum of both."""
    object_name = str(env.unwrapped.object_name)
    if not datasets:
        raise ValueError(
            "an offline ratio above 0 needs Manual data: pass --dataset datasets/<name> "
            "or set --offline-ratio-sk 0 --offline-ratio-sr 0"
        )
    for root in datasets:
        meta = read_collection_meta(root)
        recorded = meta.get("object_name")
        if recorded and recorded != object_name:
            raise ValueError(
                f"--dataset {root} holds {recorded} episodes, but --env {env_id} is the {object_name}: "
                f"offline data must come from the env it is mixed into (datasets/{object_name}_manual)"
            )
        rule, wanted = schema.recorded_force_rule(meta), schema.force_rule(env_config)
        if rule != wanted:
            differ = ", ".join(f"{k} {rule[k]} (the run: {wanted[k]})" for k in wanted if rule[k] != wanted[k])
            raise ValueError(
                f"--dataset {root} was recorded with another force rule: {differ}; its force choices "
                "would mean other forces here. Record demonstrations with this run's EnvConfig, or train with theirs"
            )
        differ = schema.task_fields_differ(schema.recorded_task_fields(meta), task_fields_of(env_config))
        if differ:
            raise ValueError(
                f"--dataset {root} was recorded in another task: {differ}; offline data must come from the env "
                "it is mixed into. Record demonstrations with this run's --object-damping / --velocity-band, "
                "or train without them"
            )
    data = load_many(datasets, base_observation_space(env.observation_space), env.action_space)
    if env_config.observe_force:
        data = with_force_slots(data, env_config)
    if env_config.sr_action == "target":
        moving = int((data[schema.TD_ACTION_REDUNDANT] != 0).any(-1).sum())
        if moving:
            raise ValueError(
                f"the S_R actions of {', '.join(map(str, datasets))} are accelerations ({moving} rows are not 0), "
                "but this run reads S_R actions as pose targets (sr_action 'target'): only demonstrations that "
                "hold the grasp pose (datasets/<object>_manual) mean the same in both; use those, or "
                "--sr-action acceleration"
            )
    nxt = data["next"]
    nxt[schema.TD_REWARD_SR] = relabel_alive(
        nxt[schema.TD_REWARD_SR], nxt[schema.TD_REWARD_SK], nxt[schema.TD_OBJECT_JOINT_VEL],
        env.unwrapped.velocity_band, env_config.sr_alive, env_config.terminal_reward,
    )
    nxt[schema.TD_REWARD] = nxt[schema.TD_REWARD_SK] + nxt[schema.TD_REWARD_SR]
    return data



def base_observation_space(space: gym.spaces.Box) -> gym.spaces.Box:
    """The env's window without its force slots: the layout the datasets store."""
    return gym.spaces.Box(space.low[..., :FRAME_SIZE], space.high[..., :FRAME_SIZE], dtype=space.dtype)


def with_force_slots(data: TensorDict, env_config: EnvConfig) -> TensorDict:
    """`data`'s windows with the force slots appended to every frame, as an env with
    `observe_force` and `env_config`'s force rule shows them along the recorded force choices (the
    rule was checked against the datasets' own in `load_offline`)."""
    episode = data[EPISODE_INDEX].numpy()
    start = np.ones(len(episode), dtype=bool)
    start[1:] = episode[1:] != episode[:-1]
    first = np.maximum.accumulate(np.where(start, np.arange(len(episode)), 0))
    before, after = force_slots(
        data[schema.TD_ACTION_FORCE].numpy(), start, env_config.force_deltas, env_config.force_scale,
        env_config.initial_force, env_config.max_force,
    )
    windows = episode_windows(before, np.arange(len(episode)) - first)
    next_windows = np.concatenate([windows[:, 1:], after[:, None]], axis=1)
    out = data.clone(recurse=False)
    out[schema.TD_OBS] = torch.cat([data[schema.TD_OBS], torch.as_tensor(windows)], dim=-1)
    nxt = data["next"].clone(recurse=False)
    nxt[schema.TD_OBS] = torch.cat([data["next", schema.TD_OBS], torch.as_tensor(next_windows)], dim=-1)
    out["next"] = nxt
    return out
