"""`bench dataset` reports collection against the env measured in the same run (issue 14)."""

from swrl_rlpd.bench import dataset


def test_bench_dataset_reports_the_ratio_against_the_env_of_the_same_run():
    result = dataset.run(quick=True)
    assert result["collect_episodes"] == 2 and result["collect_frames"] > 0
    assert result["collect_frames_per_s"] > 0 and result["env_frames_per_s"] > 0
    assert result["collect_vs_env_ratio"] == round(result["collect_frames_per_s"] / result["env_frames_per_s"], 3)
    assert result["target_ratio"] == 0.7
