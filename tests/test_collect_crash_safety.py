"""A SIGKILL at a random point of `collect` or `collect --resume` loses only the episode in flight:
after `dataset repair`, stock lerobot opens the dataset with every episode that had finished, the
old episodes of a resumed set unchanged. A resume over an unfinished collection is refused."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from swrl_rlpd.collect.collector import CollectConfig, collect_episodes
from swrl_rlpd.datasets import journal, lerobot_io
from swrl_rlpd.datasets.repair import repair_dataset

ENV = "swrl_rlpd/Drawer-v0"  # the shortest episodes
KILLS = 6  # per scenario; one kill in each of KILLS equal slices of KILL_WINDOW_S (_kill_at_random)
KILL_WINDOW_S = 6.0


def _collect_cmd(out: Path, episodes: int, seed: int, resume: bool) -> list[str]:
    cmd = [sys.executable, "-m", "swrl_rlpd.cli", "collect", "--env", ENV, "--episodes", str(episodes),
           "--out", str(out), "--seed", str(seed), "--no-progress"]
    return cmd + (["--resume"] if resume else [])


def _kill_at_random(cmd: list[str], out: Path, rng: np.random.Generator, ready, stratum: int) -> None:
    """SIGKILL `cmd` a random time after `ready()`: uniform within the `stratum`-th of KILLS equal
    slices of KILL_WINDOW_S, so that a few kills still cover the whole window (opening files, writing
    frames, closing an episode, updating LeRobot's metadata)."""
    proc = subprocess.Popen(cmd, env={**os.environ, "HF_HUB_OFFLINE": "1"},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None and not ready():
        time.sleep(0.05)
    slice_s = KILL_WINDOW_S / KILLS
    time.sleep(float((stratum + rng.uniform()) * slice_s))
    assert proc.poll() is None, "the collection ended before the kill: ask for more episodes"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)


def _episodes_of(root: Path) -> dict[int, np.ndarray]:
    frames = lerobot_io.read_frames(root)
    return {int(e): frames["observation.state"][frames["episode_index"] == e] for e in np.unique(frames["episode_index"])}


def _check_recovers(root: Path, expected: int) -> None:
    if root.exists() and (root / "meta" / "info.json").exists() and (journal.has_journal(root) or expected):
        repair_dataset(root)
    if expected == 0:
        return
    dataset = lerobot_io.open_dataset(root)  # stock lerobot, offline
    assert dataset.meta.total_episodes == expected
    assert len(dataset.hf_dataset) == dataset.meta.total_frames
    dataset[len(dataset) - 1]  # the last frame loads too


@pytest.fixture(scope="module")
def base_set(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("base") / "drawer3"
    collect_episodes(CollectConfig(env=ENV, episodes=3, out=str(root), seed=0), progress=False)
    return root


def test_sigkill_during_collect_keeps_every_finished_episode(tmp_path):
    rng = np.random.default_rng(0)
    finished_in_all = 0
    for k in range(KILLS):
        out = tmp_path / f"kill{k}"
        _kill_at_random(_collect_cmd(out, 500, seed=k, resume=False), out, rng,
                        ready=lambda: (out / "meta" / "info.json").exists(), stratum=k)
        finished = len(journal.read_episodes(out)) if journal.has_journal(out) else 0
        _check_recovers(out, finished)
        finished_in_all += finished
    assert finished_in_all > KILLS  # the kills did land after finished episodes, mostly


def test_sigkill_during_resume_keeps_the_old_episodes_and_the_new_finished_ones(tmp_path, base_set):
    rng = np.random.default_rng(1)
    before = _episodes_of(base_set)
    finished_in_all = 0
    for k in range(KILLS):
        out = tmp_path / f"resume{k}"
        shutil.copytree(base_set, out)
        _kill_at_random(_collect_cmd(out, 500, seed=0, resume=True), out, rng,
                        ready=lambda: any((out / "data").rglob("file-001.parquet")) or journal.has_journal(out), stratum=k)
        finished = len(journal.read_episodes(out)) if journal.has_journal(out) else 0
        _check_recovers(out, 3 + finished)
        finished_in_all += finished
        after = _episodes_of(out)
        for index, frames in before.items():
            assert np.array_equal(after[index], frames)
    assert finished_in_all > KILLS


def test_resume_over_an_unfinished_collection_is_refused_until_repaired(tmp_path, base_set):
    out = tmp_path / "unfinished"
    shutil.copytree(base_set, out)
    episode = {k: v for k, v in next(lerobot_io.iter_episodes(out)).items() if k not in lerobot_io.LEROBOT_COLUMNS}
    journal.write_episode(out, 3, episode, seed=3)
    with pytest.raises(ValueError, match="did not finish.*dataset repair"):
        collect_episodes(CollectConfig(env=ENV, episodes=1, out=str(out), resume=True), progress=False)
    report = repair_dataset(out)
    assert report.kept == 4 and report.from_journal == 1
    assert lerobot_io.open_dataset(out).meta.total_episodes == 4
    assert not journal.has_journal(out)
    assert repair_dataset(out).repaired is False  # a sound dataset is left alone


def test_repeated_sigterm_during_finalize_cannot_cut_it_short(tmp_path, monkeypatch):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    original = LeRobotDataset.finalize

    def finalize_under_fire(self):
        for _ in range(2):  # an impatient user or scheduler signals twice while the files are closed
            os.kill(os.getpid(), signal.SIGTERM)
        original(self)

    monkeypatch.setattr(LeRobotDataset, "finalize", finalize_under_fire)
    out = tmp_path / "drawer2"
    result = collect_episodes(CollectConfig(env=ENV, episodes=2, out=str(out)), progress=False)
    monkeypatch.setattr(LeRobotDataset, "finalize", original)
    assert result.episodes_written == 2
    assert lerobot_io.open_dataset(out).meta.total_episodes == 2  # finalized whole, stock lerobot opens it
    assert not journal.has_journal(out)


def test_repair_rebuilds_when_the_kill_tore_lerobots_info_json(tmp_path, base_set):
    out = tmp_path / "torn_info"
    shutil.copytree(base_set, out)
    info = lerobot_io.read_info(out)
    journal.write_header(out, lerobot_io.user_features(info["features"]), "open the drawer")
    episode = {k: v for k, v in next(lerobot_io.iter_episodes(out)).items() if k not in lerobot_io.LEROBOT_COLUMNS}
    journal.write_episode(out, 3, episode, seed=3)
    (out / "meta" / "info.json").write_text("")  # lerobot rewrites it after every episode: a kill can tear it
    report = repair_dataset(out)
    assert report.kept == 4 and report.from_journal == 1
    assert lerobot_io.open_dataset(out).meta.total_episodes == 4
