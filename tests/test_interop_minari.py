"""Minari (the `minari` extra, which make install installs) loads `dataset export-minari`'s output
with its own API, recovers the flat-action env from it, and `dataset import-minari` gives the
LeRobot dataset back column for column (issue 14). Every Minari dataset lives under tmp_path
(MINARI_DATASETS_PATH); nothing reaches the network."""

from __future__ import annotations

import sys

import gymnasium as gym
import numpy as np
import pytest

minari = pytest.importorskip("minari")

import swrl_rlpd  # noqa: E402,F401  (registers the envs)
from swrl_rlpd.cli import main  # noqa: E402
from swrl_rlpd.datasets import lerobot_io, schema  # noqa: E402
from swrl_rlpd.datasets.minari_io import export_minari, import_minari  # noqa: E402
from swrl_rlpd.datasets.shipped import shipped_dataset  # noqa: E402
from swrl_rlpd.datasets.validate import validate_dataset  # noqa: E402
from swrl_rlpd.envs.observation import FRAME_HIGH, FRAME_LOW, HISTORY  # noqa: E402

ID = "swrl_rlpd/handwheel-manual-v0"
FLAT_ENV = "swrl_rlpd/HandwheelValveFlat-v0"
N_EPISODES = 2


@pytest.fixture
def minari_root(tmp_path, monkeypatch):
    root = tmp_path / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    return root


def _first_episodes(root, n):
    frames = lerobot_io.read_frames(root)
    keep = frames["episode_index"] < n
    return {name: values[keep] for name, values in frames.items()}


def test_minari_loads_the_export_and_the_round_trip_gives_the_same_columns(minari_root, tmp_path):
    root = shipped_dataset("handwheel")
    assert export_minari(root, ID, episodes=N_EPISODES, author="swrl-rlpd tests", author_email="-", code_permalink="-") == N_EPISODES
    assert (minari_root / ID / "data" / "main_data.hdf5").is_file()
    original = _first_episodes(root, N_EPISODES)
    lengths = np.bincount(original["episode_index"])

    dataset = minari.load_dataset(ID)
    assert dataset.total_episodes == N_EPISODES and dataset.total_steps == len(original["index"])
    env = dataset.recover_environment()
    try:
        assert env.spec.id == FLAT_ENV
        window = gym.spaces.Box(np.tile(FRAME_LOW, (HISTORY, 1)), np.tile(FRAME_HIGH, (HISTORY, 1)), dtype=np.float32)
        assert dataset.observation_space == env.observation_space == window
        assert dataset.action_space == env.action_space == gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        start = 0
        for episode in dataset.iterate_episodes():
            t = lengths[episode.id]
            rows = slice(start, start + t)
            start += t
            assert len(episode) == t and episode.observations.shape == (t + 1, 10, 27)
            assert env.observation_space.contains(episode.observations[0]) and env.action_space.contains(episode.actions[0])
            # the env's window: oldest frame first, left-padded with frame 0 at the start
            assert np.array_equal(episode.observations[0], np.repeat(original[schema.OBS_STATE][rows][:1], 10, axis=0))
            assert np.array_equal(episode.observations[12], original[schema.OBS_STATE][rows][3:13])
            assert np.array_equal(episode.observations[-1][-1], original[schema.NEXT_OBS_STATE][rows][-1])
            assert np.array_equal(episode.actions, original[schema.ACTION][rows])
            assert np.array_equal(episode.rewards, original[schema.REWARD][rows][:, 0])
            assert np.array_equal(episode.terminations, original[schema.TERMINATED][rows][:, 0])
            assert np.array_equal(episode.truncations, original[schema.TRUNCATED][rows][:, 0])
            assert np.array_equal(episode.infos["reward_sk"], original[schema.REWARD_SK][rows][:, 0])
            assert np.array_equal(episode.infos["case"]["radius"], original[schema.CASE_PARAMS][rows][:, 6])
        assert start == len(original["index"])
    finally:
        env.close()
    dataset.set_seed(0)
    sampled = dataset.sample_episodes(N_EPISODES)
    assert sorted(int(e.id) for e in sampled) == list(range(N_EPISODES))
    meta = list(dataset.storage.get_episode_metadata(dataset.episode_indices))
    assert [m["task"] for m in meta] == ["turn the handwheel valve"] * N_EPISODES

    back = tmp_path / "back"
    assert import_minari(ID, back) == N_EPISODES
    frames = lerobot_io.read_frames(back)
    assert frames.keys() == original.keys()
    for name in original:
        assert frames[name].dtype == original[name].dtype, name
        assert np.array_equal(frames[name], original[name]), name
    assert lerobot_io.read_info(back)["features"] == lerobot_io.read_info(root)["features"]
    assert lerobot_io.read_tasks(back) == lerobot_io.read_tasks(root)
    assert lerobot_io.read_collection_meta(back) == lerobot_io.read_collection_meta(root)
    assert validate_dataset(back) == []


def test_bad_input_is_one_line_naming_it(minari_root, tmp_path, capsys):
    root = str(shipped_dataset("drawer"))
    assert main(["dataset", "export-minari", str(tmp_path / "nothing"), "swrl_rlpd/x-v0"]) == 2
    assert "nothing is not a LeRobot dataset" in capsys.readouterr().err
    assert main(["dataset", "import-minari", "swrl_rlpd/absent-v0", str(tmp_path / "out")]) == 2
    assert "no local Minari dataset 'swrl_rlpd/absent-v0'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
    with pytest.raises(ValueError, match="Malformed dataset ID"):
        export_minari(root, "not an id!")
    with pytest.raises(ValueError, match="--episodes must be >= 1"):
        export_minari(root, "swrl_rlpd/drawer-v0", episodes=0)
    assert minari.list_local_datasets() == {}

    assert main(["dataset", "export-minari", root, "swrl_rlpd/drawer-v0", "--episodes", "1", "--author", "t",
                 "--author-email", "-", "--code-permalink", "-"]) == 0
    assert "wrote 1 episodes to the Minari dataset swrl_rlpd/drawer-v0" in capsys.readouterr().out
    with pytest.raises(ValueError, match="already exists"):
        export_minari(root, "swrl_rlpd/drawer-v0", episodes=1)

    # a Minari dataset of someone else's env has none of the metadata the LeRobot schema needs
    space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    buffer = minari.data_collector.EpisodeBuffer(
        observations=np.zeros((3, 2), np.float32), actions=np.zeros((2, 2), np.float32),
        rewards=[0.0, 1.0], terminations=[False, True], truncations=[False, False],
    )
    minari.create_dataset_from_buffers("other-v0", [buffer], observation_space=space, action_space=space,
                                       author="t", author_email="-", code_permalink="-", algorithm_name="-",
                                       description="-")
    with pytest.raises(ValueError, match="has no 'swrl_rlpd' metadata"):
        import_minari("other-v0", tmp_path / "other")


def test_a_failed_export_leaves_no_half_written_dataset(minari_root, monkeypatch):
    root = str(shipped_dataset("drawer"))
    real = minari.create_dataset_from_buffers

    def written_then_interrupted(*args, **kwargs):
        real(*args, **kwargs)  # the dataset's folder and data are on disk; the metadata are not
        raise KeyboardInterrupt

    monkeypatch.setattr(minari, "create_dataset_from_buffers", written_then_interrupted)
    with pytest.raises(KeyboardInterrupt):
        export_minari(root, "swrl_rlpd/drawer-v0", episodes=1)
    assert not (minari_root / "swrl_rlpd" / "drawer-v0").exists()
    assert minari.list_local_datasets() == {}
    monkeypatch.setattr(minari, "create_dataset_from_buffers", real)
    assert export_minari(root, "swrl_rlpd/drawer-v0", episodes=1) == 1  # the id is free again
    # a second export under a taken id fails and leaves the existing dataset as it was
    with pytest.raises(ValueError, match="already exists"):
        export_minari(root, "swrl_rlpd/drawer-v0", episodes=1)
    assert minari.load_dataset("swrl_rlpd/drawer-v0").total_episodes == 1


def test_without_the_extra_the_command_names_it(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "minari", None)  # as if minari were not installed
    monkeypatch.delitem(sys.modules, "swrl_rlpd.datasets.minari_io", raising=False)
    monkeypatch.delattr(swrl_rlpd.datasets, "minari_io", raising=False)
    assert main(["dataset", "import-minari", "swrl_rlpd/x-v0", str(tmp_path / "out")]) == 2
    assert 'pip install -e ".[minari]"' in capsys.readouterr().err
