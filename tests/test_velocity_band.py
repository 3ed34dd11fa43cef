"""`EnvConfig.velocity_band`, the drawer's task setting: with a band slow enough to fill its 5.2 s
episode (and a soft-close damping) the Manual rule earns R_SK most of the time, and the band travels
with the run like the object damping does (training, offline data, collection, Manual as the RMP's
reference, compare, eval)."""

import argparse
import json

import pytest

from swrl_rlpd.envs.articulated_env import ArticulatedEnv, EnvConfig, with_task_fields
from swrl_rlpd.eval.cases import evaluation_cases
from swrl_rlpd.eval.evaluate import manual_results, with_task_settings
from swrl_rlpd.pipelines.compare import CompareConfig, _check_same_settings, compared_env_kwargs
from swrl_rlpd.policies.manual import ManualPolicy

from manual_band import band_fraction

DRAWER_BAND = (0.05, 0.1)  # m/s, with DRAWER_DAMPING: the setting docs/objects.md measures
DRAWER_DAMPING = 40.0  # N s/m


def test_manual_holds_the_drawer_band_most_of_the_time_in_the_drawers_task_setting():
    paper = band_fraction(ArticulatedEnv("drawer", config=EnvConfig(randomise=False)))
    slow = band_fraction(ArticulatedEnv("drawer", config=EnvConfig(
        randomise=False, velocity_band=DRAWER_BAND, object_damping=DRAWER_DAMPING)))
    assert slow >= 0.5, f"Manual in the drawer's {DRAWER_BAND} m/s band in {slow:.2f} of its steps"
    assert paper < 0.5  # the paper's 0.4-0.5 m/s: the drawer's travel is over in about a second


def test_the_band_is_what_the_reward_and_the_rule_use():
    env = ArticulatedEnv("drawer", config=EnvConfig(velocity_band=[0.05, 0.1]))  # a list, as JSON gives it
    assert env.velocity_band == DRAWER_BAND
    assert ManualPolicy(env).velocity_band == DRAWER_BAND
    assert ArticulatedEnv("drawer").velocity_band == (0.4, 0.5)  # the paper's, by default


@pytest.mark.parametrize("bad", [(0.1, 0.05), (0.05,), (0.05, 0.1, 0.2), (-0.1, 0.1), (0.05, float("nan"))])
def test_a_bad_band_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="velocity_band"):
        ArticulatedEnv("drawer", config=EnvConfig(velocity_band=bad))
    with pytest.raises(ValueError, match="--velocity-band"):
        CompareConfig(objects=("drawer",), methods=("swrl",), velocity_band=bad)


def test_the_manual_reference_runs_at_the_band_the_method_ran_with(tmp_path):
    case = evaluation_cases("drawer", "paper")[:1]
    env_id = "swrl_rlpd/Drawer-v0"
    fields = {"velocity_band": list(DRAWER_BAND), "object_damping": DRAWER_DAMPING}  # as a results file stores them
    kwargs = with_task_settings({}, fields)
    assert kwargs["config"].velocity_band == DRAWER_BAND and kwargs["config"].object_damping == DRAWER_DAMPING
    slow = manual_results(tmp_path, env_id, "drawer", case, 1, 0, kwargs, None)
    stored = json.loads((tmp_path / "eval" / "drawer" / "manual" / "results.json").read_text())
    assert stored["env"] == fields
    paper = manual_results(tmp_path, env_id, "drawer", case, 1, 0, {}, None)  # rerun: the stored one is not its task
    assert slow[0]["articulated"] < paper[0]["articulated"]  # the slow band is not over at the end stop
    assert with_task_fields({}, velocity_band=None, object_damping=None) == {}
    with pytest.raises(ValueError, match="not task fields"):
        with_task_fields({}, sr_action="target")


def test_compare_runs_every_method_at_its_band_keeps_it_on_resume_and_refuses_the_ones_that_cannot(tmp_path):
    from swrl_rlpd.config import add_dataclass_args, dataclass_from_args, save_config

    parser = argparse.ArgumentParser()
    add_dataclass_args(parser, CompareConfig)
    config = dataclass_from_args(CompareConfig, parser.parse_args(
        ["--objects", "drawer", "--methods", "swrl", "vanilla", "--velocity-band", "0.05", "0.1"]))
    assert config.velocity_band == DRAWER_BAND
    assert compared_env_kwargs(config)["config"].velocity_band == DRAWER_BAND
    path = tmp_path / "compare_config.json"
    save_config(config, path)
    _check_same_settings(config, path)  # the same band read back from JSON: resumes
    with pytest.raises(ValueError, match="velocity_band"):
        _check_same_settings(CompareConfig(objects=("drawer",), methods=("swrl", "vanilla")), path)
    for method in ("bc", "cbirrt"):
        with pytest.raises(ValueError, match=f"velocity-band: {method}"):
            CompareConfig(objects=("drawer",), methods=("swrl", method), velocity_band=DRAWER_BAND)


def test_a_training_run_records_its_band_for_its_evaluation():
    from swrl_rlpd.learners.presets import env_settings_for
    from swrl_rlpd.learners.swrl_config import SwRLConfig

    settings = env_settings_for(SwRLConfig(env="swrl_rlpd/Drawer-v0", velocity_band=DRAWER_BAND))
    assert settings["velocity_band"] == DRAWER_BAND
    assert "velocity_band" not in env_settings_for(SwRLConfig(env="swrl_rlpd/Drawer-v0"))
    with pytest.raises(ValueError, match="--velocity-band"):
        env_settings_for(SwRLConfig(env="swrl_rlpd/Drawer-v0", velocity_band=(0.2, 0.1)))


def test_eval_takes_the_band_for_the_rule_methods_only(tmp_path, capsys):
    from swrl_rlpd.cli import main

    code = main(["eval", "--run", str(tmp_path), "--env", "swrl_rlpd/Drawer-v0", "--method", "swrl",
                 "--checkpoint", str(tmp_path), "--cases", "1", "--velocity-band", "0.05", "0.1"])
    assert code == 2
    assert "--velocity-band: for the rule methods" in capsys.readouterr().err


def test_demonstrations_collected_at_a_band_are_mixed_in_only_at_it(tmp_path):
    from swrl_rlpd.collect.collector import CollectConfig, collect_episodes, command_line
    from swrl_rlpd.learners.offline_data import load_offline

    out = tmp_path / "slow_drawer"
    collect = CollectConfig(env="swrl_rlpd/Drawer-v0", episodes=1, out=str(out), velocity_band=DRAWER_BAND)
    collect_episodes(collect, progress=False)
    assert "--velocity-band 0.05 0.1" in command_line(collect)
    config = EnvConfig(velocity_band=DRAWER_BAND)
    rows = load_offline((str(out),), ArticulatedEnv("drawer", config=config), config, "swrl_rlpd/Drawer-v0")
    assert len(rows) > 0
    with pytest.raises(ValueError, match="velocity_band"):
        load_offline((str(out),), ArticulatedEnv("drawer"), EnvConfig(), "swrl_rlpd/Drawer-v0")
    with pytest.raises(ValueError, match="--velocity-band"):
        collect_episodes(CollectConfig(env="swrl_rlpd/Drawer-v0", episodes=1, out=str(out), resume=True),
                         progress=False)
