"""LeRobot dataset <-> HDF5 in robomimic's dataset layout (robomimic 0.3), losslessly.

    data                      attrs: total, env_args (JSON: env_name = the env id, env_kwargs,
                                     type = 2, robomimic's EnvType.GYM_TYPE: a Gymnasium id),
                                     fps, robot_type, features (JSON, the LeRobot features),
                                     tasks (JSON), collection (JSON, meta/swrl_rlpd.json)
    data/demo_<i>             attrs: num_samples, task, episode_index
        obs/state             observation.state        (T, 27)
        obs/object_joint_pos  object.joint_pos         (T,)
        obs/object_joint_vel  object.joint_vel         (T,)
        obs/case_params       case.params              (T, K)  (names in the features attribute)
        next_obs/state        next.observation.state   (T, 27)
        actions               the flat `action`: [force bin centre in [-1, 1], S_R...] float32 (T, 1 + n_R)
        rewards, dones        next.reward, next.done   (T,)
        reward_sk, reward_sr, terminated, truncated, success      the other next.* columns (T,)
    mask/train, mask/valid    demo names (bytes), robomimic's filter keys: the last
                              VALID_FRACTION of the demos (at least one, when there are two or
                              more) are `valid`, the rest `train`

`actions` holds the force as its bin centre (envs/flat_action.py), so a tanh policy can produce it
and the centre maps back to the same index; import recovers action.force from it exactly.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.envs.flat_action import continuous_to_force_index

# feature -> path inside data/demo_<i> (`actions` is the flat action; the split ones follow from it)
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
GYM_TYPE = 2  # robomimic's EnvType.GYM_TYPE: create_env_from_metadata builds the env with gym.make
VALID_FRACTION = 0.1  # robomimic's own default split (split_train_val_from_hdf5)


def _train_valid_split(n_demos: int) -> tuple[list[str], list[str]]:
    names = [f"demo_{i}" for i in range(n_demos)]
    n_valid = max(1, round(VALID_FRACTION * n_demos)) if n_demos > 1 else 0
    return names[: n_demos - n_valid], names[n_demos - n_valid :]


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
    missing = sorted((set(PATHS) | {schema.ACTION}) - set(features))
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
            demo.create_dataset(ACTIONS, data=episode[schema.ACTION])
            n_demos += 1
        data.attrs["total"] = int(info["total_frames"])
        data.attrs["env_args"] = json.dumps(
            {
                "env_name": collection.get("env_id", ""),
                "env_kwargs": collection.get("env_kwargs", {}),
                "type": GYM_TYPE,
            }
        )
        data.attrs["fps"] = int(info["fps"])
        data.attrs["robot_type"] = str(info.get("robot_type") or "")
        data.attrs["features"] = json.dumps(features)
        data.attrs["tasks"] = json.dumps(tasks)
        data.attrs["collection"] = json.dumps(collection)
        for key, names in zip(("train", "valid"), _train_valid_split(n_demos)):
            f.create_dataset(f"mask/{key}", data=np.array(names, dtype="S"))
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
        n_force = schema.n_force(json.loads(data.attrs["collection"]))
        dataset = lerobot_io.create_dataset(root, features)
        try:
            for name in _demo_names(data):
                demo = data[name]
                episode = {feat: demo[path][()] for feat, path in PATHS.items()}
                actions = demo[ACTIONS][()]
                episode[schema.ACTION] = actions
                episode[schema.ACTION_FORCE] = np.array([[continuous_to_force_index(u, n_force)] for u in actions[:, 0]])
                episode[schema.ACTION_REDUNDANT] = actions[:, 1:]
                lerobot_io.write_episode(dataset, episode, str(demo.attrs["task"]))
        finally:
            dataset.finalize()
        lerobot_io.write_collection_meta(root, json.loads(data.attrs["collection"]))
        return len(_demo_names(data))
