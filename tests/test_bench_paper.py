"""`bench paper`, the script prepared for a GPU (issue 12), runs on the CPU too: the paper preset
trains with both policies updating, and the projection is the run's own learning pace."""

import subprocess
import sys

import pytest

from swrl_rlpd.bench import cli, paper


@pytest.fixture()
def small(monkeypatch):
    monkeypatch.setitem(paper.SIZES, True, (280, 2))  # 25 update rounds: the paper preset is ~0.7 s a round here


def test_bench_paper_trains_the_paper_preset_on_the_auto_device_and_projects_from_its_pace(small, monkeypatch):
    import swrl_rlpd.learners.swrl as swrl

    def refuse(*args, **kwargs):  # the GPU machine has no LeRobot: the bench must not read a dataset
        raise AssertionError("bench paper loaded offline data")

    monkeypatch.setattr(swrl, "load_offline", refuse)
    result = paper.run(quick=True)
    assert result["preset"] == "paper" and result["env"] == paper.ENV
    assert result["device"] == "cpu"  # no CUDA on the test machine
    assert result["device_name"] and result["torch"]
    assert result["env_steps"] == 280
    # one update of each policy per env step from the first learning step on
    assert result["updates_per_policy"] == 280 - paper.LEARNING_STARTS + 1
    assert result["learners"] == "process"  # the CPU's parallel design
    for key in ("sk_updates_per_s", "sr_updates_per_s", "env_steps_per_s", "s_per_learning_step"):
        assert 0 < result[key] < float("inf"), key
    assert result["hours_per_1m_steps"] == pytest.approx(1e6 * result["s_per_learning_step"] / 3600)
    # an update round is slower than an env step before learning: the learning pace is the slower one
    assert 1 / result["s_per_learning_step"] < result["env_steps_per_s"]


def test_bench_all_leaves_out_the_gpu_sized_paper_bench():
    assert "paper" in cli.BENCHMARKS and "paper" not in cli.ALL
    assert set(cli.ALL) == set(cli.BENCHMARKS) - {"paper"}


def test_bench_paper_is_on_the_cli():
    out = subprocess.run([sys.executable, "-m", "swrl_rlpd.cli", "bench", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "paper" in out.stdout
