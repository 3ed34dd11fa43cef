"""The envs are tuned so the paper's Manual rule works: force up below the velocity band, down above
it, the large decrease near joint limits, S_R held (the shipped rule, policies/manual.py)."""

import math

import numpy as np
import pytest

from swrl_rlpd.bench.env import run as bench_run
from swrl_rlpd.envs.articulated_env import ArticulatedEnv, EnvConfig
from swrl_rlpd.envs.cases import sample_case
from swrl_rlpd.eval.cases import evaluation_cases, is_feasible
from swrl_rlpd.policies.manual import ManualPolicy

EARLY_STEPS = 10  # policy steps (0.1 s) in which no evaluation case may end


def manual_episode(env, **reset_kwargs):
    policy = ManualPolicy(env)
    obs, info = env.reset(**reset_kwargs)
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        if terminated or truncated:
            return info


def test_manual_rule_turns_the_handwheel_past_120_degrees_on_average():
    env = ArticulatedEnv("handwheel")
    angles = [manual_episode(env, seed=seed)["joint_pos"] for seed in range(10)]
    assert np.mean(angles) > math.radians(120)


def test_manual_controller_opens_the_default_drawer_to_its_end_stop_as_a_success():
    env = ArticulatedEnv("drawer", config=EnvConfig(randomise=False))
    policy = ManualPolicy(env)
    obs, info = env.reset(seed=0)
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
    assert terminated and not truncated
    assert info["termination"] == "object_limit" and info["success"]
    assert abs(info["joint_pos"] - 0.5) < 0.02  # the slide's upper limit
    assert info["reward_sk"] != env.config.terminal_reward and info["reward_sr"] != env.config.terminal_reward
    assert reward == info["reward_sk"] + info["reward_sr"] > 0


@pytest.mark.parametrize("name", ["handwheel", "lever", "door", "drawer"])
def test_evaluation_cases_survive_their_first_steps_under_the_manual_controller(name):
    env = ArticulatedEnv(name)
    policy = ManualPolicy(env)
    for case in evaluation_cases(name, 6, seed=0):
        obs, _ = env.reset(options={"case": case})
        for _ in range(EARLY_STEPS):
            obs, _, terminated, _, info = env.step(policy.act(obs))
            assert not terminated, f"{name} case {case} ended with {info['termination']!r}"


def test_evaluation_cases_are_the_feasible_draws_in_order():
    # the first handwheel draw of seed 0 starts beyond the joint limits (it ended every method's
    # episode on its first step): the set skips it and keeps the feasible draws in draw order
    env = ArticulatedEnv("handwheel")
    rng = np.random.default_rng(0)
    draws = [sample_case(env.decl, rng) for _ in range(12)]
    assert not is_feasible(env, draws[0])
    feasible = [case for case in draws if is_feasible(env, case)]
    assert evaluation_cases("handwheel", 6, seed=0) == feasible[:6]


def test_manual_rule_reaches_the_velocity_band():
    # within about a second the rule's force brings the default handwheel into its band
    env = ArticulatedEnv("handwheel", config=EnvConfig(randomise=False, time_limit=1.5))
    policy = ManualPolicy(env)
    obs, info = env.reset(seed=0)
    in_band = []
    for _ in range(150):
        obs, _, _, _, info = env.step(policy.act(obs))
        in_band.append(info["reward_sk"] == 1.0)
    assert any(in_band[:120]) and np.mean(in_band[-50:]) > 0.5


def test_env_benchmark_reports_every_object():
    result = bench_run(quick=True)
    for name in ("handwheel", "lever", "door", "drawer"):
        for key in ("env_steps_per_s", "physics_bound_steps_per_s", "ratio", "ratio_min", "ratio_max"):
            assert math.isfinite(result[f"{name}.{key}"]) and result[f"{name}.{key}"] > 0, f"{name}.{key}"
        assert result[f"{name}.ratio_min"] <= result[f"{name}.ratio"] <= result[f"{name}.ratio_max"]
    assert {"env_steps_per_s", "physics_bound_steps_per_s", "ratio"} <= set(result)


def test_the_no_cut_diagnostic_keeps_to_the_band_where_the_rule_cuts():
    """`manual-nocut` (policies/manual.py) differs from the rule only past the near-limit threshold,
    one frame at a time and over a batch, and is evaluated as a rule: no checkpoint, no Table I column."""
    import torch

    from swrl_rlpd.envs.observation import JOINT_VEL_ESTIMATE, Q_NORM
    from swrl_rlpd.eval.evaluate import PolicySpec, make_policy
    from swrl_rlpd.methods import TABLE_I_NAMES

    env = ArticulatedEnv("handwheel")
    rule, nocut = ManualPolicy(env), make_policy(PolicySpec("manual-nocut", "swrl_rlpd/HandwheelValve-v0"), env)
    obs, _ = env.reset(seed=0)
    frames = np.repeat(obs[-1][None], 3, axis=0)
    frames[:, JOINT_VEL_ESTIMATE.start] = [0.0, np.mean(rule.velocity_band), 10.0]  # below, in, above the band
    past = frames.copy()
    past[:, Q_NORM.start + 3] = np.float32(rule.near_limit_threshold) + np.float32(1e-3)
    c = rule.choices
    assert [rule.force_index(f) for f in past] == [c["cut"]] * 3
    assert [nocut.force_index(f) for f in past] == [c["up"], c["hold"], c["down"]]
    assert [nocut.force_index(f) for f in frames] == [rule.force_index(f) for f in frames]
    assert nocut.force_indices(torch.from_numpy(past)).tolist() == [c["up"], c["hold"], c["down"]]
    assert "manual-nocut" not in TABLE_I_NAMES and "manual" in TABLE_I_NAMES
