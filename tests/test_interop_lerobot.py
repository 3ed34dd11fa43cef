"""LeRobot's own RL replay buffer loads a shipped dataset as it is (issue 14): it looks for
exactly `action`, the flat float32 column every dataset carries beside the split ones."""

import numpy as np
import pytest
import torch

from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.datasets.shipped import shipped_dataset


@pytest.mark.parametrize("object_name", ["drawer", "lever"])
def test_lerobot_replay_buffer_loads_a_shipped_dataset_and_samples(object_name):
    from lerobot.rl.buffer import ReplayBuffer

    root = shipped_dataset(object_name)
    frames = lerobot_io.read_frames(root)
    ds = lerobot_io.open_dataset(root)
    buffer = ReplayBuffer.from_lerobot_dataset(ds, device="cpu", state_keys=[schema.OBS_STATE])
    assert len(buffer) == len(frames["index"])
    torch.manual_seed(0)
    batch = buffer.sample(64)
    width = frames[schema.ACTION].shape[1]
    assert batch["action"].shape == (64, width) and batch["state"][schema.OBS_STATE].shape == (64, 27)
    # every sampled transition is one of the dataset's frames: its state, action and reward together
    rows = {
        (tuple(s), tuple(a), r)
        for s, a, r in zip(frames[schema.OBS_STATE].tolist(), frames[schema.ACTION].tolist(), frames[schema.REWARD][:, 0].tolist())
    }
    for s, a, r in zip(batch["state"][schema.OBS_STATE].tolist(), batch["action"].tolist(), batch["reward"].tolist()):
        assert (tuple(s), tuple(a), r) in rows
    assert np.isin(batch["action"][:, 0].numpy(), [-0.75, -0.25, 0.25, 0.75]).all()
