"""LeRobot dataset <-> HDF5 in the robomimic layout, losslessly.

    data                      attrs: total, env_args (JSON: env_name, env_kwargs, type), fps,
                                     robot_type, features (JSON, the LeRobot features), tasks (JSON),
                                     collection (JSON, meta/swrl_rlpd.json incl. case keys)
    data/demo_<i>             attrs: num_samples, task, episode_index
        obs/state             observation.state        (T, 27)
        obs/object_joint_pos  object.joint_pos         (T,)
        obs/object_joint_vel  object.joint_vel         (T,)
        obs/case_params       case.params              (T, K)  (names in the features attribute)
        next_obs/state        next.observation.state   (T, 27)
        actions               [action.force, action.redundant...] as float32 (T, 1 + n_R)
        rewards, dones        next.reward, next.done   (T,)
        reward_sk, reward_sr, terminated, truncated, success      the other next.* columns (T,)

The force index is stored as float32 in `actions` (robomimic wants one action array); indices are
small integers, so they come back exactly. Everything else keeps its dtype.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from swrl_rlpd.datasets import lerobot_io, schema

# feature -> path inside data/demo_<i> (the two action features share `actions`)
PATHS = {
    schema.OBS_STATE: "obs/state",
    schema.OBJECT_JOINT_POS: "obs/object_joint_pos",
    schema.OBJECT_JOINT_VEL: "obs/object_joint_vel",
    schema.CASE_PARAMS: "obs/case_params",
    schema.NEXT_OBS_STATE: "next_obs/state",
    schema.REWARD: "rewards",
    schema.DONE: "dones",
    schema.REWARD_SK: "reward_sk",
    schema.REWARD_SR: "reward_sr",
    schema.TERMINATED: "terminated",
    schema.TRUNCATED: "truncated",
    schema.SUCCESS: "success",
}
ACTIONS = "actions"


def _squeeze(values: np.ndarray, shape) -> np.ndarray:
    # robomimic stores per-step scalars (rewards, dones) as (T,)
    return values[:, 0] if tuple(shape) == (1,) else values


def export_hdf5(root: str | Path, out: str | Path) -> int:
    """Write the dataset at `root` to `out` (.h5); returns the number of demos written."""
    import h5py

    root, out = Path(root), Path(out)
    if out.exists():
        raise FileExistsError(f"{out} already exists: export-hdf5 does not overwrite; remove it or choose another file")
    info = lerobot_io.read_info(root)
    features = lerobot_io.user_features(info["features"])
    missing = sorted((set(PATHS) | {schema.ACTION_FORCE, schema.ACTION_REDUNDANT}) - set(features))
    if missing:
        raise ValueError(f"{root}: not a swrl_rlpd dataset, features {missing} are missing")
    tasks = lerobot_io.read_tasks(root)
    collection = lerobot_io.read_collection_meta(root)
    out.parent.mkdir(parents=True, exist_ok=True)
    n_demos = 0
    with h5py.File(out, "w") as f:
        data = f.create_group("data")
        for i, episode in enumerate(lerobot_io.iter_episodes(root)):
            demo = data.create_group(f"demo_{i}")
            demo.attrs["num_samples"] = len(episode["index"])
            demo.attrs["task"] = tasks[int(episode["task_index"][0])]
            demo.attrs["episode_index"] = int(episode["episode_index"][0])
            for name, path in PATHS.items():
                demo.create_dataset(path, data=_squeeze(episode[name], features[name]["shape"]))
            actions = np.concatenate(
                [episode[schema.ACTION_FORCE].astype(np.float32), episode[schema.ACTION_REDUNDANT]], axis=1
            )
            demo.create_dataset(ACTIONS, data=actions)
            n_demos += 1
        data.attrs["total"] = int(info["total_frames"])
        data.attrs["env_args"] = json.dumps(
            {
                "env_name": collection.get("env_id", ""),
                "env_kwargs": collection.get("env_kwargs", {}),
                "type": "gymnasium",
            }
        )
        data.attrs["fps"] = int(info["fps"])
        data.attrs["robot_type"] = str(info.get("robot_type") or "")
        data.attrs["features"] = json.dumps(features)
        data.attrs["tasks"] = json.dumps(tasks)
        data.attrs["collection"] = json.dumps(collection)
    return n_demos


def _demo_names(data) -> list[str]:
    names = [k for k in data.keys() if k.startswith("demo_")]
    return sorted(names, key=lambda k: int(k.split("_", 1)[1]))


def import_hdf5(h5_path: str | Path, root: str | Path) -> int:
    """Write the robomimic-layout file `h5_path` (from `export_hdf5`) as a new dataset at `root`."""
    import h5py

    h5_path = Path(h5_path)
    if not h5_path.is_file():
        raise FileNotFoundError(f"{h5_path} does not exist")
    if not h5py.is_hdf5(h5_path):
        raise ValueError(f"{h5_path} is not an HDF5 file; import-hdf5 reads files written by `swrl-rlpd dataset export-hdf5`")
    with h5py.File(h5_path, "r") as f:
        if "data" not in f or "features" not in f["data"].attrs:
            raise ValueError(
                f"{h5_path}: no data group with a 'features' attribute; import-hdf5 reads files "
                "written by `swrl-rlpd dataset export-hdf5`"
            )
        data = f["data"]
        if int(data.attrs["fps"]) != lerobot_io.FPS:
            raise ValueError(f"{h5_path}: fps {data.attrs['fps']}, swrl_rlpd datasets use {lerobot_io.FPS}")
        features = json.loads(data.attrs["features"])
        for ft in features.values():
            ft["shape"] = tuple(ft["shape"])
        dataset = lerobot_io.create_dataset(root, features)
        try:
            for name in _demo_names(data):
                demo = data[name]
                episode = {feat: demo[path][()] for feat, path in PATHS.items()}
                actions = demo[ACTIONS][()]
                episode[schema.ACTION_FORCE] = np.rint(actions[:, :1]).astype(np.int64)
                episode[schema.ACTION_REDUNDANT] = actions[:, 1:]
                lerobot_io.write_episode(dataset, episode, str(demo.attrs["task"]))
        finally:
            dataset.finalize()
        lerobot_io.write_collection_meta(root, json.loads(data.attrs["collection"]))
        return len(_demo_names(data))
