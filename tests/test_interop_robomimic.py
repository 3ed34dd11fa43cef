"""The HDF5 export has robomimic's documented dataset layout (issue 14), checked with h5py:
robomimic 0.3.0 itself does not install here (its egl_probe dependency fails to build under CMake 4).

robomimic's layout: `data` with attrs `total` (frames) and `env_args` (JSON with `env_name`,
`env_kwargs` and an integer `type`, 2 = EnvType.GYM_TYPE for a gym id); one `data/demo_<i>` per
episode with attr `num_samples` and `actions` (N, A), `rewards` (N,), `dones` (N,), `obs/<key>` and
`next_obs/<key>` (N, ...); `mask/<filter key>` arrays of demo names as bytes, `train` and `valid`
being the ones SequenceDataset's `filter_by_attribute` is used with."""

import json

import gymnasium as gym
import h5py
import numpy as np

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.datasets.hdf5 import export_hdf5, import_hdf5
from swrl_rlpd.datasets.shipped import shipped_dataset
from swrl_rlpd.envs.flat_action import force_index_to_continuous


def test_export_has_robomimic_layout_and_round_trips(tmp_path):
    root = shipped_dataset("lever")
    out = tmp_path / "lever.h5"
    n_demos = int(lerobot_io.read_info(root)["total_episodes"])
    assert n_demos >= 10 and export_hdf5(root, out) == n_demos
    frames = lerobot_io.read_frames(root)
    with h5py.File(out, "r") as f:
        data = f["data"]
        env_args = json.loads(data.attrs["env_args"])
        assert type(env_args["type"]) is int and env_args["type"] == 2
        assert env_args["env_name"] == "swrl_rlpd/LeverValve-v0" and env_args["env_kwargs"] == {}
        gym.make(env_args["env_name"], **env_args["env_kwargs"]).close()  # what robomimic's EnvGym does
        demos = sorted(data.keys(), key=lambda k: int(k.split("_")[1]))
        assert demos == [f"demo_{i}" for i in range(n_demos)]
        assert int(data.attrs["total"]) == sum(int(data[d].attrs["num_samples"]) for d in demos) == len(frames["index"])
        for name in demos:
            demo = data[name]
            n = int(demo.attrs["num_samples"])
            assert demo["actions"].shape == (n, frames[schema.ACTION].shape[1]) and demo["actions"].dtype == np.float32
            assert demo["rewards"].shape == (n,) and demo["dones"].shape == (n,) and demo["dones"][-1]
            assert demo["obs/state"].shape == demo["next_obs/state"].shape == (n, 27)
            assert np.array_equal(demo["obs/state"][1:], demo["next_obs/state"][:-1])
            actions = demo["actions"][()]
            assert np.all(np.abs(actions) <= 1.0)
            assert np.isin(actions[:, 0], force_index_to_continuous(np.arange(4), 4)).all()
        train, valid = (list(f[f"mask/{key}"][()]) for key in ("train", "valid"))
        assert all(isinstance(d, bytes) for d in train + valid)
        n_valid = round(0.1 * n_demos)  # the last tenth of the demos
        assert valid == [f"demo_{i}".encode() for i in range(n_demos - n_valid, n_demos)]
        assert sorted(train + valid) == sorted(d.encode() for d in demos)
    import_hdf5(out, tmp_path / "back")
    back = lerobot_io.read_frames(tmp_path / "back")
    for key in (schema.ACTION, schema.ACTION_FORCE, schema.ACTION_REDUNDANT, schema.OBS_STATE, schema.REWARD_SK):
        assert np.array_equal(back[key], frames[key]), key
