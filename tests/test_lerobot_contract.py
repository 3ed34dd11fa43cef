"""What `datasets/lerobot_io.py` assumes of lerobot 0.4.4, checked against the installed lerobot, so an
upgrade that changes it fails here by name instead of silently elsewhere."""

from __future__ import annotations

import inspect

import lerobot.datasets.lerobot_dataset as lerobot_dataset
import numpy as np
import pytest
from lerobot.datasets.utils import DEFAULT_FEATURES, load_info

from swrl_rlpd.datasets import lerobot_io
from swrl_rlpd.datasets.shipped import shipped_dataset


def test_the_columns_lerobot_adds_are_lerobots_default_features():
    assert tuple(lerobot_io.LEROBOT_COLUMNS) == tuple(DEFAULT_FEATURES)


def test_the_skipped_image_embedding_is_the_one_save_episode_calls():
    # the patch replaces the module-level name that LeRobotDataset._save_episode_data looks up
    assert callable(lerobot_dataset.embed_images)
    assert "embed_images(" in inspect.getsource(lerobot_dataset.LeRobotDataset._save_episode_data)


def test_writing_without_image_embedding_stores_the_same_frames(tmp_path):
    """The patch only skips work: a state-only episode saved with it and without it reads back equal."""
    source = shipped_dataset("lever")
    episode = next(lerobot_io.iter_episodes(source))
    features = {name: {**ft, "shape": tuple(ft["shape"])}
                for name, ft in lerobot_io.user_features(lerobot_io.read_info(source)["features"]).items()}
    frames = {name: np.asarray(episode[name], dtype=ft["dtype"]).reshape((-1, *ft["shape"])) for name, ft in features.items()}
    task = lerobot_io.read_tasks(source)[0]
    written = {}
    for patched in (True, False):
        out = tmp_path / ("patched" if patched else "plain")
        dataset = lerobot_io.create_dataset(out, features)
        if patched:
            lerobot_io.write_episode(dataset, frames, task)
        else:
            for t in range(len(episode["index"])):
                dataset.add_frame({**{name: values[t] for name, values in frames.items()}, "task": task})
            dataset.save_episode()
        dataset.finalize()
        written[patched] = next(lerobot_io.iter_episodes(out))
    for name in features:
        np.testing.assert_array_equal(written[True][name], written[False][name], err_msg=name)


def test_the_readers_are_lerobots_with_a_clear_error(tmp_path):
    source = shipped_dataset("door")
    assert lerobot_io.read_info(source) == load_info(source)
    assert lerobot_io.read_tasks(source) == [lerobot_io.task_for("door")]
    with pytest.raises(FileNotFoundError, match="not a LeRobot dataset"):
        lerobot_io.read_info(tmp_path)
