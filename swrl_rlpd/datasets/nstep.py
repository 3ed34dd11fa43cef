"""n-step returns for the replay buffers: each stored transition looks n env steps ahead.

A 1-step transition (s_t, a_t, r_t, s_{t+1}) becomes (s_t, a_t, R, s_{t+k}) with
R = sum_{i<k} gamma^i r_{t+i}, k = n, or fewer where the episode ends first, `next.terminated` the
flag of step t+k-1 and `next.discount` = gamma^k, by which the learner's target bootstraps from
s_{t+k} (TQCConfig.n_step). A truncated episode (time limit) bootstraps from its last observation
as a 1-step transition does; a terminated one does not. The actions and every key beside the
observation stay those of step t (an expert label included). As in DrQ-v2 and Rainbow, the n-step
sum is taken along the behaviour's own actions, without an off-policy correction.

- `n_step_transitions(td, episode_index, ...)`: whole episodes at once (the offline datasets; an
  episode cut short by an interrupted collection is treated as truncated where it ends);
- `NStepQueue`: the same, one env step at a time (the online buffers): `push` returns the
  transitions that are complete, and none of an episode in progress is stored before its k steps
  are known. A checkpoint holds the stored ones; the episode in progress restarts on resume.

With an action held for k steps (`TQCConfig.action_repeat`) the same sum is one decision's
transition, and along a held action it needs no off-policy correction: `held_action_transitions`
keeps the offline rows whose action stays the same for their k steps (each a decision the
demonstrator could have taken), `HeldActionQueue` stores one transition per decision online.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

from swrl_rlpd.datasets import schema


def _check(n: int, gamma: float) -> None:
    if n < 1:
        raise ValueError(f"n_step must be >= 1, got {n} (--n-step)")
    if not 0.0 <= gamma < 1.0:
        raise ValueError(f"gamma must be in [0, 1), got {gamma}")


def n_step_transitions(td: TensorDict, episode_index: torch.Tensor, reward_key: str, gamma: float, n: int) -> TensorDict:
    """n-step transitions of consecutive 1-step ones [T] (episodes stored in order, `episode_index`
    [T] says which episode each row is of): a TensorDict [T] with `next.discount` added."""
    _check(n, gamma)
    t = len(td)
    out = td.clone()
    if t == 0:
        out["next", schema.TD_DISCOUNT] = torch.zeros(0, 1)
        return out
    episode = episode_index.reshape(-1)
    rows = torch.arange(t)
    # the last row of each row's episode: episodes are consecutive, so the next start minus one
    starts = torch.cat([torch.tensor([True]), episode[1:] != episode[:-1]])
    start_rows = torch.nonzero(starts).flatten()
    ends = torch.cat([start_rows[1:] - 1, torch.tensor([t - 1])])
    last = ends[torch.cumsum(starts.long(), 0) - 1]
    k = torch.minimum(torch.full_like(rows, n), last - rows + 1)  # steps looked ahead, >= 1
    reward = td["next", reward_key].reshape(t, -1).to(torch.float64)
    total = torch.zeros_like(reward)
    for i in range(n):  # n is small: a few vectorised passes
        ahead = (rows + i).clamp(max=t - 1)
        total += torch.where((i < k).unsqueeze(-1), gamma**i * reward[ahead], 0.0)
    final = rows + k - 1
    out["next", reward_key] = total.to(td["next", reward_key].dtype).reshape(td["next", reward_key].shape)
    for key in (schema.TD_OBS, schema.TD_TERMINATED):
        if key in td["next"].keys():
            out["next", key] = td["next", key][final]
    out["next", schema.TD_DISCOUNT] = (gamma ** k.to(torch.float64)).to(torch.float32).unsqueeze(-1)
    return out


class NStepQueue:
    """The n-step transitions of an env-step stream, as each becomes complete (see the module doc)."""

    def __init__(self, reward_key: str, gamma: float, n: int):
        _check(n, gamma)
        self.reward_key, self.gamma, self.n = reward_key, gamma, n
        self._episode: list[TensorDict] = []  # the last < n steps of the episode in progress

    def push(self, td: TensorDict, episode_over: bool) -> list[TensorDict]:
        """Take one env step's transition; return the n-step transitions now complete: the one
        n - 1 steps back, or at the end of an episode every one still held."""
        self._episode.append(td)
        if not episode_over and len(self._episode) < self.n:
            return []
        rows = torch.stack(self._episode)
        done = n_step_transitions(rows, torch.zeros(len(rows), dtype=torch.long), self.reward_key, self.gamma, self.n)
        if episode_over:
            self._episode = []
            return list(done.unbind(0))
        self._episode.pop(0)
        return [done[0]]

    def __len__(self) -> int:
        """Steps held: those of the episode in progress whose k steps are not all known yet."""
        return len(self._episode)


def held_action_transitions(td: TensorDict, episode_index: torch.Tensor, reward_key: str, action_key: str,
                            gamma: float, k: int) -> TensorDict:
    """The k-step transitions of whole episodes [T] (as `n_step_transitions`) whose action is the
    same on each of their k steps (fewer where the episode ends): the rows one decision held for k
    steps explains."""
    out = n_step_transitions(td, episode_index, reward_key, gamma, k)
    t = len(td)
    if t == 0 or k == 1:
        return out
    rows, episode = torch.arange(t), episode_index.reshape(-1)
    action = td[action_key].reshape(t, -1)
    held = torch.ones(t, dtype=torch.bool)
    for i in range(1, k):
        ahead = (rows + i).clamp(max=t - 1)
        same_episode = (episode[ahead] == episode) & (rows + i < t)
        held &= ~same_episode | (action[ahead] == action).all(-1)
    return out[held]


class HeldActionQueue:
    """One transition per decision of a policy that holds its action for k env steps: `push` each
    env step's transition (the first of an episode is a decision); at every k-th step, and at the
    episode's end, it returns the decision's k-step transition (see the module doc)."""

    def __init__(self, reward_key: str, gamma: float, k: int):
        _check(k, gamma)
        self.reward_key, self.gamma, self.k = reward_key, gamma, k
        self._steps: list[TensorDict] = []  # the steps of the decision in progress

    def push(self, td: TensorDict, episode_over: bool) -> list[TensorDict]:
        self._steps.append(td)
        if not episode_over and len(self._steps) < self.k:
            return []
        rows = torch.stack(self._steps)
        self._steps = []
        return [n_step_transitions(rows, torch.zeros(len(rows), dtype=torch.long), self.reward_key, self.gamma, self.k)[0]]

    def __len__(self) -> int:
        return len(self._steps)
