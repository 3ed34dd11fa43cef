"""Replay: LeRobot -> transitions (windows, next, terminated vs truncated), feature checks, and the
exact offline/online split of the mixed sampler."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from fake_articulated_env import FakeArticulatedEnv
from learners_data import make_dataset
from tensordict import TensorDict

from swrl_rlpd.datasets import replay, schema
from swrl_rlpd.envs.observation import window_from_frames


@pytest.fixture(scope="module")
def env():
    return FakeArticulatedEnv()


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("replay") / "ds", episodes=3, length=12, marker=1.0)


def test_windows_next_and_flags_match_the_episodes(dataset, env):
    td = replay.load_lerobot_transitions(dataset, env.observation_space, env.action_space)
    assert td.batch_size == torch.Size([36])
    assert td[schema.TD_OBS].shape == (36, 10, 27)
    for ep in range(3):
        rows = (td[replay.EPISODE_INDEX] == ep).nonzero().flatten()
        frames = td[schema.TD_OBS][rows, -1].numpy()  # the newest frame of each window
        all_frames = np.concatenate([frames, td["next", schema.TD_OBS][rows[-1:], -1].numpy()])
        for t, row in enumerate(rows.tolist()):
            np.testing.assert_array_equal(td[schema.TD_OBS][row].numpy(), window_from_frames(all_frames, t))
            np.testing.assert_array_equal(td["next", schema.TD_OBS][row].numpy(), window_from_frames(all_frames, t + 1))
    # windows never mix episodes: frame[1] holds 0.01 * the episode number
    np.testing.assert_allclose(td[schema.TD_OBS][:, :, 1], 0.01 * td[replay.EPISODE_INDEX][:, None].float().expand(-1, 10), rtol=1e-6)
    terminated, truncated = td["next", schema.TD_TERMINATED], td["next", schema.TD_TRUNCATED]
    assert terminated.dtype == torch.bool and terminated.shape == (36, 1)
    assert terminated.sum() == 1 and bool(terminated[-1])  # only the last episode's end terminates
    assert truncated.sum() == 2 and not (terminated & truncated).any()
    assert torch.equal(td["next", schema.TD_DONE], terminated | truncated)
    assert td[schema.TD_ACTION_FORCE].dtype == torch.int64 and td[schema.TD_ACTION_FORCE].shape == (36,)


def test_mixed_sampler_exact_counts(dataset, env, tmp_path):
    offline = replay.offline_buffer([dataset], env.observation_space, env.action_space)
    online = replay.online_buffer(1000)
    online_td = replay.load_lerobot_transitions(
        make_dataset(tmp_path / "online", episodes=2, length=10, marker=0.0, seed=1), env.observation_space, env.action_space
    )
    online.extend(online_td)
    for ratio, batch in [(0.5, 256), (0.5, 7), (0.25, 10), (0.9, 33), (1.0, 16)]:
        mixed = replay.MixedReplay(online, offline, ratio)
        for _ in range(20):
            sample = mixed.sample(batch)
            n_offline = int((sample["next", schema.TD_REWARD] == 1.0).sum())
            assert sample.batch_size == torch.Size([batch])
            assert n_offline == round(ratio * batch)
    only_online = replay.MixedReplay(online, None, 0.0).sample(64)
    assert torch.all(only_online["next", schema.TD_REWARD] == 0.0)


def test_mixed_sampler_bad_input(dataset, env):
    online = replay.online_buffer(10)
    with pytest.raises(ValueError, match="needs an offline buffer"):
        replay.MixedReplay(online, None, 0.5)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        replay.MixedReplay(online, None, 1.5)
    offline = replay.offline_buffer([dataset], env.observation_space, env.action_space)
    with pytest.raises(ValueError, match="online buffer is empty"):
        replay.MixedReplay(online, offline, 0.5).sample(8)


def test_mismatched_dataset_refused_naming_keys(tmp_path, env):
    wrong_nr = make_dataset(tmp_path / "nr3", episodes=1, length=3, n_redundant=3)
    with pytest.raises(ValueError, match=r"action\.redundant: dataset has float32 \(3,\), env wants float32 \(2,\)"):
        replay.load_lerobot_transitions(wrong_nr, env.observation_space, env.action_space)
    missing = make_dataset(tmp_path / "noreward", episodes=1, length=3, drop=(schema.REWARD_SK, schema.TERMINATED))
    with pytest.raises(ValueError) as err:
        replay.offline_buffer([missing], env.observation_space, env.action_space)
    assert "next.reward_sk: missing" in str(err.value) and "next.terminated: missing" in str(err.value)
    with pytest.raises(FileNotFoundError, match="not a LeRobot dataset"):
        replay.load_lerobot_transitions(tmp_path / "nothing", env.observation_space, env.action_space)


def test_several_datasets_keep_episodes_apart(dataset, env, tmp_path):
    other = make_dataset(tmp_path / "b", episodes=2, length=5, seed=3)
    data = replay.load_many([dataset, other], env.observation_space, env.action_space)
    assert len(data) == 36 + 10
    assert sorted(torch.unique(data[replay.EPISODE_INDEX]).tolist()) == [0, 1, 2, 3, 4]


def test_online_buffer_memmap_above_threshold(tmp_path):
    small, large = replay.online_buffer(100), replay.online_buffer(100, memmap_above=50, scratch_dir=tmp_path)
    td = TensorDict({schema.TD_OBS: torch.arange(12.0).reshape(4, 3)}, batch_size=[4])
    for buffer in (small, large):
        buffer.extend(td)
        assert len(buffer) == 4
    assert type(large.storage).__name__ == "LazyMemmapStorage"
    assert type(small.storage).__name__ == "LazyTensorStorage"
    with pytest.raises(ValueError, match="capacity"):
        replay.online_buffer(0)


def test_a_memmap_buffer_opens_over_the_files_of_a_run_before_it(tmp_path):
    # a resumed run builds its buffer again in the same scratch folder, then refills it from the
    # checkpoint; the files the interrupted process left there are stale and must not block it
    first = replay.online_buffer(100, memmap_above=50, scratch_dir=tmp_path / "scratch")
    first.extend(TensorDict({schema.TD_OBS: torch.zeros(4, 3)}, batch_size=[4]))
    again = replay.online_buffer(100, memmap_above=50, scratch_dir=tmp_path / "scratch")
    again.extend(TensorDict({schema.TD_OBS: torch.ones(2, 3)}, batch_size=[2]))
    assert len(again) == 2 and torch.equal(again[:2][schema.TD_OBS], torch.ones(2, 3))


def test_mixed_sampler_flags_offline_rows_and_keeps_the_ratio_per_chunk(dataset, env, tmp_path):
    offline = replay.offline_buffer([dataset], env.observation_space, env.action_space)
    online = replay.online_buffer(1000)
    online.extend(replay.load_lerobot_transitions(
        make_dataset(tmp_path / "online", episodes=2, length=10, marker=0.0, seed=1), env.observation_space, env.action_space
    ))
    sample = replay.MixedReplay(online, offline, 0.5).sample(16, chunks=3)  # a UTD-3 update's batch
    assert sample.batch_size == torch.Size([48])
    flags = sample[schema.TD_OFFLINE]
    assert torch.equal(flags, (sample["next", schema.TD_REWARD] == 1.0).reshape(-1))  # the flag marks the offline rows
    for chunk in sample.split(16):  # every critic step of the update sees the exact 1:1 split
        assert int(chunk[schema.TD_OFFLINE].sum()) == 8
    assert not replay.MixedReplay(online, None, 0.0).sample(8)[schema.TD_OFFLINE].any()


def _torchrl_mixed_sample(mixed: replay.MixedReplay, batch: int, chunks: int) -> TensorDict:
    """The mixed batch from TorchRL's own `sample` of each buffer (the reference for `draw`/`gather`)."""
    out = []
    n_offline, n_online = mixed.split(batch)
    for _ in range(chunks):
        parts = [(mixed.offline.sample(n_offline), True)] if n_offline else []
        parts += [(mixed.online.sample(n_online), False)] if n_online else []
        keys = parts[-1][0].keys(include_nested=True, leaves_only=True)
        for rows, offline in parts:
            rows = rows.select(*keys)
            rows[schema.TD_OFFLINE] = torch.full((len(rows),), offline)
            out.append(rows)
    return torch.cat(out)


def test_drawn_indices_gather_what_torchrl_samples(dataset, env, tmp_path):
    offline = replay.offline_buffer([dataset], env.observation_space, env.action_space)
    online = replay.online_buffer(1000)
    online.extend(replay.load_lerobot_transitions(
        make_dataset(tmp_path / "online", episodes=2, length=10, marker=0.0, seed=1), env.observation_space, env.action_space
    ))
    for ratio, batch, chunks in [(0.5, 16, 1), (0.5, 7, 3), (0.0, 8, 2), (1.0, 8, 1)]:
        mixed = replay.MixedReplay(online, offline if ratio else None, ratio)
        torch.manual_seed(3)
        expected = _torchrl_mixed_sample(mixed, batch, chunks)
        torch.manual_seed(3)
        got = mixed.gather(mixed.draw(batch, chunks))
        assert set(got.keys(True, True)) == set(expected.keys(True, True))
        assert (got == expected).all()
        assert got.batch_size == torch.Size([batch * chunks])


def test_shared_storage_shows_rows_written_after_a_fork(dataset, env):
    import multiprocessing as mp

    online = replay.online_buffer(100)
    first = replay.load_lerobot_transitions(dataset, env.observation_space, env.action_space)
    online.extend(first[:5])
    mixed = replay.MixedReplay(online, None, 0.0).share_memory_()
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe()

    def read(conn):
        index = conn.recv()
        conn.send(mixed.gather([(None, index)])[schema.TD_OBS].numpy())

    process = ctx.Process(target=read, args=(child,))
    process.start()
    online.extend(first[5:12])  # written after the fork: the child reads them from shared memory
    index = torch.arange(5, 12)
    parent.send(index)
    rows = parent.recv()
    process.join(10)
    np.testing.assert_array_equal(rows, first[5:12][schema.TD_OBS].numpy())
