"""BC: held-out force accuracy on datasets whose force index is a function of the observation (a
synthetic one, and the shipped Manual-controller dataset of the handwheel valve), the policy
interface, the saved run (its input transform included), and refused datasets."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from learners_data import force_rule, make_dataset

from swrl_rlpd.cli import main as cli_main
from swrl_rlpd.datasets import replay, schema
from swrl_rlpd.learners.bc import BCConfig, BCPolicy, split_episodes, train_bc

FAST = dict(lstm_hidden=64, hidden=(64, 64), epochs=30, batch_size=128, lr=3e-3, quiet=True)
HANDWHEEL = Path(__file__).resolve().parents[1] / "datasets" / "handwheel_manual"


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("bc") / "synthetic", episodes=80, length=50, seed=0)


def _held_out_accuracy(dataset: Path, out: Path) -> tuple[BCPolicy, dict]:
    return train_bc(BCConfig(dataset=(str(dataset),), out=str(out), **FAST))


def test_bc_held_out_force_accuracy(dataset, tmp_path):
    policy, metrics = _held_out_accuracy(dataset, tmp_path / "run")
    assert metrics["val_force_accuracy"] > 0.9
    with open(tmp_path / "run" / "log.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == FAST["epochs"]
    assert float(rows[-1]["train_loss"]) < float(rows[0]["train_loss"])
    assert (tmp_path / "run" / "loss.png").stat().st_size > 1000

    # the policy acts like the env policies, and the saved run gives the same actions
    loaded = BCPolicy.load(tmp_path / "run")
    obs_space, action_space = replay.dataset_spaces(dataset, 4)
    data = replay.load_lerobot_transitions(dataset, obs_space, action_space)
    hits = 0
    for i in range(0, len(data), 37):
        window = data[schema.TD_OBS][i].numpy()
        action = policy.act(window)
        assert isinstance(action["force"], int) and 0 <= action["force"] < 4
        assert action["redundant"].shape == (2,) and action["redundant"].dtype == np.float32
        assert np.all(np.abs(action["redundant"]) <= 1.0)
        again = loaded(window)
        assert again["force"] == action["force"]
        np.testing.assert_allclose(again["redundant"], action["redundant"], rtol=1e-6)
        hits += action["force"] == force_rule(window[-1])
    assert hits / len(range(0, len(data), 37)) > 0.9


def test_bc_on_the_shipped_handwheel_dataset(tmp_path):
    """Manual labels are sharp thresholds on the newest frame (velocity band, joint near-limit) and
    the data crowd around them; 40 training episodes, 10 held out (the default split). Measured with
    these settings: 0.89 held out after 12 or 20 epochs (always choosing the commonest label, "hold":
    0.51)."""
    config = BCConfig(dataset=(str(HANDWHEEL),), out=str(tmp_path / "run"), **{**FAST, "epochs": 12})
    _, metrics = train_bc(config)
    assert metrics["val_force_accuracy"] > 0.85

    # the saved policy, acting on raw windows, transforms them as in training: same accuracy
    policy = BCPolicy.load(tmp_path / "run")
    obs_space, action_space = replay.dataset_spaces(HANDWHEEL, 4)
    _, held_out = split_episodes(replay.load_many([HANDWHEEL], obs_space, action_space), config.val_fraction, config.seed)
    forces = [policy.act(window)["force"] for window in held_out[schema.TD_OBS].numpy()]
    accuracy = float(np.mean(np.asarray(forces) == held_out[schema.TD_ACTION_FORCE].numpy()))
    assert accuracy == pytest.approx(metrics["val_force_accuracy"], abs=1e-3)


def test_bc_cli_and_refused_inputs(dataset, tmp_path):
    out = tmp_path / "cli"
    rc = cli_main(["train", "bc", "--dataset", str(dataset), "--out", str(out), "--epochs", "1", "--lstm-hidden", "16",
                   "--hidden", "16", "16", "--quiet"])
    assert rc == 0 and (out / "checkpoint" / "model.safetensors").is_file()
    other = make_dataset(tmp_path / "nr3", episodes=2, length=5, n_redundant=3)
    with pytest.raises(ValueError, match=r"action\.redundant: dataset has float32 \(3,\), env wants float32 \(2,\)"):
        train_bc(BCConfig(dataset=(str(dataset), str(other)), out=str(tmp_path / "x"), **FAST))
    one_episode = make_dataset(tmp_path / "one", episodes=1, length=5)
    with pytest.raises(ValueError, match="at least 2 episodes"):
        train_bc(BCConfig(dataset=(str(one_episode),), out=str(tmp_path / "y"), **FAST))
    with pytest.raises(FileNotFoundError, match="no BC checkpoint"):
        BCPolicy.load(tmp_path / "nothing")
