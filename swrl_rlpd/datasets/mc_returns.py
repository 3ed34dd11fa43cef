"""Monte-Carlo returns for the replay buffers: each stored transition carries the discounted sum of
the rewards from its step to the end of its episode (`schema.TD_MC_RETURN`), along the actions taken.

A `TQCConfig.mc_bound` learner lifts its target atoms to at least this return (MCAC, Wilcox et al.,
NeurIPS 2022): what an episode actually earned reaches every one of its steps at once, where a
1-step target carries it back one step per backup. A terminated episode's return is exact for the
behaviour that produced it. A truncated one (the time limit, or a collection cut short) sums to its
last step only: a lower bound where the rewards it did not see would not be negative, as R_SR's
per-step 1 minus small penalties is not.

- `with_mc_returns(td, episode_index, ...)`: whole episodes at once (the offline datasets);
- `EpisodeQueue`: the same, one env step at a time (the online buffers): `push` returns nothing until
  the episode ends, then all of its transitions. None of an episode in progress is stored, so the
  learner sees an online episode once it is over; a checkpoint holds the stored ones and the
  episode in progress restarts on resume.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict

from swrl_rlpd.datasets import schema


def _check_gamma(gamma: float) -> None:
    if not 0.0 <= gamma < 1.0:
        raise ValueError(f"gamma must be in [0, 1), got {gamma}")


def mc_returns(reward: torch.Tensor, episode_index: torch.Tensor, gamma: float) -> torch.Tensor:
    """Return-to-go [T] of rewards [T] in consecutive episodes (`episode_index` [T] says which
    episode each row is of): G_t = r_t + gamma * G_{t+1} within an episode, G = r at its last row."""
    _check_gamma(gamma)
    reward = reward.reshape(-1).to(torch.float64).numpy()
    episode = episode_index.reshape(-1).numpy()
    ends = np.append(episode[1:] != episode[:-1], True)  # each row that is its episode's last
    out = np.empty_like(reward)
    following = 0.0
    for t in range(len(reward) - 1, -1, -1):  # one pass backwards over plain floats
        following = reward[t] + (0.0 if ends[t] else gamma * following)
        out[t] = following
    return torch.from_numpy(out).to(torch.float32)


def with_mc_returns(td: TensorDict, episode_index: torch.Tensor, reward_key: str, gamma: float) -> TensorDict:
    """The transitions [T] with `schema.TD_MC_RETURN` [T, 1] added (a copy)."""
    out = td.clone()
    out[schema.TD_MC_RETURN] = mc_returns(td["next", reward_key], episode_index, gamma).unsqueeze(-1)
    return out


class EpisodeQueue:
    """The transitions of an env-step stream with their Monte-Carlo returns, released when their
    episode ends (see the module doc)."""

    def __init__(self, reward_key: str, gamma: float):
        _check_gamma(gamma)  # at construction, not at the first episode's end
        self.reward_key, self.gamma = reward_key, gamma
        self._episode: list[TensorDict] = []

    def push(self, td: TensorDict, episode_over: bool) -> list[TensorDict]:
        self._episode.append(td)
        if not episode_over:
            return []
        rows = torch.stack(self._episode)
        self._episode = []
        done = with_mc_returns(rows, torch.zeros(len(rows), dtype=torch.long), self.reward_key, self.gamma)
        return list(done.unbind(0))

    def __len__(self) -> int:
        """Steps held: those of the episode in progress."""
        return len(self._episode)
