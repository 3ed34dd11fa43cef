"""LeRobot dataset <-> Minari dataset (Minari 0.5, its HDF5 format), so Minari users load the
demonstrations with `minari.load_dataset` and get the env back with `recover_environment()`.

One Minari episode per LeRobot episode, in Minari's terms for the flat-action env
(`swrl_rlpd/<Object>Flat-v0`, envs/flat_action.py), which is what `recover_environment()` makes:
    observations  (T + 1, 10, 27)  the env's observation windows: frames 0..T-1 of
                                   `observation.state`, then the last `next.observation.state`,
                                   each stacked as the env stacks them (envs/observation.py)
    actions       (T, 1 + n_R)     the flat `action` column (Box(-1, 1))
    rewards, terminations, truncations   next.reward, next.terminated, next.truncated (T,)
    infos         (T,) each        the step's info under the env's own names: reward_sk, reward_sr,
                                   success, joint_pos, joint_vel, and case/<key> for case.params.
                                   One per step, not Minari's DataCollector's T + 1: a dataset holds
                                   no reset info.
Per episode (Minari episode metadata): `task`, `episode_index`. Dataset metadata: the usual Minari
fields plus `swrl_rlpd` = {features, fps, collection (meta/swrl_rlpd.json)}, which is what
`import_minari` needs to write the LeRobot dataset back: the split action columns follow from the
flat one, next.done from terminated | truncated.

Only Minari's step-by-step DataCollector needs jax; whole-episode `EpisodeBuffer`s passed to
`create_dataset_from_buffers` do not, so the `minari` extra is minari[hdf5] alone. Without it this
module does not import (ModuleNotFoundError "minari"); the CLI says which extra to install.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import gymnasium as gym
import minari
import numpy as np
from minari.data_collector import EpisodeBuffer
from minari.dataset.minari_dataset import parse_dataset_id
from minari.storage import get_dataset_path

from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.envs.flat_action import continuous_to_force_index
from swrl_rlpd.envs.observation import window_from_frames
from swrl_rlpd.envs.registration import ENV_IDS, FLAT_ENV_IDS

# LeRobot feature -> the env's info key it came from (collect/collector.py)
INFOS = {
    schema.REWARD_SK: "reward_sk",
    schema.REWARD_SR: "reward_sr",
    schema.SUCCESS: "success",
    schema.OBJECT_JOINT_POS: "joint_pos",
    schema.OBJECT_JOINT_VEL: "joint_vel",
}
CASE_INFO = "case"
METADATA_KEY = "swrl_rlpd"
FLAT_ENV_ID_OF = {object_name: env_id for env_id, object_name in FLAT_ENV_IDS.items()}
EXPORTED = (schema.OBS_STATE, schema.NEXT_OBS_STATE, schema.ACTION, schema.REWARD, schema.TERMINATED,
            schema.TRUNCATED, schema.CASE_PARAMS, *INFOS)


def _observations(episode: dict[str, np.ndarray]) -> np.ndarray:
    frames = np.concatenate([episode[schema.OBS_STATE], episode[schema.NEXT_OBS_STATE][-1:]])
    return np.stack([window_from_frames(frames, t) for t in range(len(frames))])


def _buffer(episode: dict[str, np.ndarray], case_keys: list[str]):
    if not np.array_equal(episode[schema.NEXT_OBS_STATE][:-1], episode[schema.OBS_STATE][1:]):
        # the windows carry each frame once; a dataset whose next frames differ would lose them
        raise ValueError(
            f"episode {int(episode['episode_index'][0])}: next.observation.state is not the next "
            "observation.state; run `swrl-rlpd dataset validate`"
        )
    infos = {key: episode[name][:, 0] for name, key in INFOS.items()}
    infos[CASE_INFO] = {key: episode[schema.CASE_PARAMS][:, i] for i, key in enumerate(case_keys)}
    return EpisodeBuffer(
        observations=_observations(episode),
        actions=episode[schema.ACTION],
        rewards=episode[schema.REWARD][:, 0],
        terminations=episode[schema.TERMINATED][:, 0],
        truncations=episode[schema.TRUNCATED][:, 0],
        infos=infos,
    )


def export_minari(
    root: str | Path,
    dataset_id: str,
    episodes: int | None = None,
    author: str | None = None,
    author_email: str | None = None,
    code_permalink: str | None = None,
) -> int:
    """Write the dataset at `root` (its first `episodes`, or all) as the local Minari dataset
    `dataset_id` (under MINARI_DATASETS_PATH, else ~/.minari/datasets); returns the episodes written."""
    if episodes is not None and episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    parse_dataset_id(dataset_id)  # before Minari makes the dataset's folder for a malformed id
    info = lerobot_io.read_info(root)
    features = lerobot_io.user_features(info["features"])
    missing = sorted(set(EXPORTED) - set(features))
    if missing:
        raise ValueError(f"{root}: not a swrl_rlpd dataset, features {missing} are missing")
    collection = lerobot_io.read_collection_meta(root)
    if collection.get("env_id") not in ENV_IDS:
        raise ValueError(f"{root}: meta/swrl_rlpd.json names no swrl_rlpd env id (got {collection.get('env_id')!r})")
    tasks = lerobot_io.read_tasks(root)
    case_keys = list(features[schema.CASE_PARAMS]["names"])
    selected = []
    for episode in lerobot_io.iter_episodes(root):
        if episodes is not None and len(selected) == episodes:
            break
        selected.append(episode)
    env_id = FLAT_ENV_ID_OF[ENV_IDS[collection["env_id"]]]
    env = gym.make(env_id, **collection.get("env_kwargs", {}))  # its spec (with the kwargs) is what Minari records
    target = get_dataset_path(dataset_id)
    existed = target.exists()  # Minari refuses an existing id; that dataset is not ours to remove
    try:
        dataset = minari.create_dataset_from_buffers(
            dataset_id,
            buffer=[_buffer(episode, case_keys) for episode in selected],
            env=env,
            eval_env=env.spec,
            algorithm_name=collection.get("controller", "unknown"),
            author=author,
            author_email=author_email,
            code_permalink=code_permalink,
            description=(
                f"{tasks[0]}: {len(selected)} episodes, exported by `swrl-rlpd dataset export-minari` from the "
                f"LeRobot dataset {lerobot_io.portable_path(root)} (flat action: [force bin centre, S_R...])"
            ),
            requirements=[f"swrl-rlpd=={collection['env_version']}"] if "env_version" in collection else None,
            data_format="hdf5",
        )
        dataset.storage.update_episode_metadata(
            {"task": tasks[int(episode["task_index"][0])], "episode_index": int(episode["episode_index"][0])}
            for episode in selected
        )
        dataset.storage.update_metadata(
            {METADATA_KEY: {"features": features, "fps": int(info["fps"]), "collection": collection}}
        )
    except BaseException:
        if not existed:  # an error or an interrupt part-way leaves no half-written dataset behind
            shutil.rmtree(target, ignore_errors=True)
        raise
    finally:
        env.close()
    return len(selected)


def import_minari(dataset_id: str, root: str | Path) -> int:
    """Write the local Minari dataset `dataset_id` (from `export_minari`) as a new dataset at `root`."""
    try:
        dataset = minari.load_dataset(dataset_id)
    except FileNotFoundError as e:
        raise FileNotFoundError(
            f"no local Minari dataset {dataset_id!r} (under MINARI_DATASETS_PATH, else ~/.minari/datasets); "
            f"import-minari reads local datasets only: `minari download {dataset_id}` fetches a remote one"
        ) from e
    meta = dataset.storage.metadata.get(METADATA_KEY)
    if meta is None:
        raise ValueError(
            f"Minari dataset {dataset_id!r} has no {METADATA_KEY!r} metadata; import-minari reads datasets "
            "written by `swrl-rlpd dataset export-minari`"
        )
    if int(meta["fps"]) != lerobot_io.FPS:
        raise ValueError(f"Minari dataset {dataset_id!r}: fps {meta['fps']}, swrl_rlpd datasets use {lerobot_io.FPS}")
    features = meta["features"]
    for ft in features.values():
        ft["shape"] = tuple(ft["shape"])
    case_keys = list(features[schema.CASE_PARAMS]["names"])
    n_force = schema.n_force(meta["collection"])
    episode_meta = list(dataset.storage.get_episode_metadata(dataset.episode_indices))
    out = lerobot_io.create_dataset(root, features)
    try:
        for ep, ep_meta in zip(dataset.iterate_episodes(), episode_meta):
            actions = np.asarray(ep.actions, dtype=np.float32)
            observations = np.asarray(ep.observations)
            episode = {name: ep.infos[key] for name, key in INFOS.items()}
            episode[schema.CASE_PARAMS] = np.stack([ep.infos[CASE_INFO][key] for key in case_keys], axis=1)
            episode[schema.OBS_STATE] = observations[:-1, -1]
            episode[schema.NEXT_OBS_STATE] = observations[1:, -1]
            episode[schema.ACTION] = actions
            episode[schema.ACTION_FORCE] = np.array([[continuous_to_force_index(u, n_force)] for u in actions[:, 0]])
            episode[schema.ACTION_REDUNDANT] = actions[:, 1:]
            episode[schema.REWARD] = ep.rewards
            episode[schema.TERMINATED] = ep.terminations
            episode[schema.TRUNCATED] = ep.truncations
            episode[schema.DONE] = np.logical_or(ep.terminations, ep.truncations)
            lerobot_io.write_episode(out, episode, str(ep_meta["task"]))
    finally:
        out.finalize()
    lerobot_io.write_collection_meta(root, meta["collection"])
    return len(episode_meta)
