"""The evaluation protocol: metrics, the case sets, and reproducible parallel evaluation."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest
from tiny_agent import TINY

from swrl_rlpd.envs.objects import get_object
from swrl_rlpd.eval import metrics
from swrl_rlpd.eval.cases import evaluation_cases
from swrl_rlpd.eval.evaluate import PolicySpec, eval_dir, evaluate_method, read_results
from swrl_rlpd.learners.presets import agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig

ENV = "swrl_rlpd/HandwheelValve-v0"


def test_rmp_is_relative_to_manual_per_case_and_clipped():
    theta = np.array([150.0, 300.0, 10.0, 0.0, 5.0])
    manual = np.array([100.0, 100.0, 100.0, 0.0, 0.0])
    np.testing.assert_allclose(metrics.rmp(theta, manual), [50.0, 100.0, -90.0, 0.0, 100.0])
    with pytest.raises(ValueError, match="one Manual result per case"):
        metrics.rmp(theta, manual[:2])


def test_episode_metrics_units_and_aggregate():
    m = metrics.episode_metrics([0.1, 0.6, 0.1 + math.pi], [0.05, 0.04, 0.03], "time_limit", 0.01, False, 2.0, 3.0)
    assert m["articulated"] == pytest.approx(180.0)
    assert m["episode_time_s"] == pytest.approx(0.02) and m["steps"] == 2
    assert m["manipulability_min"] == pytest.approx(0.03)
    d = metrics.episode_metrics([0.0, 0.25], [0.1, 0.1], "grasp_lost", 0.01, True, 0.0, 0.0)
    assert d["articulated"] == pytest.approx(0.25)  # metres stay metres
    s = metrics.aggregate([m, d], [m, m])
    assert s["n_cases"] == 2 and s["terminations"] == {"time_limit": 1, "grasp_lost": 1}
    assert s["rmp_mean"] == pytest.approx((0.0 + (0.25 - 180.0) / 180.0 * 100.0) / 2)


@pytest.mark.parametrize("name", ["handwheel", "lever", "door", "drawer"])
def test_paper_case_sets_are_reproducible_and_in_range(name):
    cases = evaluation_cases(name, "paper", seed=0)
    assert cases == evaluation_cases(name, "paper", seed=0)
    assert cases != evaluation_cases(name, "paper", seed=1) or name == "door"
    assert len(cases) == get_object(name).paper_cases == {"handwheel": 120, "lever": 120, "door": 10, "drawer": 10}[name]
    decl = get_object(name)
    for case in cases:
        assert set(case) == set(decl.case_keys)
        for key, (lo, hi) in decl.ranges.items():
            assert lo - 1e-9 <= case[key] <= hi + 1e-9
    if name == "drawer":
        assert sorted({c["drawer"] for c in cases}) == [1, 2, 3, 4]
    if name == "door":
        frictions = [c["frictionloss"] for c in cases]
        assert len(set(frictions)) == 10 and frictions == sorted(frictions)
    if name in ("handwheel", "lever"):  # several parameters vary together
        varied = [k for k in decl.case_keys if len({round(c[k], 9) for c in cases}) > 1]
        assert len(varied) >= 4


def test_same_checkpoint_same_cases_same_numbers(tmp_path):
    run = tmp_path / "run"
    SwRLTrainer(
        "swrl",
        SwRLConfig(env=ENV, steps=30, out=str(run), learning_starts=10, update_every=1, updates_per_round=1, quiet=True),
        agent_config_for("cpu", **TINY),
    ).train()
    cases = evaluation_cases("handwheel", 2, seed=3)
    spec = PolicySpec("swrl", ENV, str(run / "checkpoint"))
    first = evaluate_method(run, spec, cases, workers=1)
    folder = eval_dir(run, "handwheel", "swrl")
    saved_first = read_results(folder)
    second = evaluate_method(run, spec, cases, workers=2)  # the worker-pool path, same numbers
    assert first["per_case"] == second["per_case"]
    assert first["summary"] == second["summary"]
    assert saved_first["per_case"] == read_results(folder)["per_case"]
    # the evaluated cases and Manual's results on exactly those cases are in the run folder
    assert json.loads((folder / "cases.json").read_text())["cases"] == cases
    manual = read_results(eval_dir(run, "handwheel", "manual"))
    assert len(manual["per_case"]) == 2
    theta, theta_m = ([c["articulated"] for c in r] for r in (first["per_case"], manual["per_case"]))
    np.testing.assert_allclose([c["rmp"] for c in first["per_case"]], metrics.rmp(theta, theta_m))
    traces = json.loads((folder / "traces.json").read_text())
    assert len(traces) == 2 and len(traces[0]["joint_pos"]) == first["per_case"][0]["steps"] + 1


def test_bad_method_and_missing_checkpoint_are_refused():
    with pytest.raises(ValueError, match="unknown method"):
        PolicySpec("ppo", ENV, "x")
    with pytest.raises(ValueError, match="needs a checkpoint"):
        PolicySpec("swrl", ENV)


def test_stochastic_evaluation_samples_where_the_deterministic_one_repeats_on_a_stuck_state():
    import torch

    from swrl_rlpd.learners.swrl_policy import SwRLPolicy, build_agents

    env = gym.make(ENV)
    torch.manual_seed(0)
    agents = build_agents(("sk", "sr"), env, agent_config_for("cpu", **TINY), torch.device("cpu"))
    obs, _ = env.reset(seed=0)  # the window at reset: every frame the same, as on a stuck object
    stuck = np.tile(obs[-1], (obs.shape[0], 1))
    deterministic = SwRLPolicy(agents, env, deterministic=True)
    stochastic = SwRLPolicy(agents, env, deterministic=False)
    det = [deterministic.act(stuck) for _ in range(40)]
    sto = [stochastic.act(stuck) for _ in range(40)]
    assert len({a["force"] for a in det}) == 1 and len({tuple(a["redundant"]) for a in det}) == 1
    assert len({a["force"] for a in sto}) > 1 and len({tuple(a["redundant"]) for a in sto}) > 1
    spec = PolicySpec("swrl", ENV, "ckpt", stochastic=True)
    assert spec.label == "swrl-stochastic" and PolicySpec("swrl", ENV, "ckpt").label == "swrl"
    with pytest.raises(ValueError, match="--stochastic applies to the RL methods"):
        PolicySpec("manual", ENV, stochastic=True)
