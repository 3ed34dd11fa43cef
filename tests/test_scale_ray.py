"""The Ray backend against a local Ray instance (2 CPUs) that this module starts and shuts down:
evaluation gives the local backend's per-case metrics, a collection whose worker is killed
mid-episode still ends with every requested episode whole and once, and a tiny compare runs
through (and a second run redoes nothing)."""

from __future__ import annotations

import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import ray

from swrl_rlpd.collect.collector import CollectConfig, collect_episodes, run_episode
from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.datasets.validate import validate_dataset
from swrl_rlpd.eval.cases import evaluation_cases
from swrl_rlpd.eval.evaluate import PolicySpec, evaluate_cases
from swrl_rlpd.executor import BackendConfig, in_worker, open_executor
from swrl_rlpd.pipelines.compare import CompareConfig, run_compare, training_tasks
from swrl_rlpd.policies.manual import ManualPolicy

TESTS = Path(__file__).resolve().parent
ENV = "swrl_rlpd/Drawer-v0"  # the shortest episodes
KILL_MARKER = "SWRL_TEST_KILL_MARKER"
def _free_ports(n: int) -> list[int]:
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def _start_head(env: dict, log: Path) -> tuple[subprocess.Popen | None, str]:
    """`ray start --head --block` with 2 CPUs: (its process once the runtime is up, or None when it
    died starting, the head's address)."""
    head, *agents = _free_ports(5)
    cmd = [str(Path(sys.executable).with_name("ray")), "start", "--head", "--block", "--num-cpus=2",
           f"--port={head}", "--include-dashboard=false", "--disable-usage-stats",
           f"--dashboard-agent-grpc-port={agents[0]}", f"--dashboard-agent-listen-port={agents[1]}",
           f"--runtime-env-agent-port={agents[2]}", f"--metrics-export-port={agents[3]}"]
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT)
    while "Ray runtime started" not in log.read_text():
        if proc.poll() is not None:
            return None, ""
        time.sleep(0.5)
    return proc, f"127.0.0.1:{head}"


def _restore_environ(saved: dict[str, str | None]) -> None:
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture(scope="module", autouse=True)
def local_ray(tmp_path_factory):
    """A one-node Ray cluster with 2 CPUs, started as `ray start --head --block` (stopped by its pid)
    and joined through `--address`; yields the kill marker's path. On a busy machine the raylet can
    miss its fixed wait for the agents to report their ports and exit: the head is started again."""
    marker = tmp_path_factory.mktemp("kill") / "killed"
    # Ray >= 2.61 starts a head only with an authentication token (older Ray ignores these
    # variables): one token for the head, its workers and this driver, as on a real cluster
    token = marker.with_name("auth_token")
    token.write_text(secrets.token_hex(32))
    auth = {"RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN_PATH": str(token)}
    # the workers inherit the head's environment: the marker, and tests/ to import this module from
    env = {**os.environ, **auth, "HF_HUB_OFFLINE": "1", KILL_MARKER: str(marker),
           "PYTHONPATH": os.pathsep.join(p for p in (str(TESTS), os.environ.get("PYTHONPATH", "")) if p)}
    saved = {k: os.environ.get(k) for k in auth}
    os.environ.update(auth)
    for attempt in range(3):
        proc, address = _start_head(env, marker.with_name(f"head{attempt}.log"))
        if proc is not None:
            break
    else:
        _restore_environ(saved)
        pytest.fail(f"the Ray head did not start in 3 tries; its output: {marker.parent}/head*.log")
    try:
        ray.init(address=address, configure_logging=False)
        assert ray.cluster_resources()["CPU"] == 2
        yield marker
    finally:
        ray.shutdown()
        proc.send_signal(signal.SIGTERM)  # --block: the head stops every process it started
        proc.wait(timeout=120)
        _restore_environ(saved)


RAY = BackendConfig(backend="ray")


def test_eval_on_ray_gives_the_local_per_case_metrics():
    cases = evaluation_cases("drawer", 3, 0)
    spec = PolicySpec("manual", ENV)
    local_metrics, local_traces = evaluate_cases(spec, cases, workers=1, seed=5)
    ray_metrics, ray_traces = evaluate_cases(spec, cases, workers=1, seed=5, backend=RAY)
    assert ray_metrics == local_metrics and ray_traces == local_traces
    assert len({m["articulated"] for m in ray_metrics}) == 3  # three different episodes, not one thrice


def _in_worker(state, item) -> tuple[int, bool]:
    return item, in_worker()


def test_a_ray_task_knows_it_runs_in_a_worker_so_a_trainer_there_does_not_fork():
    with open_executor(RAY) as ray_executor:
        assert list(ray_executor.map(_in_worker, [1, 2])) == [(1, True), (2, True)]
    assert not in_worker()  # the driver


class KillOnceMidEpisode(ManualPolicy):
    """Manual, but the first worker to reach step 20 of the episode reset with `KILL_SEED` dies
    there (SIGKILL: no cleanup, as an OOM kill or a lost node); a marker file (its path from the
    head's environment, which the workers inherit) makes it happen once."""

    KILL_SEED = 1

    def __init__(self, env):
        super().__init__(env)
        self.marker, self.steps = Path(os.environ[KILL_MARKER]), 0
        self.base = env.unwrapped

    def reset(self):
        super().reset()
        self.steps = 0

    def act(self, obs):
        self.steps += 1
        if self.steps == 20 and self.base.np_random_seed == self.KILL_SEED and not self.marker.exists():
            self.marker.write_text(str(os.getpid()))
            os.kill(os.getpid(), signal.SIGKILL)
        return super().act(obs)


def test_collection_with_a_worker_killed_mid_episode_writes_every_episode_once(tmp_path, local_ray):
    out = tmp_path / "drawer"
    result = collect_episodes(CollectConfig(env=ENV, episodes=3, out=str(out), seed=0), progress=False,
                              policy_factory=KillOnceMidEpisode, backend=RAY)
    marker = local_ray
    assert marker.exists() and int(marker.read_text()) != os.getpid()  # a worker did die mid-episode
    assert result.episodes_written == 3 and result.total_episodes == 3
    assert validate_dataset(out) == []
    assert lerobot_io.read_collection_meta(out)["seeds"] == [0, 1, 2]
    # the killed episode was run again from its seed and written whole: it is the one a plain run gives
    episodes = list(lerobot_io.iter_episodes(out))
    env = gym.make(ENV)
    rerun = run_episode(env, ManualPolicy(env), seed=KillOnceMidEpisode.KILL_SEED)
    env.close()
    assert np.array_equal(episodes[1][schema.OBS_STATE], rerun[schema.OBS_STATE])
    assert len(episodes[1][schema.DONE]) > 20


def test_tiny_compare_runs_through_on_ray(tmp_path):
    config = CompareConfig(out=str(tmp_path / "t1"), objects=("drawer",), methods=("swrl-sk", "bc"),
                           steps=20, cases="1", bc_epochs=1)
    report = run_compare(config, RAY).read_text()
    dr = tmp_path / "t1" / "drawer"
    assert json.loads((dr / "swrl-sk/train_summary.json").read_text())["env_steps"] == 20
    for method in ("swrl-sk", "bc"):
        results = json.loads((dr / method / "eval/drawer" / method / "results.json").read_text())
        assert results["summary"]["n_cases"] == 1
        assert f"eval/drawer/{method}/results.json" in report
    assert training_tasks(config, "drawer") == []  # finished runs are skipped by the next run
