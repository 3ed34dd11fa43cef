"""Every checkpoint shipped in results/ loads for evaluation (its manifest matches its files), and
`evaluation_copy` is how one is made: the copy loads, holds no replay buffers, and the original's
torn copy (replay files dropped, manifest kept) is refused."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import torch

from swrl_rlpd.learners.checkpoint import MANIFEST, OPTIMIZER_STATE_KEYS, check_complete, evaluation_copy, load_replay

RESULTS = Path(__file__).parents[1] / "results"
SHIPPED = sorted(p.parent for p in RESULTS.rglob(MANIFEST))


def test_results_ship_checkpoints():
    assert len(SHIPPED) >= 10


@pytest.mark.parametrize("checkpoint", SHIPPED, ids=lambda p: str(p.relative_to(RESULTS)))
def test_every_shipped_checkpoint_is_complete(checkpoint):
    check_complete(checkpoint)
    state = torch.load(checkpoint / "state.pt", weights_only=True)
    assert not set(state) & set(OPTIMIZER_STATE_KEYS), "an evaluation copy ships no optimizer state"


def test_evaluation_copy_drops_the_replay_and_stays_loadable(tmp_path):
    from swrl_rlpd.learners.checkpoint import save_checkpoint
    from tensordict import TensorDict

    rows = TensorDict({"observation": torch.zeros(5, 3)}, batch_size=[5])
    adam = {"state": {0: {"exp_avg": torch.ones(2)}}, "param_groups": [{"lr": 1e-3, "params": [0]}]}
    state = {"step": 3, "optimizers": {"sk": adam}}
    full = save_checkpoint(tmp_path / "run" / "checkpoint", {"w": torch.ones(2)}, {"a": 1}, state, {"sk": rows})
    assert load_replay(full, "sk")["observation"].shape == (5, 3)
    torn = tmp_path / "torn"
    shutil.copytree(full, torn)
    (torn / "replay_sk.safetensors").unlink()
    with pytest.raises(ValueError, match="torn \\(replay_sk.safetensors missing\\)"):
        check_complete(torn)
    copy = evaluation_copy(tmp_path / "run" / "checkpoint", tmp_path / "ship" / "checkpoint")
    check_complete(copy)
    assert not list(copy.glob("replay_*"))
    assert torch.load(copy / "state.pt", weights_only=True) == {"step": 3}  # no optimizer state: it cannot resume
    with pytest.raises(ValueError, match="holds no replay buffer 'sk'"):
        load_replay(copy, "sk")
    with pytest.raises(FileExistsError, match="choose a new folder"):
        evaluation_copy(full, copy)
