"""One episode of 1-step transitions for the return tests (n-step, Monte-Carlo): observations and
actions are the step numbers (actions times 10), so a test can tell which step a row came from."""

from __future__ import annotations

import torch
from tensordict import TensorDict

from swrl_rlpd.datasets import schema


def episode_rows(rewards, terminated_last: bool) -> TensorDict:
    t = len(rewards)
    term = torch.zeros(t, 1, dtype=torch.bool)
    term[-1] = terminated_last
    return TensorDict({
        schema.TD_OBS: torch.arange(t, dtype=torch.float32).unsqueeze(-1),
        schema.TD_ACTION: torch.arange(t, dtype=torch.float32).unsqueeze(-1) * 10,
        "next": {
            schema.TD_OBS: torch.arange(1, t + 1, dtype=torch.float32).unsqueeze(-1),
            schema.TD_REWARD: torch.tensor(rewards, dtype=torch.float32).unsqueeze(-1),
            schema.TD_TERMINATED: term,
            schema.TD_DONE: torch.ones(t, 1, dtype=torch.bool) & (torch.arange(t) == t - 1).unsqueeze(-1),
        },
    }, batch_size=[t])


def stream(queue, episodes: list[TensorDict]) -> tuple[list[TensorDict], list[int]]:
    """Push the episodes' steps through an online queue one by one: (the transitions it released,
    how many it released at each step)."""
    stored, released_at = [], []
    for td in episodes:
        for i in range(len(td)):
            ready = queue.push(td[i], episode_over=i == len(td) - 1)
            stored += ready
            released_at.append(len(ready))
    return stored, released_at
