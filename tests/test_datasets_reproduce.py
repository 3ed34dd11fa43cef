"""Every shipped dataset still is what the env produces: episode 0 replayed bit for bit (issue 14).

Episode i was collected with `reset(seed=seeds[i])` (datasets/regenerate.sh, collect/collector.py);
resetting with that seed must draw the recorded case, and replaying the recorded actions must give
the recorded observations, rewards and episode ends exactly (the float32 columns compared with the
env's values rounded to float32, as the collector wrote them). A change to the physics, the
controller, the rewards or the case sampling fails here until the datasets are regenerated."""

import gymnasium as gym
import numpy as np
import pytest

import swrl_rlpd  # noqa: F401  (registers the envs)
from swrl_rlpd.datasets import lerobot_io, schema
from swrl_rlpd.datasets.shipped import SHIPPED_ROOT

SHIPPED = sorted(p.name for p in SHIPPED_ROOT.iterdir() if (p / "meta" / "info.json").is_file())


def test_every_object_ships_a_dataset():
    assert SHIPPED == ["door_manual", "drawer_manual", "handwheel_manual", "handwheel_paperforce", "handwheel_tilted",
                       "lever_manual", "lever_paperforce", "lever_tilted"]


@pytest.mark.parametrize("name", SHIPPED)
def test_episode_0_replays_bit_for_bit(name):
    root = SHIPPED_ROOT / name
    meta = lerobot_io.read_collection_meta(root)
    episode = next(lerobot_io.iter_episodes(root))
    env = gym.make(meta["env_id"], **meta["env_kwargs"])
    obs, info = env.reset(seed=meta["seeds"][0])
    case = np.array([info["case"][k] for k in meta["case_keys"]], dtype=np.float32)
    assert np.array_equal(case, episode[schema.CASE_PARAMS][0]), "reset(seed) draws another case than the recorded one"
    assert np.array_equal(obs[-1], episode[schema.OBS_STATE][0]), "the first observation differs"
    columns = {
        schema.NEXT_OBS_STATE: [], schema.REWARD: [], schema.REWARD_SK: [], schema.REWARD_SR: [],
        schema.TERMINATED: [], schema.TRUNCATED: [],
    }
    for force, redundant in zip(episode[schema.ACTION_FORCE][:, 0], episode[schema.ACTION_REDUNDANT]):
        obs, reward, terminated, truncated, info = env.step({"force": int(force), "redundant": redundant})
        for key, value in (
            (schema.NEXT_OBS_STATE, obs[-1]), (schema.REWARD, [reward]), (schema.REWARD_SK, [info["reward_sk"]]),
            (schema.REWARD_SR, [info["reward_sr"]]), (schema.TERMINATED, [terminated]), (schema.TRUNCATED, [truncated]),
        ):
            columns[key].append(value)
    assert terminated or truncated, "the recorded actions end before the episode does"
    for key, values in columns.items():
        recorded = episode[key]
        replayed = np.asarray(values, dtype=recorded.dtype)
        differ = np.flatnonzero((replayed != recorded).any(axis=1))
        assert differ.size == 0, (
            f"{name}: {key} first differs at step {differ[0]} ({differ.size} of {len(recorded)} steps differ); "
            "regenerate the datasets (bash datasets/regenerate.sh) if the env changed on purpose"
        )
