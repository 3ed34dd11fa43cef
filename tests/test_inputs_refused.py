"""Bad input is refused with an error that names both sides and loses nothing: objects never mix
(merge, resume, offline data, evaluation), files are not overwritten, and wrong files are named."""

from __future__ import annotations

import shutil
from pathlib import Path

import gymnasium as gym
import pytest
from tiny_agent import TINY

from swrl_rlpd.collect.collector import CollectConfig, collect_episodes
from swrl_rlpd.datasets.hdf5 import export_hdf5, import_hdf5
from swrl_rlpd.datasets.merge import merge_datasets
from swrl_rlpd.learners.presets import agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig
from swrl_rlpd.learners.swrl_policy import load_policy

DATASETS = Path(__file__).resolve().parents[1] / "datasets"


def test_merge_refuses_the_same_dataset_twice_and_two_objects(tmp_path):
    with pytest.raises(ValueError, match="same dataset more than once"):
        merge_datasets([DATASETS / "drawer_manual", DATASETS / "drawer_manual"], tmp_path / "out")
    with pytest.raises(ValueError, match=r"different objects: .*handwheel_manual \(handwheel\).*lever_manual \(lever\)"):
        merge_datasets([DATASETS / "handwheel_manual", DATASETS / "lever_manual"], tmp_path / "out2")
    assert not (tmp_path / "out").exists() and not (tmp_path / "out2").exists()


def test_resume_refuses_another_object_and_a_missing_dataset(tmp_path):
    copy = tmp_path / "hw"
    shutil.copytree(DATASETS / "handwheel_manual", copy)
    before = sorted(p.stat().st_size for p in copy.rglob("*") if p.is_file())
    with pytest.raises(ValueError, match="holds handwheel episodes, but --env swrl_rlpd/LeverValve-v0 is the lever"):
        collect_episodes(CollectConfig(env="swrl_rlpd/LeverValve-v0", episodes=11, out=str(copy), resume=True), progress=False)
    assert sorted(p.stat().st_size for p in copy.rglob("*") if p.is_file()) == before
    with pytest.raises(FileNotFoundError, match="holds no dataset to resume"):
        collect_episodes(CollectConfig(env="swrl_rlpd/Drawer-v0", episodes=1, out=str(tmp_path / "none"), resume=True),
                         progress=False)
    assert not (tmp_path / "none").exists()


def test_offline_data_and_checkpoints_of_another_object_are_refused(tmp_path):
    run = SwRLConfig(env="swrl_rlpd/HandwheelValve-v0", steps=25, out=str(tmp_path / "hw"), learning_starts=20,
                     quiet=True, dataset=(str(DATASETS / "lever_manual"),))
    with pytest.raises(ValueError, match="holds lever episodes, but --env swrl_rlpd/HandwheelValve-v0 is the handwheel"):
        SwRLTrainer("swrl", run, agent_config_for("cpu", **TINY))
    ok = SwRLConfig(env="swrl_rlpd/HandwheelValve-v0", steps=25, out=str(tmp_path / "hw2"), learning_starts=20, quiet=True)
    SwRLTrainer("swrl", ok, agent_config_for("cpu", **TINY)).train()
    with pytest.raises(ValueError, match="trained on the handwheel, not the lever"):
        load_policy("swrl", tmp_path / "hw2", gym.make("swrl_rlpd/LeverValve-v0"))


def test_hdf5_export_never_overwrites_and_import_names_a_non_hdf5_file(tmp_path):
    target = tmp_path / "out.h5"
    target.write_text("precious")
    with pytest.raises(FileExistsError, match="does not overwrite"):
        export_hdf5(DATASETS / "drawer_manual", target)
    assert target.read_text() == "precious"
    with pytest.raises(ValueError, match="out.h5 is not an HDF5 file"):
        import_hdf5(target, tmp_path / "new")
    assert not (tmp_path / "new").exists()


def test_eval_and_publish_bad_input_are_one_line_errors(tmp_path, capsys, monkeypatch):
    from swrl_rlpd.cli import main

    a_file = tmp_path / "run.txt"
    a_file.write_text("x")
    assert main(["eval", "--run", str(a_file), "--method", "manual"]) == 2
    assert "is a file: give a run folder" in capsys.readouterr().err
    broken = tmp_path / "cases.json"
    broken.write_text("{not json")
    assert main(["eval", "--run", str(tmp_path / "r"), "--method", "manual", "--cases", str(broken)]) == 2
    err = capsys.readouterr().err
    assert str(broken) in err and "not valid JSON" in err
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    assert main(["dataset", "publish", str(DATASETS / "drawer_manual"), "--repo-id", "me/drawer"]) == 2
    assert "needs the network, but HF_HUB_OFFLINE is set" in capsys.readouterr().err


def test_collection_metadata_keeps_no_absolute_local_path(tmp_path):
    out = tmp_path / "deep" / "drawer_one"
    collect_episodes(CollectConfig(env="swrl_rlpd/Drawer-v0", episodes=1, out=str(out)), progress=False)
    meta = (out / "meta" / "swrl_rlpd.json").read_text()
    assert str(tmp_path) not in meta and "--out drawer_one" in meta
