"""`swrl-rlpd bench scale`: evaluation cases/s on the local backend and on Ray, side by side.

The same Manual evaluation (the drawer's shortest episodes, the same cases and seeds) runs on two
local worker processes and on a local Ray instance with two CPUs, started (and timed) once before
the Ray measurement. Each figure is end to end as `eval` pays it: workers started, envs built,
episodes run, results gathered. `ray_vs_local_ratio` is Ray's cases/s over the local backend's
(below 1: Ray's overhead). The per-case metrics of the two backends are checked to be identical.
"""

from __future__ import annotations

import time

from swrl_rlpd.eval.cases import evaluation_cases
from swrl_rlpd.eval.evaluate import PolicySpec, evaluate_cases
from swrl_rlpd.executor import BackendConfig, init_local_ray

ENV_ID = "swrl_rlpd/Drawer-v0"
WORKERS = 2


def _cases_per_s(spec: PolicySpec, cases: list[dict], backend: BackendConfig) -> tuple[float, list[dict]]:
    start = time.perf_counter()
    per_case, _ = evaluate_cases(spec, cases, workers=WORKERS, backend=backend)
    return len(cases) / (time.perf_counter() - start), per_case


def run(quick: bool = False) -> dict:
    import ray

    cases = evaluation_cases("drawer", 4 if quick else 12, 0)
    spec = PolicySpec("manual", ENV_ID)
    local_rate, local_cases = _cases_per_s(spec, cases, BackendConfig())
    start = time.perf_counter()
    init_local_ray(num_cpus=WORKERS)
    ray_start_s = time.perf_counter() - start
    try:
        ray_rate, ray_cases = _cases_per_s(spec, cases, BackendConfig(backend="ray"))
    finally:
        ray.shutdown()
    if ray_cases != local_cases:
        raise RuntimeError("bench scale: Ray's per-case metrics differ from the local backend's")
    return {
        "env": ENV_ID,
        "cases": len(cases),
        "workers": WORKERS,
        "local_cases_per_s": local_rate,
        "ray_cases_per_s": ray_rate,
        "ray_vs_local_ratio": ray_rate / local_rate,
        "ray_start_s": ray_start_s,
    }
