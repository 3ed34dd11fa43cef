"""The CBiRRT baseline: the held-grasp constraint, planned paths on it, failures reported as such, an
executed plan turning the default handwheel, and seeded attempts giving the same path again."""

import math
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("ompl", reason="the planning extra (make install installs it)")

import swrl_rlpd  # noqa: F401,E402
from swrl_rlpd.envs.cases import load_cases  # noqa: E402
from swrl_rlpd.planning.baseline import attempt_in_fresh_process  # noqa: E402
from swrl_rlpd.planning.cbirrt import (  # noqa: E402
    PlannerConfig,
    arm_bounds,
    attempt_seed,
    direction_reversals,
    plan,
)
from swrl_rlpd.planning.constraint import CODIM, DIM, N_ARM, HeldGrasp  # noqa: E402
from swrl_rlpd.planning.execute import ExecutionConfig  # noqa: E402

HANDWHEEL = "swrl_rlpd/HandwheelValve-v0"
DEFAULT_CASE = Path(__file__).resolve().parents[1] / "results" / "cbirrt_cpu" / "handwheel_default_case.json"
# OMPL takes a seed only in a fresh process, so every attempt here that needs a path runs in one.
# Measured: run seed SOLVED_RUN_SEED's first attempt on the default handwheel case is solved (in
# about SOLVED_PLAN_S s of planning beside two training runs on 2 cores), well within the limit;
# most seeds time out at this limit
SOLVED_RUN_SEED, SOLVED_PLAN_S = 1, 7
TIME_LIMIT = 20.0


@pytest.fixture(scope="module")
def case():
    return load_cases(DEFAULT_CASE, "handwheel")[0]


@pytest.fixture(scope="module")
def handwheel(case):
    env = gym.make(HANDWHEEL)
    env.reset(seed=0, options={"case": case})  # as an attempt resets it
    yield env
    env.close()


def _solved_attempt(case):
    return attempt_in_fresh_process(HANDWHEEL, case, 0, attempt_seed(SOLVED_RUN_SEED, 0, 0),
                                    PlannerConfig(time_limit=TIME_LIMIT), ExecutionConfig())


@pytest.fixture(scope="module")
def solved(case):
    row, traces, path = _solved_attempt(case)
    assert row["plan_success"], f"the seeded attempt did not solve within {TIME_LIMIT} s: {row['plan_status']}"
    return row, traces, path


def test_constraint_holds_at_the_start_and_its_jacobian_is_exact(handwheel):
    held = HeldGrasp(handwheel.unwrapped)
    assert held.constraint_error(held.start) < 1e-9  # the grasp is measured from the reset state
    x = held.start + np.random.default_rng(0).normal(0.0, 0.1, DIM)
    jac, numeric = np.zeros((CODIM, DIM)), np.zeros((CODIM, DIM))
    held.jacobian(x, jac)
    plus, minus = np.zeros(CODIM), np.zeros(CODIM)
    for k in range(DIM):
        step = np.zeros(DIM)
        step[k] = 1e-6
        held.residual(x + step, plus)
        held.residual(x - step, minus)
        numeric[:, k] = (plus - minus) / 2e-6
    np.testing.assert_allclose(jac, numeric, atol=1e-7)
    assert not held.in_collision(held.start)


def test_every_waypoint_of_a_path_satisfies_the_constraint_within_tolerance(handwheel, solved):
    row, _, path = solved
    held = HeldGrasp(handwheel.unwrapped)
    config = PlannerConfig()
    assert row["reproducible"] and row["planning_time_s"] <= TIME_LIMIT
    assert path.shape[1] == DIM and len(path) == row["path_states"] >= 2
    np.testing.assert_allclose(path[0], held.start, atol=1e-9)
    errors = [held.constraint_error(x) for x in path]
    assert max(errors) <= config.tolerance  # 0.1 mm and ~1e-4 rad of the held grasp
    low, high = arm_bounds(config.joint_limit)
    assert np.all(path[:, :N_ARM] >= low) and np.all(path[:, :N_ARM] <= high)
    assert math.degrees(path[-1, N_ARM] - held.start[N_ARM]) >= row["target"] > 0
    assert not any(held.in_collision(x) for x in path)


def test_the_executed_plan_turns_the_default_handwheel(solved):
    row, traces, _ = solved
    # the valve turns most of the planned angle under the controller, the grasp holding throughout
    assert row["termination"] == "path_end"
    assert row["articulated"] > 0.8 * row["target"] > 90.0
    assert len(traces["joint_pos"]) == row["steps"] + 1


def test_the_same_attempt_seed_plans_the_same_path_again(case, solved):
    row, traces, path = solved
    again_row, again_traces, again_path = _solved_attempt(case)
    np.testing.assert_array_equal(again_path, path)
    for key in ("plan_success", "plan_status", "path_length", "planned_reversals", "articulated", "steps"):
        assert again_row[key] == row[key], key
    assert again_traces == traces  # the execution is deterministic too


def test_attempt_seeds_differ_by_run_case_and_attempt_and_refuse_negatives():
    seeds = {attempt_seed(s, i, k) for s in range(3) for i in range(3) for k in range(3)}
    assert len(seeds) == 27 and all(1 <= s < 2**32 for s in seeds)
    assert attempt_seed(1, 2, 3) == attempt_seed(1, 2, 3)
    with pytest.raises(ValueError, match="attempt must be >= 0"):
        attempt_seed(0, 0, -1)


def test_a_plan_that_cannot_finish_is_a_failure_not_an_error(handwheel):
    held = HeldGrasp(handwheel.unwrapped)
    # a full turn and a half is beyond the object bound (one turn): refused by name
    with pytest.raises(ValueError, match="target"):
        plan(held, PlannerConfig(time_limit=1.0, target=3 * math.pi))
    with pytest.raises(ValueError, match="seed must be >= 1"):
        plan(held, PlannerConfig(time_limit=1.0), seed=0)
    # almost a full turn is within the bound but beyond what the arm can hold (the reach probe
    # stops near 285 deg): the attempt ends at its time limit with OMPL's status and no path
    result = plan(held, PlannerConfig(time_limit=2.0, target=math.radians(355.0)))
    assert not result.success
    assert result.status != "Exact solution"
    assert result.path.shape == (0, DIM) and result.reversals == 0
    # OMPL has sampled in this process already: a second attempt here cannot be seeded, and says so
    assert not plan(held, PlannerConfig(time_limit=0.5, target=math.radians(355.0)), seed=5).reproducible


def test_an_attempt_past_its_hard_limit_is_killed_and_reported_as_a_failure(case):
    began = time.perf_counter()
    row, traces, path = attempt_in_fresh_process(HANDWHEEL, case, 0, 1, PlannerConfig(time_limit=30.0),
                                                 ExecutionConfig(), hard_limit=0.5)
    assert time.perf_counter() - began < 10.0  # not the 30 s planning limit
    assert not row["plan_success"] and "hard time limit" in row["plan_status"]
    assert row["termination"] == "plan_failed" and row["articulated"] == 0.0
    assert path.shape == (0, DIM) and traces == {"joint_pos": [], "manipulability": []}


def test_an_error_in_an_attempt_is_raised_with_its_traceback(case):
    with pytest.raises(RuntimeError, match="NoSuchEnv"):
        attempt_in_fresh_process("swrl_rlpd/NoSuchEnv-v0", case, 0, 1, PlannerConfig(time_limit=1.0), ExecutionConfig())


def test_direction_reversals_ignore_jitter_below_the_threshold():
    assert direction_reversals([0.0, 1.0, 2.0, 1.5, 3.0, 2.0, 2.9, 0.0], 0.1) == 5
    assert direction_reversals([0.0, 0.05, 0.0, 0.05, 1.0], 0.1) == 0
    assert direction_reversals([0.0], 0.1) == 0
