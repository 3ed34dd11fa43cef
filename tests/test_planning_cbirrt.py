"""The CBiRRT baseline: the held-grasp constraint, planned paths on it, failures reported as such, and
an executed plan turning the default handwheel."""

import math

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("ompl", reason="the planning extra (make install installs it)")

from ompl import util as ou  # noqa: E402

import swrl_rlpd  # noqa: F401,E402
from swrl_rlpd.envs.articulated_env import EnvConfig  # noqa: E402
from swrl_rlpd.planning.baseline import run_attempt  # noqa: E402
from swrl_rlpd.planning.cbirrt import (  # noqa: E402
    PlannerConfig,
    arm_bounds,
    direction_reversals,
    plan,
)
from swrl_rlpd.planning.constraint import CODIM, DIM, N_ARM, HeldGrasp  # noqa: E402
from swrl_rlpd.planning.execute import ExecutionConfig  # noqa: E402

HANDWHEEL = "swrl_rlpd/HandwheelValve-v0"
# OMPL seeds its samplers from the clock unless told otherwise; an attempt can time out, so the tests
# that need a path reset OMPL's seed generator first (each attempt's samplers then draw the same
# numbers on every machine: measured, with this seed the default handwheel is solved by the second
# attempt in about 3 s of the 20 s limit) and try a few attempts
OMPL_SEED = 2
ATTEMPTS = 4


@pytest.fixture(scope="module")
def handwheel():
    env = gym.make(HANDWHEEL, config=EnvConfig(randomise=False))
    env.reset(seed=0)
    yield env
    env.close()


def _plan_until_success(held, config):
    ou.RNG.setSeed(OMPL_SEED)  # OMPL logs that sampling has started already; the reset still holds
    for seed in range(ATTEMPTS):
        result = plan(held, config, seed=seed)
        if result.success:
            return result
    pytest.fail(f"no path in {ATTEMPTS} attempts of {config.time_limit} s (last status {result.status})")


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


def test_every_waypoint_of_a_path_satisfies_the_constraint_within_tolerance(handwheel):
    held = HeldGrasp(handwheel.unwrapped)
    config = PlannerConfig(time_limit=20.0, tolerance=1e-4)
    result = _plan_until_success(held, config)
    path = result.path
    assert path.shape[1] == DIM and len(path) >= 2
    np.testing.assert_allclose(path[0], held.start, atol=1e-9)
    errors = [held.constraint_error(x) for x in path]
    assert max(errors) <= config.tolerance  # 0.1 mm and ~1e-4 rad of the held grasp
    low, high = arm_bounds(config.joint_limit)
    assert np.all(path[:, :N_ARM] >= low) and np.all(path[:, :N_ARM] <= high)
    assert path[-1, N_ARM] >= result.target > held.start[N_ARM]
    assert not any(held.in_collision(x) for x in path)


def test_a_plan_that_cannot_finish_is_a_failure_not_an_error(handwheel):
    held = HeldGrasp(handwheel.unwrapped)
    # a full turn and a half is beyond the object bound (one turn): refused by name
    with pytest.raises(ValueError, match="target"):
        plan(held, PlannerConfig(time_limit=1.0, target=3 * math.pi))
    # almost a full turn is within the bound but beyond what the arm can hold (the reach probe
    # stops near 285 deg): the attempt ends at its time limit with OMPL's status and no path
    result = plan(held, PlannerConfig(time_limit=2.0, target=math.radians(355.0)))
    assert not result.success
    assert result.status != "Exact solution"
    assert result.path.shape == (0, DIM) and result.reversals == 0


def test_the_executed_plan_turns_the_default_handwheel(handwheel):
    case = dict(handwheel.unwrapped.case)
    ou.RNG.setSeed(OMPL_SEED)
    for attempt in range(ATTEMPTS):
        row, traces = run_attempt(handwheel, case, 0, attempt, PlannerConfig(time_limit=20.0), ExecutionConfig())
        if row["plan_success"]:
            break
    assert row["plan_success"], f"no path in {ATTEMPTS} attempts"
    # the valve turns most of the planned angle under the controller, the grasp holding throughout
    assert row["termination"] == "path_end"
    assert row["articulated"] > 0.8 * row["target"] > 90.0
    assert len(traces["joint_pos"]) == row["steps"] + 1


def test_direction_reversals_ignore_jitter_below_the_threshold():
    assert direction_reversals([0.0, 1.0, 2.0, 1.5, 3.0, 2.0, 2.9, 0.0], 0.1) == 5
    assert direction_reversals([0.0, 0.05, 0.0, 0.05, 1.0], 0.1) == 0
    assert direction_reversals([0.0], 0.1) == 0
