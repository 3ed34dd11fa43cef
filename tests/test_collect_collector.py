"""Collection into LeRobot datasets with the fake env: stock lerobot loads them offline, folders
are protected, resume appends, workers give the same episodes, and crashes leave loadable data."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import fake_articulated_env
import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from swrl_rlpd.collect.collector import (
    CollectConfig,
    CollectionFailed,
    collect_episodes,
)
from swrl_rlpd.datasets import lerobot_io, schema

ENV = f"fake_articulated_env:{fake_articulated_env.ENV_ID}"
REPO = Path(__file__).resolve().parents[1]


def _collect(out, episodes=2, **kwargs):
    env_kwargs = kwargs.pop("env_kwargs", None)
    config = CollectConfig(env=ENV, episodes=episodes, out=str(out), **kwargs)
    return collect_episodes(config, env_kwargs=env_kwargs, progress=False)


def test_written_dataset_loads_offline_with_stock_lerobot(tmp_path):
    result = _collect(tmp_path / "ds", episodes=3)
    assert result.episodes_written == 3 and result.stopped_by is None
    ds = LeRobotDataset("local/ds", root=tmp_path / "ds")
    assert ds.num_episodes == 3 and ds.num_frames == result.frames_written == 3 * 40
    assert ds.fps == 100 and ds.meta.robot_type == "fr3"
    item = ds[39]
    assert item["task"] == "turn the handwheel valve"
    assert item[schema.OBS_STATE].shape == (27,) and item[schema.ACTION_REDUNDANT].shape == (2,)
    assert bool(item[schema.DONE]) and bool(item[schema.TRUNCATED])
    assert not bool(ds[0][schema.DONE])
    # consecutive frames chain: next.observation.state of t is observation.state of t + 1
    assert np.array_equal(ds[0][schema.NEXT_OBS_STATE].numpy(), ds[1][schema.OBS_STATE].numpy())
    meta = lerobot_io.read_collection_meta(tmp_path / "ds")
    assert meta["env_id"] == ENV and meta["seeds"] == [0, 1, 2]
    assert meta["case_keys"] == ["radius", "frictionloss"]


def test_non_empty_folder_is_refused_without_resume(tmp_path):
    (tmp_path / "ds").mkdir()
    (tmp_path / "ds" / "notes.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="--resume"):
        _collect(tmp_path / "ds")
    assert (tmp_path / "ds" / "notes.txt").read_text() == "mine"


def test_resume_appends_without_rewriting_old_episodes(tmp_path):
    out = tmp_path / "ds"
    _collect(out, episodes=2)
    before = lerobot_io.read_frames(out)
    old_files = {p: p.read_bytes() for p in lerobot_io.data_files(out)}
    result = _collect(out, episodes=5, resume=True)  # --episodes is the total with --resume
    assert result.total_episodes == 5 and result.episodes_written == 3
    after = lerobot_io.read_frames(out)
    for path, content in old_files.items():
        assert path.read_bytes() == content  # the old data file is untouched
    n_old = len(before["index"])
    for name in before:
        assert np.array_equal(after[name][:n_old], before[name])
    assert lerobot_io.read_collection_meta(out)["seeds"] == [0, 1, 2, 3, 4]
    assert LeRobotDataset("local/ds", root=out).num_episodes == 5


def test_workers_produce_the_same_episodes_as_one_process(tmp_path):
    _collect(tmp_path / "one", episodes=3, seed=7)
    _collect(tmp_path / "two", episodes=3, seed=7, workers=2)
    one, two = lerobot_io.read_frames(tmp_path / "one"), lerobot_io.read_frames(tmp_path / "two")
    for name in one:
        assert np.array_equal(one[name], two[name]), name


def test_exception_keeps_finished_episodes_loadable(tmp_path):
    out = tmp_path / "ds"
    with pytest.raises(CollectionFailed, match="2 finished episodes were saved") as failed:
        _collect(out, episodes=5, env_kwargs={"fail_in_episode": 2})
    assert failed.value.result.total_episodes == 2
    assert isinstance(failed.value.__cause__, RuntimeError)
    ds = LeRobotDataset("local/ds", root=out)
    assert ds.num_episodes == 2 and ds.num_frames == 80  # the partial third episode is gone


def test_failure_before_any_episode_leaves_nothing(tmp_path):
    with pytest.raises(CollectionFailed, match="0 finished episodes"):
        _collect(tmp_path / "ds", episodes=2, env_kwargs={"fail_in_episode": 0})
    assert not (tmp_path / "ds").exists()


def _episodes_so_far(root: Path) -> int:
    """The running collection's episode count; 0 while LeRobot rewrites info.json in place (a
    poll can meet the file empty or half written)."""
    info = root / "meta" / "info.json"
    try:
        return lerobot_io.read_info(root)["total_episodes"] if info.is_file() else 0
    except json.JSONDecodeError:
        return 0


def _wait_for_episodes(root: Path, n: int, proc, timeout=120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if _episodes_so_far(root) >= n:
            return
        if proc.poll() is not None:
            raise AssertionError(f"collect exited early: {proc.communicate()}")
        time.sleep(0.1)
    raise AssertionError("collection did not progress")


def test_sigterm_mid_episode_finalizes_finished_episodes(tmp_path):
    handler_before = signal.getsignal(signal.SIGTERM)
    result = _collect(tmp_path / "ds", episodes=5, env_kwargs={"sigterm_in_episode": 3})
    assert result.stopped_by == "SIGTERM"
    assert result.episodes_written == result.total_episodes == 3
    ds = LeRobotDataset("local/ds", root=tmp_path / "ds")
    assert ds.num_episodes == 3 and ds.num_frames == 120
    assert signal.getsignal(signal.SIGTERM) == handler_before  # our handler is removed again


def test_sigint_to_collect_subprocess_leaves_loadable_dataset_and_resume_adds(tmp_path):
    signum = signal.SIGINT
    out = tmp_path / "ds"
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "PYTHONPATH": f"{REPO / 'tests'}{os.pathsep}{REPO}"}
    cmd = [sys.executable, "-m", "swrl_rlpd.cli", "collect", "--no-progress", "--out", str(out)]
    slow_env = f"fake_articulated_env:{fake_articulated_env.SLOW_ENV_ID}"
    proc = subprocess.Popen(
        [*cmd, "--env", slow_env, "--episodes", "200"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    _wait_for_episodes(out, 2, proc)
    proc.send_signal(signum)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signum, stderr
    assert f"stopped by {signal.Signals(signum).name}" in stdout and "partial episode was dropped" in stdout
    kept = LeRobotDataset("local/ds", root=out).num_episodes
    assert 2 <= kept < 200
    resumed = subprocess.run(
        [*cmd, "--env", ENV, "--episodes", str(kept + 2), "--resume"], env=env, capture_output=True, text=True, timeout=120
    )
    assert resumed.returncode == 0, resumed.stderr
    assert LeRobotDataset("local/ds", root=out).num_episodes == kept + 2


def test_a_signal_between_a_hand_over_and_its_write_keeps_that_episode(tmp_path, monkeypatch):
    """The look-ahead has handed episode 1 over (and already runs episode 2) when SIGTERM comes,
    before the writer's deferral begins: on a loaded machine the producer can get there first."""
    from swrl_rlpd.collect import collector
    from swrl_rlpd.collect.look_ahead import OneAheadThread

    class SignalledAfterSecondHandOver(OneAheadThread):
        def __iter__(self):
            for episode in super().__iter__():
                if self.taken == 2:
                    os.kill(os.getpid(), signal.SIGTERM)  # handled here, before the yield
                yield episode

    monkeypatch.setattr(collector, "_one_ahead", lambda executor, workers: SignalledAfterSecondHandOver)
    result = _collect(tmp_path / "ds", episodes=5)
    assert result.stopped_by == "SIGTERM"
    assert result.episodes_written == result.total_episodes == 2
    assert LeRobotDataset("local/ds", root=tmp_path / "ds").num_episodes == 2
