"""TQC pieces on hand-built numbers: the quantile Huber loss, the atoms kept, the continuous and
discrete targets, and a two-state MDP whose soft Q-values are known."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torch import nn

from swrl_rlpd.datasets import schema
from swrl_rlpd.learners.networks import EnsembleLinear, TanhGaussianActor, make_features
from swrl_rlpd.learners.tqc import (
    DiscreteTQCLoss,
    TQCAgent,
    TQCConfig,
    TQCLoss,
    _closed_form_quantile_huber,
    quantile_huber_loss,
    truncated_atoms,
)


@pytest.fixture(autouse=True)
def one_thread():
    """Tiny networks: one thread is fastest and immune to a busy machine."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def pairwise_quantile_huber(quantiles, target, kappa):
    """The textbook O(M x A) form, as an independent reference."""
    m = quantiles.shape[-1]
    tau = (torch.arange(m, dtype=quantiles.dtype) + 0.5) / m
    delta = target.unsqueeze(-2) - quantiles.unsqueeze(-1)
    huber = torch.where(delta.abs() <= kappa, 0.5 * delta**2, kappa * (delta.abs() - 0.5 * kappa))
    return ((tau.unsqueeze(-1) - (delta < 0).float()).abs() * huber / kappa).mean()


def test_quantile_huber_hand_computed():
    # taus 0.25, 0.75; pairs (q, t): (0, .5) d=.5 h=.125 w=.25; (0, 3) d=3 h=2.5 w=.25;
    # (1, .5) d=-.5 h=.125 w=.25; (1, 3) d=2 h=1.5 w=.75 -> (0.03125 + 0.625 + 0.03125 + 1.125) / 4
    loss = quantile_huber_loss(torch.tensor([[0.0, 1.0]]), torch.tensor([[0.5, 3.0]]))
    assert loss.item() == pytest.approx(1.8125 / 4)
    # kappa = 0.5: (0, .5): h = .125 (on the edge) w .25 -> .03125/.5; (0, 3): h = .5 (3 - .25) w .25;
    # (1, .5): h .125 w .25; (1, 3): h .5 (2 - .25) w .75; all / kappa / 4
    expected = (0.25 * 0.125 + 0.25 * 1.375 + 0.25 * 0.125 + 0.75 * 0.875) / 0.5 / 4
    assert quantile_huber_loss(torch.tensor([[0.0, 1.0]]), torch.tensor([[0.5, 3.0]]), kappa=0.5).item() == pytest.approx(expected)


@pytest.mark.parametrize("kappa", [1.0, 0.3])
@pytest.mark.parametrize("form", ["fused", "closed"])
def test_quantile_huber_matches_pairwise_form_and_gradient(kappa, form):
    """Both fast forms against the textbook one: the CPU kernel (what float32 on the CPU runs) and
    the torch closed form (what CUDA runs), on atoms that fall in all four ranges."""
    gen = torch.Generator().manual_seed(0)
    q = (torch.randn(3, 16, 7, generator=gen) * 4).requires_grad_(True)
    target = torch.randn(16, 19, generator=gen) * 4 + 1
    if form == "fused":
        fast = quantile_huber_loss(q, target, kappa)
        assert fast.grad_fn is not None and "quantile_huber" in fast.grad_fn.name()
    else:
        fast = _closed_form_quantile_huber(q, target.sort(-1).values, kappa)
    ref = pairwise_quantile_huber(q, target, kappa)
    assert fast.item() == pytest.approx(ref.item(), rel=1e-5)
    (g_fast,) = torch.autograd.grad(fast, q)
    (g_ref,) = torch.autograd.grad(ref, q)
    torch.testing.assert_close(g_fast, g_ref, rtol=1e-4, atol=1e-7)


def test_fused_quantile_huber_agrees_with_the_closed_form_on_a_tqc_batch():
    """At the bench's size (5 x 25 quantiles, 115 atoms, batch 256) and through a lead axis the
    discrete critic has, the kernel's loss and gradient equal the torch closed form's."""
    gen = torch.Generator().manual_seed(1)
    q = (torch.randn(5, 256, 25, generator=gen) * 3).requires_grad_(True)
    atoms = truncated_atoms(torch.randn(5, 256, 25, generator=gen) * 3, 2)
    for quantiles in (q, q.unsqueeze(0).expand(2, -1, -1, -1)):
        fused = quantile_huber_loss(quantiles, atoms, target_sorted=True)
        closed = _closed_form_quantile_huber(quantiles, atoms, 1.0)
        assert fused.item() == pytest.approx(closed.item(), rel=1e-6)
        torch.testing.assert_close(torch.autograd.grad(fused * 3.0, q)[0], torch.autograd.grad(closed * 3.0, q)[0])


def test_the_fused_kernel_rejects_atoms_that_do_not_match_the_quantiles():
    with pytest.raises(ValueError, match=r"atoms \[B, A\]"):
        quantile_huber_loss(torch.randn(5, 8, 25), torch.randn(7, 115), target_sorted=True)


def test_truncated_atoms_count_and_values():
    q = torch.randn(5, 8, 25)
    atoms = truncated_atoms(q, drop_per_critic=2)
    assert atoms.shape == (8, 115)
    pooled = q.permute(1, 0, 2).reshape(8, 125).sort(-1).values
    torch.testing.assert_close(atoms, pooled[:, :115])  # the 10 largest atoms are the ones dropped
    assert truncated_atoms(torch.randn(2, 3, 4, 6), 1).shape == (3, 4, 10)  # discrete: per action
    with_grad = truncated_atoms(q.clone().requires_grad_(), drop_per_critic=2)  # torch's sort, not numpy's
    assert torch.equal(with_grad.detach(), atoms)
    half = q.to(torch.bfloat16)  # numpy has no bfloat16: torch's sort
    assert torch.equal(truncated_atoms(half, 2), half.permute(1, 0, 2).reshape(8, 125).sort(-1).values[:, :115])


class _FixedActor(nn.Module):
    def __init__(self, log_prob: float):
        super().__init__()
        self.log_prob = log_prob
        self.dummy = nn.Parameter(torch.zeros(()))

    def sample(self, obs, generator=None):
        return torch.zeros(obs.shape[0], 1), torch.full((obs.shape[0],), self.log_prob)


class _FixedCritic(nn.Module):
    def __init__(self, values: torch.Tensor):
        super().__init__()
        self.values = nn.Parameter(values)

    def forward(self, obs, action=None):
        return self.values.expand(self.values.shape[0], obs.shape[0], *self.values.shape[2:])


def _batch(n, terminated, truncated, reward=1.0):
    return TensorDict(
        {
            "observation": torch.zeros(n, 1),
            "action": torch.zeros(n, 1),
            "next": {
                "observation": torch.zeros(n, 1),
                "reward": torch.full((n, 1), reward),
                "terminated": torch.tensor(terminated).reshape(n, 1),
                "truncated": torch.tensor(truncated).reshape(n, 1),
            },
        },
        batch_size=[n],
    )


def test_continuous_target_hand_built():
    config = TQCConfig(n_critics=2, n_quantiles=3, drop_per_critic=1, gamma=0.9, init_alpha=0.5)
    critic = _FixedCritic(torch.tensor([[[1.0, 5.0, 9.0]], [[2.0, 3.0, 10.0]]]))  # [N=2, 1, M=3]
    loss = TQCLoss(_FixedActor(log_prob=-2.0), critic, config, target_entropy=-1.0)
    target = loss.target(_batch(3, [False, True, False], [False, False, True]))
    # pooled sorted [1, 2, 3, 5, 9, 10], keep 4 -> [1, 2, 3, 5]; minus alpha*logp = +1 -> [2, 3, 4, 6]
    bootstrapped = 1.0 + 0.9 * torch.tensor([2.0, 3.0, 4.0, 6.0])
    torch.testing.assert_close(target[0], bootstrapped)
    torch.testing.assert_close(target[1], torch.ones(4))  # terminated: no bootstrap
    torch.testing.assert_close(target[2], bootstrapped)  # truncated: bootstraps


class _FixedLogits(nn.Module):
    def __init__(self, probs):
        super().__init__()
        self.logits = nn.Parameter(torch.log(torch.tensor(probs)))

    def forward(self, obs):
        return self.logits.expand(obs.shape[0], -1)


def test_discrete_target_hand_built():
    config = TQCConfig(n_critics=2, n_quantiles=2, drop_per_critic=1, gamma=0.5, init_alpha=1.0)
    z = torch.tensor([[[[0.0, 4.0], [10.0, 12.0]]], [[[1.0, 2.0], [11.0, 20.0]]]])  # [N=2, 1, K=2, M=2]
    loss = DiscreteTQCLoss(_FixedLogits([0.25, 0.75]), _FixedCritic(z), config, target_entropy=0.1)
    target = loss.target(_batch(2, [False, True], [False, False], reward=2.0))
    # per action: pooled sorted a0 [0, 1, 2, 4] -> [0, 1]; a1 [10, 11, 12, 20] -> [10, 11]
    soft_a0 = torch.tensor([0.0, 1.0]) - math.log(0.25)
    soft_a1 = torch.tensor([10.0, 11.0]) - math.log(0.75)
    torch.testing.assert_close(target[0], 2.0 + 0.5 * (0.25 * soft_a0 + 0.75 * soft_a1))
    torch.testing.assert_close(target[1], torch.full((2,), 2.0))


def test_discrete_two_state_mdp_reaches_soft_q():
    """s0: a0 -> r 1, go to s1; a1 -> r 0, stay in s0. s1: a0 -> r 0, a1 -> r 2, both end the
    episode. With a fixed temperature the fixed point is the soft Q-function, found here by soft value
    iteration; rewards and transitions are deterministic, so truncation adds no bias at the optimum."""
    gamma, alpha = 0.5, 0.1
    q = np.zeros((2, 2))
    for _ in range(200):
        v = alpha * np.log(np.exp(q / alpha).sum(-1))
        q = np.array([[1 + gamma * v[1], gamma * v[0]], [0.0, 2.0]])
    torch.manual_seed(0)
    config = TQCConfig(
        n_critics=2, n_quantiles=5, drop_per_critic=1, gamma=gamma, tau=0.05, lr=3e-3, batch_size=64,
        actor_hidden=(32,), critic_hidden=(32,), init_alpha=alpha, autotune_alpha=False,
    )
    agent = TQCAgent(gym.spaces.Box(0.0, 1.0, (2,)), gym.spaces.Discrete(2), config)
    eye = torch.eye(2)
    obs, action = eye[[0, 0, 1, 1]], torch.tensor([0, 1, 0, 1])
    td = TensorDict(
        {
            schema.TD_OBS: obs, schema.TD_ACTION: action,
            "next": {
                schema.TD_OBS: eye[[1, 0, 0, 0]],
                schema.TD_REWARD: torch.tensor([[1.0], [0.0], [0.0], [2.0]]),
                schema.TD_TERMINATED: torch.tensor([[False], [False], [True], [True]]),
            },
        },
        batch_size=[4],
    ).repeat(16)
    for _ in range(1500):
        metrics = agent.update(td)
    learned = agent.loss.critic(eye).mean(dim=(0, -1)).detach().numpy()
    np.testing.assert_allclose(learned, q, atol=0.1)
    assert agent.act(np.array([1.0, 0.0]), deterministic=True) == 0
    assert agent.act(np.array([0.0, 1.0]), deterministic=True) == 1
    assert metrics["alpha"] == pytest.approx(alpha)


def test_continuous_agent_update_and_act():
    torch.manual_seed(0)
    space = gym.spaces.Box(np.array([-2.0, 0.0], dtype=np.float32), np.array([2.0, 1.0], dtype=np.float32))
    config = TQCConfig(n_critics=3, n_quantiles=5, batch_size=8, utd=2, actor_hidden=(16,), critic_hidden=(16,), layer_norm=True)
    agent = TQCAgent(gym.spaces.Box(-1.0, 1.0, (4, 3)), space, config)
    td = TensorDict(
        {
            "observation": torch.randn(16, 4, 3), "action": torch.rand(16, 2) * 2 - 1,
            "next": {"observation": torch.randn(16, 4, 3), "reward": torch.randn(16, 1),
                     "terminated": torch.zeros(16, 1, dtype=torch.bool)},
        },
        batch_size=[16],
    )
    before = {k: v.clone() for k, v in agent.state_dict().items()}
    metrics = agent.update(td)
    assert set(metrics) == {"loss_critic", "loss_actor", "entropy", "alpha"}
    after = agent.state_dict()
    assert not torch.equal(before["critic.heads.0.weight"], after["critic.heads.0.weight"])
    assert not torch.equal(before["target_critic.heads.0.weight"], after["target_critic.heads.0.weight"])
    for _ in range(20):
        a = agent.act(np.zeros((4, 3), dtype=np.float32))
        assert a.shape == (2,) and space.contains(a.astype(np.float32))
    env_action = np.array([2.0, 0.25])
    torch.testing.assert_close(agent.action_to_policy(env_action), torch.tensor([1.0, -0.5]))
    with pytest.raises(ValueError, match="utd \\* batch_size = 16"):
        agent.update(td[:8])


def test_acting_draws_the_action_that_sample_draws_from_the_same_noise():
    torch.manual_seed(0)
    actor = TanhGaussianActor(make_features("lstm", (4, 3), 8), 2, (16,), layer_norm=True)
    obs = torch.randn(5, 4, 3)
    with torch.no_grad():
        sampled, _ = actor.sample(obs, torch.Generator().manual_seed(7))
        acted = actor.sample_action(obs, torch.Generator().manual_seed(7))
        other = actor.sample_action(obs, torch.Generator().manual_seed(8))
    assert torch.equal(sampled, acted)  # bit for bit: acting without the log-probability changes no action
    assert not torch.equal(acted, other)


def test_agent_bad_config():
    with pytest.raises(ValueError, match="drop_per_critic"):
        TQCAgent(gym.spaces.Box(-1, 1, (2,)), gym.spaces.Discrete(2), TQCConfig(n_quantiles=2, drop_per_critic=2))
    with pytest.raises(ValueError, match="Box or Discrete"):
        TQCAgent(gym.spaces.Box(-1, 1, (2,)), gym.spaces.MultiBinary(3))
    with pytest.raises(ValueError, match="features='mlp'"):
        TQCAgent(gym.spaces.Box(-1, 1, (2,)), gym.spaces.Discrete(2), TQCConfig(features="lstm"))


def _offline_batch(n: int, obs_dim: int, action, offline: torch.Tensor) -> TensorDict:
    return TensorDict({
        "observation": torch.randn(n, obs_dim), "action": action, schema.TD_OFFLINE: offline,
        "next": {"observation": torch.randn(n, obs_dim), "reward": torch.zeros(n, 1),
                 "terminated": torch.zeros(n, 1, dtype=torch.bool)},
    }, [n])


@pytest.mark.parametrize("discrete", [True, False])
def test_bc_weight_adds_the_cloning_term_on_offline_rows_only(discrete):
    obs_space = gym.spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
    space = gym.spaces.Discrete(3) if discrete else gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    n = 32
    action = torch.randint(0, 3, (n,)) if discrete else torch.rand(n, 2) * 2 - 1
    offline = torch.arange(n) < n // 2
    losses = {}
    batch = _offline_batch(n, 4, action, offline)
    for weight in (0.0, 2.0):
        torch.manual_seed(0)
        agent = TQCAgent(obs_space, space, TQCConfig(actor_hidden=(8,), critic_hidden=(8,), n_critics=2, n_quantiles=3,
                                                     drop_per_critic=1, batch_size=n, bc_weight=weight))
        agent.use_generator(0)
        losses[weight] = float(agent.loss.actor_loss(batch)["loss_actor"].detach())
        if weight:
            actor = agent.loss.actor
            obs = batch["observation"][offline]
            with torch.no_grad():
                if discrete:
                    bc = nn.functional.cross_entropy(actor(obs), action[offline])
                else:
                    bc = (actor.deterministic(obs) - action[offline]).square().sum(-1).mean()
            # the same networks and noise: the difference is exactly weight * BC on the offline half
            assert losses[weight] - losses[0.0] == pytest.approx(weight * float(bc), rel=1e-4)
            no_offline = batch.clone()
            no_offline[schema.TD_OFFLINE] = torch.zeros(n, dtype=torch.bool)
            agent.use_generator(0)
            assert float(agent.loss.actor_loss(no_offline)["loss_actor"].detach()) == pytest.approx(losses[0.0], rel=1e-5)


@pytest.mark.parametrize("discrete", [True, False])
def test_bc_rows_all_clones_every_row_toward_its_expert_action(discrete):
    """bc_rows="all": the term covers online rows too, toward the stored expert action, not the
    action taken; "offline" ignores the expert labels."""
    obs_space = gym.spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
    space = gym.spaces.Discrete(3) if discrete else gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    n = 32
    action = torch.randint(0, 3, (n,)) if discrete else torch.rand(n, 2) * 2 - 1
    expert = torch.randint(0, 3, (n,)) if discrete else torch.rand(n, 2) * 2 - 1
    batch = _offline_batch(n, 4, action, torch.arange(n) < n // 2)
    batch[schema.TD_EXPERT_ACTION] = expert
    losses = {}
    for rows, weight in (("all", 0.0), ("all", 3.0), ("offline", 3.0)):
        torch.manual_seed(0)
        agent = TQCAgent(obs_space, space, TQCConfig(actor_hidden=(8,), critic_hidden=(8,), n_critics=2, n_quantiles=3,
                                                     drop_per_critic=1, batch_size=n, bc_weight=weight, bc_rows=rows))
        agent.use_generator(0)
        losses[rows, weight] = float(agent.loss.actor_loss(batch)["loss_actor"].detach())
    actor, obs = agent.loss.actor, batch["observation"]
    with torch.no_grad():
        if discrete:
            bc_all = nn.functional.cross_entropy(actor(obs), expert)
            bc_offline = nn.functional.cross_entropy(actor(obs[: n // 2]), action[: n // 2])
        else:
            bc_all = (actor.deterministic(obs) - expert).square().sum(-1).mean()
            bc_offline = (actor.deterministic(obs[: n // 2]) - action[: n // 2]).square().sum(-1).mean()
    assert losses["all", 3.0] - losses["all", 0.0] == pytest.approx(3.0 * float(bc_all), rel=1e-4)
    assert losses["offline", 3.0] - losses["all", 0.0] == pytest.approx(3.0 * float(bc_offline), rel=1e-4)
    assert abs(float(bc_all) - float(bc_offline)) > 1e-3  # the two labels are told apart
    with pytest.raises(ValueError, match="bc_rows must be one of offline, all"):
        TQCAgent(obs_space, space, TQCConfig(actor_hidden=(8,), critic_hidden=(8,), n_critics=2, n_quantiles=3,
                                             drop_per_critic=1, bc_rows="online"))


def test_a_label_narrower_than_the_action_clones_its_dims_on_every_row_and_the_rest_on_offline_rows():
    """The vanilla baseline's DAgger labels: the expert labels the force coordinate (dim 0) of every
    row; the S_R dims keep their demonstrations on the offline rows and nothing on the online ones."""
    obs_space = gym.spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
    space = gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
    n = 32
    action, expert = torch.rand(n, 3) * 2 - 1, torch.rand(n, 1) * 2 - 1
    offline = torch.arange(n) < n // 4
    batch = _offline_batch(n, 4, action, offline)
    batch[schema.TD_EXPERT_ACTION] = expert
    losses = {}
    for weight in (0.0, 2.0):
        torch.manual_seed(0)
        agent = TQCAgent(obs_space, space, TQCConfig(actor_hidden=(8,), critic_hidden=(8,), n_critics=2, n_quantiles=3,
                                                     drop_per_critic=1, batch_size=n, bc_weight=weight, bc_rows="all"))
        agent.use_generator(0)
        losses[weight] = float(agent.loss.actor_loss(batch)["loss_actor"].detach())
    with torch.no_grad():
        deterministic = agent.loss.actor.deterministic(batch["observation"])
    force_every_row = (deterministic[:, :1] - expert).square().sum(-1).mean()
    rest_offline = (deterministic[offline, 1:] - action[offline, 1:]).square().sum(-1).mean()
    assert losses[2.0] - losses[0.0] == pytest.approx(2.0 * float(force_every_row + rest_offline), rel=1e-4)
    assert float(rest_offline) > 1e-3  # the S_R part is there, and only the offline rows carry it
    online_rest = (deterministic[~offline, 1:] - action[~offline, 1:]).square().sum(-1).mean()
    assert abs(float(online_rest - rest_offline)) > 1e-3


def test_obs_norm_fits_every_network_and_is_saved():
    obs_space = gym.spaces.Box(-10.0, 10.0, (10, 3), dtype=np.float32)
    agent = TQCAgent(obs_space, gym.spaces.Discrete(2), TQCConfig(features="lstm", lstm_hidden=4, actor_hidden=(4,),
                                                                   critic_hidden=(4,), n_critics=2, n_quantiles=3,
                                                                   drop_per_critic=1, obs_norm=True))
    frames = torch.tensor([[1.0, 5.0, 2.0], [3.0, 5.0, 6.0]])
    agent.fit_obs_norm(frames)
    state = agent.state_dict()
    means = [k for k in state if k.endswith("norm.mean")]
    assert len(means) == 3  # actor, critic, target critic
    for k in means:
        assert torch.equal(state[k], torch.tensor([2.0, 5.0, 4.0]))
        assert torch.allclose(state[k.replace("mean", "std")], torch.tensor([1.0, 0.01, 2.0]))  # floored
    with pytest.raises(ValueError, match="non-finite"):
        agent.fit_obs_norm(torch.tensor([[float("nan"), 0.0, 0.0]]))


@pytest.mark.parametrize("discrete", [True, False])
def test_bc_normalise_q_makes_the_actor_gradient_independent_of_the_reward_scale(discrete):
    """TD3+BC's scaling: with the temperature ~0, a critic whose values are 100x larger (a reward
    100x larger) leaves the actor's gradient as it was, so bc_weight means the same on R_SR (Q ~100)
    as on a unit reward; without the option the Q term's gradient grows 100x against the BC term's."""
    obs_space = gym.spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
    space = gym.spaces.Discrete(3) if discrete else gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    n = 32
    action = torch.randint(0, 3, (n,)) if discrete else torch.rand(n, 2) * 2 - 1
    batch = _offline_batch(n, 4, action, torch.arange(n) < n // 2)

    def actor_grad(normalise: bool, q_scale: float) -> torch.Tensor:
        torch.manual_seed(0)
        agent = TQCAgent(obs_space, space, TQCConfig(actor_hidden=(8,), critic_hidden=(8,), n_critics=2, n_quantiles=3,
                                                     drop_per_critic=1, batch_size=n, bc_weight=1.0, init_alpha=1e-12,
                                                     bc_normalise_q=normalise))
        agent.use_generator(0)
        frozen = agent.loss._critic_frozen
        agent.loss._critic_frozen = lambda *args: q_scale * frozen(*args)
        agent.loss.actor.zero_grad()
        agent.loss.actor_loss(batch)["loss_actor"].backward()
        return torch.cat([p.grad.reshape(-1) for p in agent.loss.actor.parameters() if p.grad is not None])

    assert torch.allclose(actor_grad(True, 1.0), actor_grad(True, 100.0), rtol=1e-4, atol=1e-7)
    assert not torch.allclose(actor_grad(False, 1.0), actor_grad(False, 100.0), rtol=1e-2, atol=1e-6)


@pytest.mark.parametrize("discrete", [True, False])
def test_targets_are_ascending_so_the_loss_may_skip_its_sort(discrete):
    """critic_loss passes target_sorted=True: that holds only while every target row is ascending
    (random networks, negative and terminal rewards included) and gives the sorted loss exactly."""
    torch.manual_seed(0)
    space = gym.spaces.Discrete(4) if discrete else gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    config = TQCConfig(n_critics=3, n_quantiles=7, drop_per_critic=2, actor_hidden=(16,), critic_hidden=(16,))
    agent = TQCAgent(gym.spaces.Box(-1.0, 1.0, (5,), dtype=np.float32), space, config)
    n = 64
    action = torch.randint(0, 4, (n, 1)) if discrete else torch.rand(n, 2) * 2 - 1
    td = _offline_batch(n, 5, action, torch.zeros(n, dtype=torch.bool))
    td["next", "reward"] = torch.randn(n, 1) * 10
    td["next", "terminated"] = torch.rand(n, 1) < 0.3
    target = agent.loss.target(td)
    assert (target.diff(dim=-1) >= 0).all()
    obs = td["observation"]
    quantiles = agent.loss.critic(obs) if discrete else agent.loss.critic(obs, action)
    quantiles = quantiles[..., 0, :] if discrete else quantiles
    assert torch.equal(quantile_huber_loss(quantiles, target, target_sorted=True), quantile_huber_loss(quantiles, target))



@pytest.mark.parametrize("discrete", [True, False])
def test_the_q_filter_clones_only_the_rows_whose_demonstrated_action_the_critic_rates_no_lower(discrete):
    """bc_q_filter (Nair et al. 2018): with a critic that rates the demonstrated actions above the
    actor's, the cloning term is the full one; rated below, it vanishes; mixed, it covers exactly
    the rows where the demonstration is rated no lower."""
    obs_space = gym.spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
    space = gym.spaces.Discrete(3) if discrete else gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    n = 32
    action = torch.zeros(n, dtype=torch.long) if discrete else -torch.ones(n, 2)  # demonstrations: index 0 / -1
    offline = torch.arange(n) < n // 2

    def critic(obs, act=None):
        """A frozen critic in the agent's output shapes whose preference the observation sets: where
        obs[0] < 0 the demonstrated action (index 0, action -1) is rated highest, elsewhere lowest."""
        sign = torch.where(obs[:, 0] < 0, -1.0, 1.0).unsqueeze(-1)
        if discrete:
            return (sign * torch.arange(3.0)).unsqueeze(0).unsqueeze(-1)  # [1, B, K, 1]
        return (sign * act.sum(-1, keepdim=True)).unsqueeze(0)  # [1, B, 1]

    def actor_loss(batch, weight, q_filter):
        torch.manual_seed(0)
        agent = TQCAgent(obs_space, space, TQCConfig(actor_hidden=(8,), critic_hidden=(8,), n_critics=2, n_quantiles=3,
                                                     drop_per_critic=1, batch_size=n, bc_weight=weight,
                                                     bc_q_filter=q_filter))
        if discrete:  # the actor's own choice is index 2 everywhere, never the demonstrated 0
            with torch.no_grad():
                agent.loss.actor.net[-1].bias.copy_(torch.tensor([0.0, 0.0, 5.0]))
        agent.loss._critic_frozen = critic
        agent.use_generator(0)
        return float(agent.loss.actor_loss(batch)["loss_actor"].detach()), agent

    for first in (-1.0, 1.0):  # every row prefers the demonstration, then none does
        batch = _offline_batch(n, 4, action, offline)
        batch["observation"][:, 0] = first * batch["observation"][:, 0].abs().clamp_min(0.1)
        plain, _ = actor_loss(batch, 0.0, False)
        cloned, _ = actor_loss(batch, 2.0, False)
        filtered, _ = actor_loss(batch, 2.0, True)
        assert cloned != pytest.approx(plain)
        assert filtered == pytest.approx(cloned if first < 0 else plain, rel=1e-5)
    batch = _offline_batch(n, 4, action, offline)  # mixed: the sign of obs[0] decides per row
    plain, agent = actor_loss(batch, 0.0, False)
    filtered, agent = actor_loss(batch, 2.0, True)
    obs = batch["observation"][offline]
    keep = obs[:, 0] < 0
    assert 0 < int(keep.sum()) < len(keep)
    with torch.no_grad():
        if discrete:
            bc = -(torch.log_softmax(agent.loss.actor(obs), -1)[:, 0] * keep).mean()
        else:
            bc = ((agent.loss.actor.deterministic(obs) - action[offline]).square().sum(-1) * keep).mean()
    assert filtered - plain == pytest.approx(2.0 * float(bc), rel=1e-4)
    with pytest.raises(ValueError, match="bc_q_filter"):
        TQCAgent(obs_space, space, TQCConfig(bc_weight=1.0, bc_q_filter=True, bc_rows="all"))


def test_the_actor_loss_critic_pass_in_two_blocks_equals_the_concatenated_one(monkeypatch):
    """With frozen weights and an action that wants a gradient (the actor loss), the critic's first
    layer runs as a features block and an action block: the same values and dQ/da as one product
    over [features, action]."""
    agent = TQCAgent(gym.spaces.Box(-1.0, 1.0, (6,), dtype=np.float32), gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32),
                     TQCConfig(n_critics=3, n_quantiles=5, drop_per_critic=1, actor_hidden=(16,), critic_hidden=(32, 32)))
    critic = agent.loss.critic
    calls = []
    blocks_forward = EnsembleLinear.forward_blocks
    monkeypatch.setattr(EnsembleLinear, "forward_blocks", lambda self, x, y: calls.append(1) or blocks_forward(self, x, y))
    obs, action = torch.randn(8, 6), (torch.rand(8, 2) * 2 - 1).requires_grad_(True)
    blocks = agent.loss._critic_frozen(obs, action)
    assert calls == [1]
    (grad_blocks,) = torch.autograd.grad(blocks.sum(), action)
    whole = critic.heads(torch.cat([critic.features(obs), action], dim=-1))
    (grad_whole,) = torch.autograd.grad(whole.sum(), action)
    torch.testing.assert_close(blocks, whole)
    torch.testing.assert_close(grad_blocks, grad_whole)
    assert not any(p.grad is not None for p in critic.parameters())  # the frozen pass left the weights alone


def test_an_update_does_exactly_the_algorithms_matrix_products():
    """torch's FlopCounterMode over one continuous update equals the products TQC needs and no more:
    the critic loss (forward; weight gradients of every layer, input gradients below the first), the
    target (critic and actor forwards), the actor loss through the frozen critic (forward; input
    gradients, of the action block alone in the first layer, no weight gradients) and the actor's
    own forward and backward (no gradient for its input)."""
    from torch.utils.flop_counter import FlopCounterMode

    obs_dim, act, n, hidden, m, actor_hidden, batch = 6, 2, 3, 32, 5, 16, 16
    agent = TQCAgent(gym.spaces.Box(-1.0, 1.0, (obs_dim,), dtype=np.float32), gym.spaces.Box(-1.0, 1.0, (act,), dtype=np.float32),
                     TQCConfig(n_critics=n, n_quantiles=m, drop_per_critic=1, batch_size=batch,
                               actor_hidden=(actor_hidden,), critic_hidden=(hidden, hidden)))
    td = _offline_batch(batch, obs_dim, torch.rand(batch, act) * 2 - 1, torch.zeros(batch, dtype=torch.bool))
    counter = FlopCounterMode(display=False)
    with counter:
        agent.update(td)

    def products(*shapes):  # 2 * rows * in * out for each (in, out), over `rows` rows
        return sum(2 * rows * i * o for rows, i, o in shapes)

    critic_rows = n * batch
    critic_forward = products((critic_rows, obs_dim + act, hidden), (critic_rows, hidden, hidden), (critic_rows, hidden, m))
    critic_input_grads = products((critic_rows, hidden, hidden), (critic_rows, hidden, m))
    actor_forward = products((batch, obs_dim, actor_hidden), (batch, actor_hidden, 2 * act))
    expected = (
        critic_forward + critic_forward + critic_input_grads  # critic loss: forward, weight and input gradients
        + critic_forward + actor_forward  # the target
        + critic_forward + critic_input_grads + products((critic_rows, act, hidden))  # the actor loss's critic pass
        + actor_forward + actor_forward + products((batch, actor_hidden, 2 * act))  # the actor's forward, backward
    )
    assert counter.get_total_flops() == expected
