"""`swrl-rlpd bench train`: SwRL training speed on CPU with both policies updating (cpu preset,
handwheel valve, shipped Manual data mixed 1:1), and where the time goes; measured side by side
in one run: the two policies' updates in parallel processes (the default on CPU: S_K's in a
learner process, S_R's in the trainer's), in a thread each, and one after the other, in 3 passes
of 1,500 env steps (1 of 600 with --quick), the order rotated from pass to pass; then both
parallel designs once with `act_while_learning`.

The machine's pace drifts by 5-15 % within minutes, more than the designs differ, so every figure
is a median over the passes and every speedup pairs a parallel run with the sequential run of its
own pass. Keys (of the default design, learner processes, unless prefixed):
`train_env_steps_per_s` (env steps per wall second of the training loop, updates included),
`sequential_env_steps_per_s`, `process_env_steps_per_s`, `thread_env_steps_per_s`,
`sequential_spread` (the fastest sequential pass over the slowest), `parallel_speedup` (the
default design over sequential), `process_speedup`, `thread_speedup` (and each pass's in
`*_speedup_passes`), `overlap_thread_env_steps_per_s` / `overlap_process_env_steps_per_s` and
their `overlap_*_speedup` against the median sequential rate (`act_while_learning`: the env steps
of the next round run while the learners update),
`sim_fraction` (share of the loop's time in `env.step`), `learn_fraction` (gradient
updates), `act_fraction` (the two actors choosing actions), `ms_per_update_pair` (one gradient
update of each policy, batch sampling included; wall time, so parallel updates count once),
`hours_per_100k_steps`. Learning starts after 256 steps, so most of the run updates.

Why the speedup stops where it does: after each pass's sequential run each policy's update alone is
timed on its own replay (`sk_ms_per_update`, `sr_ms_per_update`, from the first pass; one thread,
nothing beside it), and `parallel_bound` is what running the two learners side by side can give
when the env loop waits for the slower one, with no contention between them: (rest + K + R) /
(rest + max(K, R)) per round, K and R the two policies' updates of a round, `rest` the round's
acting, simulation and bookkeeping. `contention` is the first parallel run's learning time per
round over max(K, R): 1 when the two learners do not slow each other down (memory bandwidth, the
GIL in threads).

What the machine itself allows: the same two update loops again, each in a forked process of its
own, started together (`concurrent_sk_ms_per_update`, `concurrent_sr_ms_per_update`): no GIL, no
pipe, no env loop, nothing shared but the hardware. `machine_contention` is the slower of them
over max(K, R) and `machine_bound` is `parallel_bound` with those concurrent times: the speedup no
two-learner design can pass on this machine, since any of them runs at least these two loops side
by side. Both bounds are medians over the passes, each pass measuring its own
(`machine_bound_passes`), since the two virtual cores do not always give twice one core's work;
`of_machine_bound_passes` is the default design's speedup over its pass's `machine_bound`.
"""

from __future__ import annotations

import multiprocessing as mp
import statistics
import tempfile
import time
from pathlib import Path

import torch

from swrl_rlpd.learners.presets import agent_config_for
from swrl_rlpd.learners.swrl import SwRLTrainer
from swrl_rlpd.learners.swrl_config import SwRLConfig


# the three ways the loop can run the two policies' updates, measured in every pass
DESIGNS = {
    "sequential": dict(parallel=False),
    "process": dict(parallel=True, learner_backend="process"),
    "thread": dict(parallel=True, learner_backend="thread"),
}


def _measure(steps: int, parallel: bool, **run) -> tuple[dict, object]:
    with tempfile.TemporaryDirectory() as tmp:
        config = SwRLConfig(
            # the valve default: the shipped Manual data, 1:1; the online buffer holds just the run (the
            # default; 200k rows would cost learner processes a 1.3 s one-off copy into shared memory)
            steps=steps, out=str(Path(tmp) / "run"),
            learning_starts=256, checkpoint_every=10 * steps, device="cpu", quiet=True, parallel_learners=parallel,
            **run,
        )
        trainer = SwRLTrainer("swrl", config, agent_config_for(config.preset))
        return trainer.train(), trainer


def ms_per_update(trainer, name: str, n: int, start=None) -> float:
    """One policy's update, on batches of its own replay (drawn as the loop draws them); timed
    after `start.wait()` when a barrier is given."""
    agent, replay = trainer.agents[name], trainer.replays[name]
    batches = [replay.gather(replay.draw(agent.config.batch_size, chunks=agent.config.utd)) for _ in range(n + 2)]
    for batch in batches[:2]:  # warm-up
        agent.update(batch)
    if start is not None:
        start.wait()
    t = time.perf_counter()
    for batch in batches[2:]:
        agent.update(batch)
    return 1000 * (time.perf_counter() - t) / n


def _timed_in_child(trainer, name: str, n: int, start, results) -> None:
    torch.set_num_threads(trainer.run.torch_threads)
    results.put((name, ms_per_update(trainer, name, n, start)))


def _concurrent_ms_per_update(trainer, n: int) -> dict[str, float]:
    """Every policy's update loop in a forked process of its own, all timed from one barrier."""
    ctx = mp.get_context("fork")  # each child starts from this trainer's agents and replays
    start, results = ctx.Barrier(len(trainer.names)), ctx.Queue()
    children = [ctx.Process(target=_timed_in_child, args=(trainer, name, n, start, results)) for name in trainer.names]
    for child in children:
        child.start()
    timed = dict(results.get(timeout=600) for _ in children)
    for child in children:
        child.join()
    return timed


def _bounds(sequential: dict, trainer, n_timed: int) -> dict:
    """What the two learners side by side could give after this sequential run: each policy's update
    timed alone and the two update loops run together in forked processes (see the docstring)."""
    policy_ms = {n: ms_per_update(trainer, n, n_timed) for n in trainer.names}
    concurrent_ms = _concurrent_ms_per_update(trainer, n_timed)
    rounds = max(trainer.updates[trainer.names[0]] // trainer.updates_per_round, 1)
    round_ms = {n: ms * trainer.updates_per_round for n, ms in policy_ms.items()}
    rest_ms = 1000 * (sequential["wall_s"] - sequential["learn_s"]) / rounds
    slower_ms = max(round_ms.values())
    concurrent_slower_ms = max(concurrent_ms.values()) * trainer.updates_per_round
    return {
        "policy_ms": policy_ms, "concurrent_ms": concurrent_ms, "slower_ms": slower_ms,
        "parallel_bound": (rest_ms + sum(round_ms.values())) / (rest_ms + slower_ms),
        "machine_contention": concurrent_slower_ms / slower_ms,
        "machine_bound": (rest_ms + sum(round_ms.values())) / (rest_ms + concurrent_slower_ms),
    }


def run(quick: bool = False) -> dict:
    steps, passes = (600, 1) if quick else (1_500, 3)
    n_timed = 20 if quick else 60
    default = SwRLConfig.learner_backend
    rates: dict[str, list[float]] = {d: [] for d in DESIGNS}
    bounds: list[dict] = []
    first: dict[str, tuple[dict, object]] = {}
    for p in range(passes):
        order = list(DESIGNS)[p % len(DESIGNS):] + list(DESIGNS)[:p % len(DESIGNS)]  # no design always first
        for design in order:
            summary, trainer = _measure(steps, **DESIGNS[design])
            rates[design].append(summary["env_steps_per_s"])
            first.setdefault(design, (summary, trainer))
            if design == "sequential":  # the machine's allowance drifts too: measured in every pass
                bounds.append(_bounds(summary, trainer, n_timed))
    sequential, _ = first["sequential"]
    summary, trainer = first[default]
    overlapped = {backend: _measure(steps, parallel=True, learner_backend=backend, act_while_learning=True)[0]
                  for backend in ("thread", "process")}
    sequential_rate = statistics.median(rates["sequential"])
    # each pass's parallel rate over the same pass's sequential one: the machine's pace drifts between passes
    per_pass = {d: [r / s for r, s in zip(rates[d], rates["sequential"])] for d in ("process", "thread")}
    speedup = {d: statistics.median(v) for d, v in per_pass.items()}
    busy = summary["sim_s"] + summary["learn_s"] + summary["act_s"]
    parallel_rounds = max(trainer.updates[trainer.names[0]] // trainer.updates_per_round, 1)
    return {
        "preset": trainer.run.preset,
        "env_steps": summary["env_steps"],
        "passes": passes,
        "update_every": trainer.update_every,
        "updates_per_round": trainer.updates_per_round,
        "learner_backend": default,
        "train_env_steps_per_s": statistics.median(rates[default]),
        "sequential_env_steps_per_s": sequential_rate,
        "sequential_spread": max(rates["sequential"]) / min(rates["sequential"]),
        **{f"{d}_env_steps_per_s": statistics.median(rates[d]) for d in ("process", "thread")},
        **{f"overlap_{b}_env_steps_per_s": o["env_steps_per_s"] for b, o in overlapped.items()},
        "parallel_speedup": speedup[default],
        **{f"{d}_speedup": speedup[d] for d in ("process", "thread")},
        **{f"{d}_speedup_passes": v for d, v in per_pass.items()},
        **{f"overlap_{b}_speedup": o["env_steps_per_s"] / sequential_rate for b, o in overlapped.items()},
        "sim_fraction": summary["sim_fraction"],
        "learn_fraction": summary["learn_s"] / busy,
        "act_fraction": summary["act_s"] / busy,
        "ms_per_update_pair": 1000 * summary["learn_s"] / max(trainer.updates["sk"], 1),
        "sequential_ms_per_update_pair": 1000 * sequential["learn_s"] / max(sequential["updates"]["sk"], 1),
        "hours_per_100k_steps": 100_000 / statistics.median(rates[default]) / 3600,
        **{f"{n}_ms_per_update": ms for n, ms in bounds[0]["policy_ms"].items()},
        **{f"concurrent_{n}_ms_per_update": ms for n, ms in bounds[0]["concurrent_ms"].items()},
        "contention": 1000 * summary["learn_s"] / parallel_rounds / bounds[0]["slower_ms"],
        **{key: statistics.median(b[key] for b in bounds) for key in ("parallel_bound", "machine_contention", "machine_bound")},
        "machine_bound_passes": [b["machine_bound"] for b in bounds],
        # how much of what the machine allowed in its pass the default design reached
        "of_machine_bound_passes": [r / b["machine_bound"] for r, b in zip(per_pass[default], bounds)],
    }
