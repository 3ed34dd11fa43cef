"""CBiRRT on OMPL: projection-based constrained RRT-Connect in (arm q1..q7, object joint coordinate).

The state space is OMPL's ProjectedStateSpace over the held-grasp constraint (constraint.py): every
state the trees grow is projected onto the manifold where the TCP holds the handle, which is how
CBiRRT (Berenson et al.) treats a Task Space Region chain. Bounds: the arm joints within the
near-limit threshold the Manual rule backs off at (so tracking noise does not reach the env's
joint-limit termination), the object joint within its range up to the env's end stop. The state
validity checker rejects states off the manifold (a goal sample that did not converge) and states
where a robot geom penetrates anything but the grasp. The goal region is the object joint at or past
a target; RRT-Connect grows its goal tree from IK samples of that region.

The default target is "as far as the arm can turn it": an IK continuation from the start along the
object joint (`reach_probe`) until the IK misses the pose, leaves the bounds or collides.

Seeding: an attempt's seed drives the goal samples (numpy) and OMPL's samplers. OMPL draws every
sampler's seed from one process-wide generator that takes a seed only before its first sampler
exists (measured with ompl 2.0.1: a later `RNG.setSeed` logs "Random number generation already
started" and `RNG.getSeed` keeps the first seed), so only the first attempt planned in a process is
reproducible, and `PlanResult.reproducible` says which; baseline.py plans each attempt in a fresh
process. A reproducible attempt returns the same path wherever it finishes within its time limit and
its simplification converges within its own (the trees grow in the same order; only how far they get
before a limit depends on the CPU).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou

from swrl_rlpd.envs.grasp import solve_ik
from swrl_rlpd.envs.robot import Q_MAX, Q_MIN
from swrl_rlpd.planning.constraint import DIM, N_ARM, GraspConstraint, HeldGrasp

# an unlimited joint (the handwheel) is planned within a quarter turn back and one turn forward
UNLIMITED_BACK, UNLIMITED_FORWARD = math.pi / 2, 2 * math.pi


@dataclass
class PlannerConfig:
    time_limit: float = 60.0  # s of planning (RRT-Connect's solve) per attempt
    tolerance: float = 1e-4  # |F(x)| every planned state satisfies (m and rad; constraint.py)
    delta: float = 0.05  # ProjectedStateSpace step between projected states (ambient units, rad)
    joint_limit: float = 0.92  # normalised |q| bound on the arm (the env's near-limit threshold)
    target: float | None = None  # how far past the start the goal region begins (rad or m); None: reach_probe
    probe_step: float = 0.05  # rad or m per step of the reach probe
    goal_band: float = 0.1  # goal samples draw the object coordinate from [target, target + band]
    simplify_time: float = 1.0  # s of OMPL path simplification after a solution (0: none)
    reversal_threshold: float = math.radians(1.0)  # rad or m of backward motion that counts as a reversal


@dataclass
class PlanResult:
    success: bool
    reproducible: bool  # OMPL's samplers were seeded by this attempt's seed (the process's first plan)
    status: str  # OMPL's planner status
    planning_time_s: float
    target: float  # object coordinate where the goal region begins
    path: np.ndarray  # (N, 8) states (arm q, object coordinate); empty on failure
    path_length: float  # ambient (joint-space) length of the path
    reversals: int  # direction reversals of the object joint along the path


def attempt_seed(seed: int, case: int, attempt: int) -> int:
    """The seed of attempt `attempt` on case `case` of a run seeded `seed`, in [1, 2**32 - 1] (OMPL
    ignores 0); independent streams for neighbouring (seed, case, attempt)."""
    for name, value in (("seed", seed), ("case", case), ("attempt", attempt)):
        if value < 0:
            raise ValueError(f"{name} must be >= 0 to derive an attempt seed, got {value}")
    return int(np.random.SeedSequence((seed, case, attempt)).generate_state(1)[0]) % (2**32 - 1) + 1


_ompl_seeded = False  # whether this process has seeded OMPL's generator (then sampled from it)


def _seed_ompl(seed: int) -> bool:
    """Seed OMPL's samplers with `seed` if this is the process's first attempt; whether it was."""
    global _ompl_seeded
    if _ompl_seeded:
        return False
    ou.RNG.setSeed(seed)
    _ompl_seeded = True
    return True


def direction_reversals(values, threshold: float) -> int:
    """How often a coordinate turns back by more than `threshold` from its furthest point in the
    current direction (hysteresis, so numerical jitter along a path does not count)."""
    values = np.asarray(values, dtype=float)
    reversals, direction = 0, 0
    extreme = values[0] if values.size else 0.0
    for v in values[1:]:
        if direction == 0:
            if abs(v - extreme) > threshold:
                direction, extreme = (1 if v > extreme else -1), v
        elif (v - extreme) * direction > 0:
            extreme = v  # further along the current direction
        elif abs(v - extreme) > threshold:
            reversals, direction, extreme = reversals + 1, -direction, v
    return reversals


def arm_bounds(joint_limit: float) -> tuple[np.ndarray, np.ndarray]:
    mid, half = 0.5 * (Q_MIN + Q_MAX), 0.5 * (Q_MAX - Q_MIN)
    return mid - joint_limit * half, mid + joint_limit * half


def object_bounds(held: HeldGrasp) -> tuple[float, float]:
    theta0 = float(held.start[N_ARM])
    if held.object_range is not None:
        # the closed door rests a fraction of a millimetre inside its stop's soft contact
        return min(held.object_range[0], theta0), held.object_range[1]
    return theta0 - UNLIMITED_BACK, theta0 + UNLIMITED_FORWARD


class _Checker:
    """State validity: inside the bounds, on the manifold, and free of collisions."""

    def __init__(self, held: HeldGrasp, low: np.ndarray, high: np.ndarray, tolerance: float):
        self.held, self.low, self.high, self.tolerance = held, low, high, tolerance

    def valid(self, x: np.ndarray) -> bool:
        if np.any(x < self.low) or np.any(x > self.high):
            return False
        return self.held.constraint_error(x) <= self.tolerance and not self.held.in_collision(x)

    def __call__(self, state) -> bool:
        return self.valid(np.array([state[i] for i in range(DIM)]))


def reach_probe(held: HeldGrasp, checker: _Checker, step: float) -> np.ndarray:
    """The state with the furthest object coordinate that an IK continuation from the start reaches
    in the opening direction while the states stay valid."""
    x = held.start.copy()
    while x[N_ARM] + step <= checker.high[N_ARM]:
        theta = x[N_ARM] + step
        pos, rot = held.grasp_world(theta)
        q, _ = solve_ik(held.model, held.data, held.robot, pos, rot, x[:N_ARM])
        candidate = np.concatenate([q, [theta]])
        if not checker.valid(candidate):
            break
        x = candidate
    return x


class ObjectJointGoal(ob.GoalSampleableRegion):
    """The object joint at or past `target`. The first sample is `first` when it is a valid goal
    state (the reach probe's end, connected to the start through the probe's IK path); the others
    are IK solutions seeded around its posture, which can lie on other self-motion branches."""

    def __init__(self, si, held: HeldGrasp, checker: _Checker, constraint: GraspConstraint, target: float,
                 band: float, first: np.ndarray, rng: np.random.Generator, tries: int = 10):
        super().__init__(si)
        self.setThreshold(0.0)
        self.held, self.checker, self.constraint = held, checker, constraint
        self.target, self.band, self.rng, self.tries = target, band, rng, tries
        self.seed_q = first[:N_ARM].copy()
        self._first = first if first[N_ARM] >= target and checker.valid(first) else None

    def distanceGoal(self, state) -> float:
        return max(0.0, self.target - state[N_ARM])

    def sampleGoal(self, state) -> None:
        if self._first is not None:
            state.copy(self._first.tolist())
            self._first = None
            return
        high = min(self.target + self.band, self.checker.high[N_ARM])
        x = None
        for _ in range(self.tries):
            theta = self.rng.uniform(self.target, high)
            seed = np.clip(self.seed_q + self.rng.normal(0.0, 0.5, N_ARM), self.checker.low[:N_ARM],
                           self.checker.high[:N_ARM])
            pos, rot = self.held.grasp_world(theta)
            q, _ = solve_ik(self.held.model, self.held.data, self.held.robot, pos, rot, seed)
            x = np.concatenate([q, [theta]])
            self.constraint.project(x)  # to OMPL's tolerance (the IK stops at 1e-5 on the error)
            if x[N_ARM] >= self.target and self.checker.valid(x):
                break
        # an unconverged sample is still written: RRT-Connect checks validity and draws again
        state.copy(x.tolist())

    def maxSampleCount(self) -> int:
        return 1000


def plan(held: HeldGrasp, config: PlannerConfig, seed: int = 1) -> PlanResult:
    """One planning attempt from the held start, seeded by `seed` (> 0; see the module's note on
    reproducibility); a failure (no exact solution within the time limit) is a PlanResult with
    success False, not an exception."""
    if seed < 1:
        raise ValueError(f"the attempt seed must be >= 1 (OMPL ignores 0), got {seed}")
    ou.setLogLevel(ou.LOG_WARN)
    low_q, high_q = arm_bounds(config.joint_limit)
    low_o, high_o = object_bounds(held)
    low, high = np.append(low_q, low_o), np.append(high_q, high_o)
    checker = _Checker(held, low, high, config.tolerance)
    if not checker.valid(held.start):
        raise ValueError(f"the start state is invalid (outside the bounds, off the grasp or in collision): {held.start.tolist()}")
    # a given target seeds the goal samples from the start posture
    first = held.start if config.target is not None else reach_probe(held, checker, config.probe_step)
    target = float(first[N_ARM]) if config.target is None else float(held.start[N_ARM] + config.target)
    if not held.start[N_ARM] < target <= high_o:
        raise ValueError(f"target {target:.4g} must lie above the start {held.start[N_ARM]:.4g} and within the "
                         f"object's bound {high_o:.4g}")

    reproducible = _seed_ompl(seed)  # before any OMPL object that could draw a sampler seed
    ambient = ob.RealVectorStateSpace(DIM)
    bounds = ob.RealVectorBounds(DIM)
    for i in range(DIM):
        bounds.setLow(i, float(low[i]))
        bounds.setHigh(i, float(high[i]))
    ambient.setBounds(bounds)
    constraint = GraspConstraint(held, config.tolerance)
    space = ob.ProjectedStateSpace(ambient, constraint)
    space.setDelta(config.delta)
    si = ob.ConstrainedSpaceInformation(space)
    setup = og.SimpleSetup(si)
    setup.setStateValidityChecker(checker)
    start = space.allocState()
    start.copy(held.start.tolist())
    setup.setStartState(start)
    setup.setGoal(ObjectJointGoal(si, held, checker, constraint, target, config.goal_band, first,
                                  np.random.default_rng(seed)))
    setup.setPlanner(og.RRTConnect(si))
    setup.setup()
    began = time.perf_counter()
    status = setup.solve(config.time_limit)
    planning_time = time.perf_counter() - began
    success = bool(setup.haveExactSolutionPath())
    if not success:
        return PlanResult(False, reproducible, status.asString(), planning_time, target, np.zeros((0, DIM)), 0.0, 0)
    if config.simplify_time > 0:
        setup.simplifySolution(config.simplify_time)
    path = setup.getSolutionPath()
    path.interpolate()
    states = np.array([[path.getState(k)[i] for i in range(DIM)] for k in range(path.getStateCount())])
    return PlanResult(
        True, reproducible, status.asString(), planning_time, target, states, float(path.length()),
        direction_reversals(states[:, N_ARM], config.reversal_threshold),
    )
