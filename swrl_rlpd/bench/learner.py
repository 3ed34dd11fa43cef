"""TQC gradient updates per second on CPU, ours against sb3-contrib's TQC configured the same way.

Both learners: batch 256, 5 critics x 25 quantiles (2 dropped per critic), actor and critics
[256, 256], MLP features on the flattened SwRL window (10 x 27 = 270 inputs), 2 continuous actions,
one update = critic + actor + temperature steps and the polyak update, the batch sampled from each
library's own replay buffer. Rounds alternate between the learners (the machine is shared, so each
figure is the best round). `lstm_updates_per_s` is ours with the LSTM(256) window features.
sb3-contrib comes with the `bench` extra; without it only our figures are reported.
`compiled_updates_per_s` (not with --quick) is ours with both losses under `torch.compile` (the
default inductor mode; `compile_s` is the one-off compile time, not counted), to show whether
compiling pays on this CPU.

`threads2_*` (not with --quick): ours and sb3-contrib's MLP learner again with 2 torch threads
each (the machine's two cores), measured the same way, and their ratio `threads2_speedup`: the
same configuration on the whole machine instead of one core.

The FLOP bound: `flops_per_update` is counted by torch's FlopCounterMode over one of our updates
(every matmul, forward and backward); `matmul_gflops` is this core's best rate on the update's
dominant product (the 5-member [256 x 256] x [256 x 256] batched matmul of the critics), measured in
the same rounds; `flop_bound_updates_per_s` is their ratio, the updates/s a learner doing nothing
but those FLOPs at that rate would reach, and `flop_bound_fraction` how much of it ours reaches.
`flop_bound_over_sb3` is that bound over sb3-contrib's rate: the most `speedup` could be in that
run (the machine's matmul rate and sb3-contrib's Python-bound rate drift apart from run to run).
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode
from tensordict import TensorDict

from swrl_rlpd.datasets import schema
from swrl_rlpd.datasets.replay import MixedReplay, online_buffer
from swrl_rlpd.envs.observation import FRAME_SIZE, HISTORY
from swrl_rlpd.learners.tqc import TQCAgent, TQCConfig

BATCH, N_CRITICS, N_QUANTILES, DROP, HIDDEN, N_ACTIONS, FILL = 256, 5, 25, 2, (256, 256), 2, 5_000


def _random_transitions(obs_shape: tuple[int, ...], n: int, gen: torch.Generator) -> TensorDict:
    return TensorDict(
        {
            schema.TD_OBS: torch.rand(n, *obs_shape, generator=gen),
            schema.TD_ACTION: torch.rand(n, N_ACTIONS, generator=gen) * 2 - 1,
            "next": {
                schema.TD_OBS: torch.rand(n, *obs_shape, generator=gen),
                schema.TD_REWARD: torch.rand(n, 1, generator=gen),
                schema.TD_TERMINATED: torch.zeros(n, 1, dtype=torch.bool),
            },
        },
        batch_size=[n],
    )


def _ours(features: str, compiled: bool = False):
    obs_shape = (HISTORY, FRAME_SIZE) if features == "lstm" else (HISTORY * FRAME_SIZE,)
    obs_space = gym.spaces.Box(-1.0, 1.0, obs_shape, dtype=np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (N_ACTIONS,), dtype=np.float32)
    config = TQCConfig(
        n_critics=N_CRITICS, n_quantiles=N_QUANTILES, drop_per_critic=DROP, batch_size=BATCH,
        actor_hidden=HIDDEN, critic_hidden=HIDDEN, features=features, lstm_hidden=256,
    )
    agent = TQCAgent(obs_space, action_space, config, "cpu")
    if compiled:  # the two losses traced whole (no graph breaks); backward through AOTAutograd
        agent.loss.critic_loss = torch.compile(agent.loss.critic_loss)
        agent.loss.actor_loss = torch.compile(agent.loss.actor_loss)
    buffer = online_buffer(FILL)
    buffer.extend(_random_transitions(obs_shape, FILL, torch.Generator().manual_seed(0)))
    replay = MixedReplay(buffer, None, ratio=0.0)

    def step(n: int) -> None:
        for _ in range(n):
            agent.update(replay.sample(BATCH))

    def flops() -> int:
        counter = FlopCounterMode(display=False)
        with counter:
            agent.update(replay.sample(BATCH))
        return int(counter.get_total_flops())

    return step, flops


def _matmul():
    """The critics' hidden-layer product at batch 256: (5 x 256 x 256) @ (5 x 256 x 256) + bias."""
    gen = torch.Generator().manual_seed(0)
    x, w, b = (torch.rand(N_CRITICS, *shape, generator=gen) for shape in ((BATCH, 256), (256, 256), (1, 256)))
    out = torch.empty(N_CRITICS, BATCH, 256)
    flops_each = 2 * N_CRITICS * BATCH * 256 * 256

    def step(n: int) -> None:
        for _ in range(50 * n):
            torch.baddbmm(b, x, w, out=out)

    return step, 50 * flops_each


def _sb3():
    try:
        from sb3_contrib import TQC
        from stable_baselines3.common.logger import configure
    except ImportError:
        return None

    class _Env(gym.Env):  # only its spaces are used
        observation_space = gym.spaces.Box(-1.0, 1.0, (HISTORY * FRAME_SIZE,), dtype=np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (N_ACTIONS,), dtype=np.float32)

        def reset(self, *, seed=None, options=None):
            return self.observation_space.sample(), {}

        def step(self, action):
            return self.observation_space.sample(), 0.0, False, False, {}

    model = TQC(
        "MlpPolicy", _Env(), batch_size=BATCH, buffer_size=FILL, learning_starts=0, top_quantiles_to_drop_per_net=DROP,
        policy_kwargs=dict(n_critics=N_CRITICS, n_quantiles=N_QUANTILES, net_arch=list(HIDDEN)), device="cpu", seed=0,
    )
    model.set_logger(configure(None, []))
    rng = np.random.default_rng(0)
    rb = model.replay_buffer
    shape = rb.observations.shape
    rb.observations[:] = rng.random(shape, dtype=np.float32)
    rb.next_observations[:] = rng.random(shape, dtype=np.float32)
    rb.actions[:] = rng.random(rb.actions.shape, dtype=np.float32) * 2 - 1
    rb.rewards[:] = rng.random(rb.rewards.shape, dtype=np.float32)
    rb.full = True

    def step(n: int) -> None:
        model.train(gradient_steps=n, batch_size=BATCH)

    return step


def _rate(step, n: int) -> float:
    t0 = time.perf_counter()
    step(n)
    return n / (time.perf_counter() - t0)


def _best_rates(learners: dict, n: int, rounds: int) -> dict[str, float]:
    """Each learner's best rate over `rounds` rounds of `n` steps, the learners taking turns in
    every round (the machine is shared), after a warm-up (lazy storage, allocator, first calls)."""
    for step in learners.values():
        step(3)
    best = {k: 0.0 for k in learners}
    for _ in range(rounds):
        for key, step in learners.items():
            best[key] = max(best[key], _rate(step, n))
    return best


def run(quick: bool = False) -> dict:
    """Both learners on 1 torch thread (see train_tqc.THREADS_HELP: the machine is shared)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return _measure(quick)
    finally:
        torch.set_num_threads(threads)


def _measure(quick: bool) -> dict:
    n, rounds = (10, 2) if quick else (40, 3)
    (ours, count_flops), (lstm, _) = _ours("mlp"), _ours("lstm")
    matmul, matmul_flops_per_unit = _matmul()
    learners = {"updates_per_s": ours, "lstm_updates_per_s": lstm, "matmul_units_per_s": matmul}
    sb3 = _sb3()
    if sb3 is not None:
        learners["sb3_updates_per_s"] = sb3
    compile_s = None
    if not quick:
        learners["compiled_updates_per_s"] = _ours("mlp", compiled=True)[0]
        start = time.perf_counter()
        learners["compiled_updates_per_s"](3)  # compiles here, outside the timed rounds
        compile_s = time.perf_counter() - start
    best = _best_rates(learners, n, rounds)
    result: dict = {"batch": BATCH, "critics": f"{N_CRITICS}x{N_QUANTILES} [256, 256]", "torch_threads": torch.get_num_threads()}
    flops = count_flops()
    gflops = best.pop("matmul_units_per_s") * matmul_flops_per_unit / 1e9
    result.update(best)
    bound = gflops * 1e9 / flops
    result.update(flops_per_update=flops, matmul_gflops=gflops, flop_bound_updates_per_s=bound,
                  flop_bound_fraction=best["updates_per_s"] / bound)
    if compile_s is not None:
        result.update(compile_s=compile_s, compiled_speedup=best["compiled_updates_per_s"] / best["updates_per_s"])
    if sb3 is None:
        result["sb3"] = "sb3-contrib not installed (pip install 'swrl-rlpd[bench]'): ours only"
    else:
        result["speedup"] = best["updates_per_s"] / best["sb3_updates_per_s"]
        result["flop_bound_over_sb3"] = bound / best["sb3_updates_per_s"]
    if not quick:
        result.update(_on_two_threads(n, rounds))
    return result


def _on_two_threads(n: int, rounds: int) -> dict:
    """Ours and sb3-contrib's MLP learners with 2 torch threads each, best of alternating rounds."""
    threads = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        learners = {"threads2_updates_per_s": _ours("mlp")[0]}
        sb3 = _sb3()
        if sb3 is not None:
            learners["threads2_sb3_updates_per_s"] = sb3
        best = _best_rates(learners, n, rounds)
    finally:
        torch.set_num_threads(threads)
    if sb3 is not None:
        best["threads2_speedup"] = best["threads2_updates_per_s"] / best["threads2_sb3_updates_per_s"]
    return best
