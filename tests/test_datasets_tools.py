"""Dataset tools on a small fake-env dataset: validate (and injected corruption), HDF5 round trip,
merge, info, publish --dry-run."""

import json
import shutil

import fake_articulated_env
import h5py
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from swrl_rlpd.collect.collector import CollectConfig, collect_episodes
from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.datasets.hdf5 import export_hdf5, import_hdf5
from swrl_rlpd.datasets.info import dataset_summary
from swrl_rlpd.datasets.merge import merge_datasets
from swrl_rlpd.datasets.publish import publish
from swrl_rlpd.datasets.validate import dataset_warnings, validate_dataset

ENV = f"fake_articulated_env:{fake_articulated_env.ENV_ID}"


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("data") / "fake"
    collect_episodes(CollectConfig(env=ENV, episodes=3, out=str(root)), progress=False)
    return root


@pytest.fixture
def copy(dataset, tmp_path):
    target = tmp_path / "copy"
    shutil.copytree(dataset, target)
    return target


def _rewrite_data(root, edit):
    """Apply `edit(table) -> table` to the (only) data file."""
    (path,) = lerobot_io.data_files(root)
    pq.write_table(edit(pq.read_table(path)), path)


def test_fresh_dataset_is_valid(dataset):
    assert validate_dataset(dataset) == []


def test_the_flat_action_is_the_bin_centre_then_the_redundant_columns(dataset):
    frames = lerobot_io.read_frames(dataset)
    centres = -1.0 + (2.0 * frames[schema.ACTION_FORCE][:, 0] + 1.0) / 4
    assert frames[schema.ACTION].dtype == np.float32
    assert np.array_equal(frames[schema.ACTION][:, 0], centres.astype(np.float32))
    assert np.array_equal(frames[schema.ACTION][:, 1:], frames[schema.ACTION_REDUNDANT])


def test_validate_reports_a_flat_action_that_disagrees_with_the_split_columns(copy):
    def shift(table):
        i = table.column_names.index(schema.ACTION)
        rows = table.column(i).to_pylist()
        rows[7][0] += 0.5
        return table.set_column(i, schema.ACTION, pa.array(rows, type=table.schema.field(i).type))

    _rewrite_data(copy, shift)
    assert validate_dataset(copy) == [
        "feature 'action' disagrees with 'action.force' and 'action.redundant' on 1 frames, first at index 7 "
        "(episode 0, frame 7): it must be [bin centre of the force index among 4 choices, the S_R accelerations]"
    ]


def test_validate_warns_when_the_collection_meta_is_missing(copy, capsys):
    from swrl_rlpd.cli import main

    assert dataset_warnings(copy) == []
    (copy / lerobot_io.COLLECTION_META).unlink()
    (warning,) = dataset_warnings(copy)
    assert warning.startswith("meta/swrl_rlpd.json is missing (tools such as lerobot-edit-dataset drop it)")
    assert validate_dataset(copy) == []  # still a valid dataset: only less traceable
    assert main(["dataset", "validate", str(copy)]) == 0
    out = capsys.readouterr().out
    assert f"{copy}: warning: meta/swrl_rlpd.json is missing" in out and f"{copy}: valid" in out


def test_validate_reports_a_nan_with_its_place(copy):
    def put_nan(table):
        rewards = table.column(schema.REWARD).to_numpy().copy()
        rewards[45] = np.nan
        i = table.column_names.index(schema.REWARD)
        return table.set_column(i, schema.REWARD, pa.array(rewards, type=pa.float32()))

    _rewrite_data(copy, put_nan)
    problems = validate_dataset(copy)
    assert problems == [
        "feature 'next.reward': 1 frames hold NaN or inf, first at index 45 (episode 1, frame 5)"
    ]


def test_validate_reports_a_truncated_file(copy):
    (path,) = lerobot_io.data_files(copy)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    problems = validate_dataset(copy)
    assert len(problems) == 1
    assert problems[0].startswith("data/chunk-000/file-000.parquet: unreadable parquet file")


def test_validate_reports_a_wrong_dtype_in_data_and_in_metadata(copy):
    def widen(table):
        i = table.column_names.index(schema.OBJECT_JOINT_POS)
        return table.set_column(i, schema.OBJECT_JOINT_POS, table.column(i).cast(pa.float64()))

    _rewrite_data(copy, widen)
    problems = validate_dataset(copy)
    assert problems == [
        "data/chunk-000/file-000.parquet: column 'object.joint_pos' is stored as double, "
        "the dataset declares float"
    ]
    info_path = copy / "meta" / "info.json"
    info = json.loads(info_path.read_text())
    info["features"][schema.ACTION_FORCE]["dtype"] = "float32"
    info_path.write_text(json.dumps(info))
    assert "feature 'action.force': dtype float32, schema.py wants int64" in validate_dataset(copy)


def test_validate_reports_inconsistent_done_flags_and_timestamps(copy):
    def corrupt(table):
        done = table.column(schema.DONE).to_numpy(zero_copy_only=False).copy()
        done[10] = True  # done in the middle of episode 0
        stamps = table.column("timestamp").to_numpy().copy()
        stamps[50] = stamps[49]  # episode 1 stalls
        table = table.set_column(table.column_names.index(schema.DONE), schema.DONE, pa.array(done))
        return table.set_column(table.column_names.index("timestamp"), "timestamp", pa.array(stamps))

    _rewrite_data(copy, corrupt)
    problems = validate_dataset(copy)
    assert "episode 0: next.done differs from next.terminated or next.truncated" in problems
    assert "episode 0: done is set before the last frame (frame 10)" in problems
    assert "episode 1: timestamps are not strictly increasing" in problems


def test_validate_catches_a_missing_feature_and_a_lost_episode(copy):
    info_path = copy / "meta" / "info.json"
    info = json.loads(info_path.read_text())
    del info["features"][schema.REWARD_SK]
    info["total_episodes"] = 4
    info_path.write_text(json.dumps(info))
    problems = validate_dataset(copy)
    assert "feature 'next.reward_sk' is missing (schema.py declares it)" in problems
    assert "meta/info.json says 4 episodes, the data files hold 3" in problems


def test_hdf5_round_trip_is_lossless(dataset, tmp_path):
    h5_path = tmp_path / "demos.h5"
    assert export_hdf5(dataset, h5_path) == 3
    with h5py.File(h5_path) as f:
        demo = f["data/demo_1"]
        assert demo["obs/state"].shape == (40, 27) and demo["actions"].shape == (40, 3)
        assert demo["rewards"].shape == (40,) and demo["dones"][-1]
        assert json.loads(f["data"].attrs["env_args"])["env_name"] == ENV
        assert f["data"].attrs["fps"] == 100
        assert json.loads(f["data"].attrs["collection"])["case_keys"] == ["radius", "frictionloss"]
    assert import_hdf5(h5_path, tmp_path / "back") == 3
    original, back = lerobot_io.read_frames(dataset), lerobot_io.read_frames(tmp_path / "back")
    assert original.keys() == back.keys()
    for name in original:
        assert original[name].dtype == back[name].dtype, name
        assert np.array_equal(original[name], back[name]), name
    assert lerobot_io.read_info(tmp_path / "back")["features"] == lerobot_io.read_info(dataset)["features"]
    assert lerobot_io.read_tasks(tmp_path / "back") == lerobot_io.read_tasks(dataset)
    assert validate_dataset(tmp_path / "back") == []


def test_merge_concatenates_episodes(dataset, tmp_path):
    second = tmp_path / "second"
    shutil.copytree(dataset, second)  # the same folder twice would duplicate episodes and is refused
    assert merge_datasets([dataset, second], tmp_path / "merged") == 6
    merged = LeRobotDataset("local/merged", root=tmp_path / "merged")
    assert merged.num_episodes == 6 and merged.num_frames == 240
    assert validate_dataset(tmp_path / "merged") == []
    frames, once = lerobot_io.read_frames(tmp_path / "merged"), lerobot_io.read_frames(dataset)
    assert np.array_equal(frames[schema.OBS_STATE][120:], once[schema.OBS_STATE])
    assert len(lerobot_io.read_collection_meta(tmp_path / "merged")["merged_from"]) == 2


def test_merge_refuses_different_features(dataset, tmp_path):
    other = tmp_path / "other"
    shutil.copytree(dataset, other)
    info = json.loads((other / "meta" / "info.json").read_text())
    info["features"][schema.CASE_PARAMS]["names"] = ["a", "b"]
    (other / "meta" / "info.json").write_text(json.dumps(info))
    with pytest.raises(ValueError, match="different features"):
        merge_datasets([dataset, other], tmp_path / "merged")


def test_info_summarises_the_dataset(dataset):
    summary = dataset_summary(dataset)
    frames = lerobot_io.read_frames(dataset)
    last = frames["frame_index"] == 39
    assert summary["episodes"] == 3 and summary["frames"] == 120
    assert summary["tasks"] == ["turn the handwheel valve"]
    assert summary["success_rate"] == 1.0  # every fake episode runs to its time limit
    expected = np.degrees(np.abs(frames[schema.OBJECT_JOINT_POS][last, 0])).mean()
    assert summary["mean_articulation"] == pytest.approx(expected) and summary["articulation_unit"] == "deg"
    assert summary["features"][schema.ACTION_REDUNDANT] == "float32 (2,)"


def test_publish_dry_run_lists_files_and_card(dataset):
    plan = publish(dataset, "someone/fake-valve", private=True, license="mit", dry_run=True)
    assert "data/chunk-000/file-000.parquet" in plan["files"] and "meta/info.json" in plan["files"]
    assert "meta/swrl_rlpd.json" in plan["files"]
    assert "license: mit" in plan["card"] and "turn the handwheel valve" in plan["card"]
    assert ENV in plan["card"] and "swrl-rlpd collect" in plan["card"]
    with pytest.raises(ValueError, match="USER/NAME"):
        publish(dataset, "no-slash", dry_run=True)


def test_validate_reports_missing_episode_metadata(copy):
    shutil.rmtree(copy / "meta" / "episodes")
    assert validate_dataset(copy) == [
        "meta/episodes holds no episode metadata (the dataset was never finalized)"
    ]


def test_validate_reports_a_stored_width_other_than_declared_and_a_missing_stats_file(copy):
    def narrow(table):
        i = table.column_names.index(schema.ACTION_REDUNDANT)
        first = [row[:1] for row in table.column(i).to_pylist()]  # 1 value per frame where 2 are declared
        return table.set_column(i, schema.ACTION_REDUNDANT, pa.array(first, type=pa.list_(pa.float32())))

    _rewrite_data(copy, narrow)
    assert validate_dataset(copy) == [
        "data/chunk-000/file-000.parquet: column 'action.redundant' stores 1 values per frame, the dataset "
        "declares shape (2,) (2)"
    ]
    (copy / "meta" / "stats.json").unlink()
    assert any(p.startswith("meta/stats.json is missing") for p in validate_dataset(copy))
