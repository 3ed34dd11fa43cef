"""`swrl-rlpd compare`: trains, evaluates every method on the same cases, reports, and picks up where
it stopped instead of redoing finished work."""

from __future__ import annotations

import json

import pytest

from swrl_rlpd.pipelines.compare import CompareConfig, run_compare, training_tasks


def _mtimes(folder):
    return {p: p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


def test_compare_trains_evaluates_reports_and_resumes(tmp_path):
    config = CompareConfig(out=str(tmp_path / "t1"), objects=("handwheel",), methods=("swrl", "bc"),
                           steps=30, cases="2", jobs=1, workers=1, bc_epochs=1)
    report = run_compare(config).read_text()
    hw = tmp_path / "t1" / "handwheel"
    manual = json.loads((hw / "manual/eval/handwheel/manual/results.json").read_text())
    for method in ("swrl", "bc"):
        results = json.loads((hw / method / "eval/handwheel" / method / "results.json").read_text())
        # every method ran on exactly Manual's cases, and its RMP is computed against them
        assert json.loads((hw / method / "eval/handwheel" / method / "cases.json").read_text()) == json.loads(
            (hw / "manual/eval/handwheel/manual/cases.json").read_text()
        )
        assert results["summary"]["n_cases"] == 2
        assert f"eval/handwheel/{method}/results.json" in report
    assert manual["summary"]["rmp_mean"] == 0.0
    assert "(../handwheel/manual/eval/handwheel/manual/results.json)" in report  # Manual links to its own folder
    row = next(line for line in report.splitlines() if line.startswith("| handwheel valve |"))
    assert "not run" in row  # vanilla, SwRL-S_R, SwRL-S_K were not asked for
    assert row.count("**") == 2 * 3  # ours for SwRL, Manual and BC

    # the same command again redoes nothing
    assert training_tasks(config, "handwheel") == []
    before = _mtimes(hw / "swrl") | _mtimes(hw / "bc")
    run_compare(config)
    assert _mtimes(hw / "swrl") | _mtimes(hw / "bc") == before

    # other learner settings would mix two experiments in one folder
    with pytest.raises(ValueError, match="preset='cpu'"):
        run_compare(CompareConfig(**{**config.__dict__, "preset": "paper"}))

    # a bigger budget resumes the SwRL run from its checkpoint and evaluates it again
    longer = CompareConfig(**{**config.__dict__, "steps": 50})
    assert [t[0] for t in training_tasks(longer, "handwheel")] == ["swrl"]
    run_compare(longer)
    assert json.loads((hw / "swrl/train_summary.json").read_text())["env_steps"] == 50
    swrl_results = hw / "swrl/eval/handwheel/swrl/results.json"
    assert swrl_results.stat().st_mtime_ns > before[swrl_results]
    assert (hw / "bc/checkpoint/model.safetensors").stat().st_mtime_ns == before[hw / "bc/checkpoint/model.safetensors"]


def test_compare_offline_ratio_mixes_the_shipped_dataset_on_the_door(tmp_path):
    config = CompareConfig(out=str(tmp_path / "t"), objects=("door",), methods=("swrl-sk",), steps=5,
                           cases="1", jobs=1, workers=1, offline_ratio=0.5)
    run_compare(config)
    saved = json.loads((tmp_path / "t/door/swrl-sk/config.json").read_text())
    assert saved["offline_ratio"]["sk"] == 0.5
    assert saved["datasets"] and saved["datasets"][0].endswith("door_manual")


def test_compare_refuses_unknown_objects_and_methods():
    with pytest.raises(ValueError, match="unknown objects"):
        CompareConfig(objects=("valve",))
    with pytest.raises(ValueError, match="Manual always runs"):
        CompareConfig(methods=("manual",))
    with pytest.raises(ValueError, match="offline-ratio"):
        CompareConfig(offline_ratio=2.0)
    with pytest.raises(ValueError, match="positive number of cases"):
        CompareConfig(cases="cases.json")
    with pytest.raises(ValueError, match="vanilla-bc-rows 'every'"):
        CompareConfig(vanilla_bc_rows="every")
