"""The demo wiring end to end on a tiny budget: dataset, SwRL training, evaluation, report."""

from __future__ import annotations

import json

import pytest

from swrl_rlpd.pipelines.demo import MARKER, DemoConfig, run_demo


def test_demo_writes_every_output_and_replaces_only_its_own_folder(tmp_path, capsys):
    out = tmp_path / "demo"
    config = DemoConfig(out=str(out), steps=40, cases=1, workers=1)
    report = run_demo(config)
    text = report.read_text()
    assert "| handwheel valve |" in text and "**" in text  # our numbers are in the table
    run = out / "swrl"
    for path in ("config.json", "train_log.csv", "checkpoint/model.safetensors", "train_summary.json",
                 "eval/handwheel/swrl/results.json", "eval/handwheel/manual/results.json",
                 "eval/handwheel/swrl/cases.json"):
        assert (run / path).is_file(), path
    assert json.loads((run / "config.json").read_text())["run"]["dataset"] == [config.dataset]
    assert json.loads((out / MARKER).read_text())["steps"] == 40
    printed = capsys.readouterr().out
    assert str(report) in printed
    assert "episodes ending at an arm joint limit" in printed and "of 1\n" in printed
    run_demo(config)  # a rerun replaces the demo's own folder
    foreign = tmp_path / "not_a_demo"
    foreign.mkdir()
    with pytest.raises(FileExistsError, match="not made by the demo"):
        run_demo(DemoConfig(out=str(foreign), steps=40, cases=1, workers=1))
