"""`EnvConfig.object_damping`, the door's task setting: with a door closer's damping the Manual rule
earns R_SK most of the time, and every part of the pipeline (training, offline data, Manual as the
RMP's reference, compare) runs the task with the damping the method was trained in."""

import json

import pytest

from swrl_rlpd.envs.articulated_env import ArticulatedEnv, EnvConfig
from swrl_rlpd.eval.cases import evaluation_cases
from swrl_rlpd.eval.evaluate import PolicySpec, evaluate_method, manual_results, with_task_settings
from swrl_rlpd.pipelines.compare import CompareConfig, compared_env_kwargs

from manual_band import band_fraction

DOOR_CLOSER = 50.0  # N m s, the setting docs/objects.md measures


def test_manual_holds_the_door_band_most_of_the_time_with_a_door_closers_damping():
    authors = band_fraction(ArticulatedEnv("door", config=EnvConfig(randomise=False)))
    closer = band_fraction(ArticulatedEnv("door", config=EnvConfig(randomise=False, object_damping=DOOR_CLOSER)))
    assert closer >= 0.5, f"Manual in the door's band in {closer:.2f} of its steps with {DOOR_CLOSER} N m s"
    assert authors < 0.5  # the authors' 1 N m s: one force step spans the band (docs/objects.md)


def test_object_damping_replaces_the_damping_of_every_case_explicit_ones_too():
    env = ArticulatedEnv("door", config=EnvConfig(object_damping=DOOR_CLOSER))
    case = evaluation_cases("door", "paper")[3]
    env.reset(options={"case": case})
    assert env.model.dof_damping[env.scene.joint_dof] == DOOR_CLOSER
    assert env.case["damping"] == DOOR_CLOSER and case["damping"] == 1.0  # the given case is not changed
    plain = ArticulatedEnv("door")
    plain.reset(options={"case": case})
    assert plain.model.dof_damping[plain.scene.joint_dof] == 1.0


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_a_bad_object_damping_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="object_damping"):
        ArticulatedEnv("door", config=EnvConfig(object_damping=bad))


def test_offline_data_recorded_at_another_damping_is_refused():
    from swrl_rlpd.datasets.shipped import shipped_dataset
    from swrl_rlpd.learners.offline_data import load_offline

    config = EnvConfig(object_damping=5.0)
    env = ArticulatedEnv("handwheel", config=config)
    with pytest.raises(ValueError, match="object_damping"):
        load_offline((str(shipped_dataset("handwheel", "manual")),), env, config, "swrl_rlpd/HandwheelValve-v0")


def test_the_manual_reference_runs_in_the_task_the_method_ran_in(tmp_path):
    # a Manual folder made at the cases' damping is not the reference of a method run at another
    case = evaluation_cases("door", "paper")[:1]
    env_id = "swrl_rlpd/Door-v0"
    plain = evaluate_method(tmp_path, PolicySpec("manual", env_id), case)["per_case"]
    damped_kwargs = with_task_settings({}, {"object_damping": DOOR_CLOSER, "sr_action": "target"})
    assert damped_kwargs["config"].object_damping == DOOR_CLOSER and damped_kwargs["config"].sr_action == "acceleration"
    damped = manual_results(tmp_path, env_id, "door", case, 1, 0, damped_kwargs, None)
    stored = json.loads((tmp_path / "eval" / "door" / "manual" / "results.json").read_text())
    assert stored["env"] == {"object_damping": DOOR_CLOSER}
    assert damped[0]["articulated"] != plain[0]["articulated"]
    # and it is reused, not rerun, for the next method at that damping
    assert manual_results(tmp_path, env_id, "door", case, 1, 0, damped_kwargs, None) == damped
    assert with_task_settings({}, {"sr_action": "target"}) == {}


def test_compare_runs_every_method_at_its_damping_and_refuses_the_ones_that_cannot():
    config = CompareConfig(objects=("door",), methods=("swrl", "vanilla"), object_damping=DOOR_CLOSER)
    assert compared_env_kwargs(config)["config"].object_damping == DOOR_CLOSER
    assert compared_env_kwargs(CompareConfig()) == {}
    for method in ("bc", "cbirrt"):
        with pytest.raises(ValueError, match=f"object-damping: {method}"):
            CompareConfig(objects=("door",), methods=("swrl", method), object_damping=DOOR_CLOSER)
    with pytest.raises(ValueError, match="object-damping must be >= 0"):
        CompareConfig(objects=("door",), methods=("swrl",), object_damping=-2.0)


def test_a_training_run_records_its_damping_for_its_evaluation():
    from swrl_rlpd.learners.presets import env_settings_for
    from swrl_rlpd.learners.swrl_config import SwRLConfig

    assert env_settings_for(SwRLConfig(env="swrl_rlpd/Door-v0", object_damping=DOOR_CLOSER))["object_damping"] == DOOR_CLOSER
    assert "object_damping" not in env_settings_for(SwRLConfig(env="swrl_rlpd/Door-v0"))


def test_demonstrations_collected_at_a_damping_are_mixed_in_only_at_it(tmp_path):
    from swrl_rlpd.collect.collector import CollectConfig, collect_episodes
    from swrl_rlpd.learners.offline_data import load_offline

    out = tmp_path / "door_closer"
    collect_episodes(CollectConfig(env="swrl_rlpd/Door-v0", episodes=1, out=str(out), object_damping=DOOR_CLOSER),
                     progress=False)
    config = EnvConfig(object_damping=DOOR_CLOSER)
    rows = load_offline((str(out),), ArticulatedEnv("door", config=config), config, "swrl_rlpd/Door-v0")
    assert len(rows) == 800  # one 8 s episode at 100 Hz: the door closer's never ends early
    with pytest.raises(ValueError, match="object_damping"):
        load_offline((str(out),), ArticulatedEnv("door"), EnvConfig(), "swrl_rlpd/Door-v0")
    with pytest.raises(ValueError, match="--object-damping"):
        collect_episodes(CollectConfig(env="swrl_rlpd/Door-v0", episodes=1, out=str(out), resume=True), progress=False)
