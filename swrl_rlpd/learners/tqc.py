"""Truncated Quantile Critics (Kuznetsov et al. 2020), continuous and discrete, over TensorDicts.

The whole algorithm is in this file:
- `quantile_huber_loss` and `truncated_atoms` are the two TQC ingredients;
- `TQCLoss` (tanh-Gaussian actor) and `DiscreteTQCLoss` (categorical actor, SAC-discrete style) turn a
  batch of transitions into losses, TorchRL style;
- `TQCAgent` builds networks, losses and optimizers from the env's spaces and a `TQCConfig`, and
  exposes `act(obs, deterministic)`, `update(batch) -> metrics` and `state_dict()`.

Two named options beside the plain algorithm (both off by default):
- `bc_weight`: the actor loss gains `bc_weight * BC` on the rows of the batch flagged offline
  (`schema.TD_OFFLINE`, set by the mixed sampler): the cross-entropy of the demonstrated index
  (discrete) or the squared error of the deterministic action against the demonstrated one
  (continuous), as TD3+BC regularises toward the data. Q alone carries demonstrations to the actor
  only through value differences, which for SwRL's force choices are small against critic noise.
  With `bc_normalise_q` the RL part of the actor loss is divided by the batch's mean |Q| (no
  gradient), as TD3+BC scales its Q term (lambda = alpha / mean|Q|), so `bc_weight` weighs BC
  against a unit-scale Q whatever the reward scale (R_SR's Q is ~100, R_SK's ~1-10).
  With `bc_q_filter` a row is cloned only where the critic rates the demonstrated action at least
  as high as the actor's deterministic one (Nair et al. 2018, "Overcoming exploration in RL with
  demonstrations"): where the critic has found a better action than the demonstrator's, the actor
  may take it; elsewhere it stays with the demonstration.
  With `bc_rows="all"` the term covers every row of the batch, toward the expert's action in that
  row's observation (`schema.TD_EXPERT_ACTION`, which the trainer stores), as DAgger labels the
  learner's own states: the demonstrations alone say nothing about the states the other policies
  lead to. A continuous label narrower than the action labels only the first dims (the vanilla
  baseline's force coordinate: the expert has a force rule, not an S_R one); the other dims stay
  cloned toward the demonstrations on the offline rows.
- `obs_norm`: the networks standardise each input feature with statistics fitted once
  (`fit_obs_norm`, from the offline data or the first online steps) and saved with the weights.

Batches are TensorDicts with `obs_key`, `action_key` and, under `next`, `obs_key`, `reward_key`,
`terminated` (see datasets/schema.py). Only `terminated` stops bootstrapping: a truncated episode
(time limit) still bootstraps from its next observation.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Optional

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDict
from torch import nn

from swrl_rlpd.datasets import schema
from swrl_rlpd.learners import _quantile_kernels
from swrl_rlpd.learners.colored_noise import NoiseStream
from swrl_rlpd.learners.networks import (
    CategoricalActor,
    QuantileCritic,
    Standardize,
    TanhGaussianActor,
    make_features,
)


@dataclasses.dataclass
class TQCConfig:
    n_critics: int = dataclasses.field(default=5, metadata={"help": "critics in the ensemble (N)"})
    n_quantiles: int = dataclasses.field(default=25, metadata={"help": "quantiles per critic (M)"})
    drop_per_critic: int = dataclasses.field(default=2, metadata={"help": "top atoms dropped per critic (d)"})
    gamma: float = 0.99
    n_step: int = dataclasses.field(
        default=1, metadata={"help": "n-step returns: each stored transition sums n rewards and bootstraps "
                                     "gamma^n ahead (datasets/nstep.py; 1: the plain 1-step target)"}
    )
    mc_bound: bool = dataclasses.field(
        default=False, metadata={"help": "lift the target atoms to at least the row's Monte-Carlo return-to-go "
                                         "(MCAC, Wilcox et al. 2022; datasets/mc_returns.py; 1-step targets only)"}
    )
    action_repeat: int = dataclasses.field(
        default=1, metadata={"help": "continuous actor: decide every k env steps and hold the action in between; each "
                                     "stored transition is one decision, its k rewards summed and bootstrapped gamma^k "
                                     "ahead (datasets/nstep.py; 1: a decision every step)"}
    )
    tau: float = dataclasses.field(default=0.005, metadata={"help": "polyak rate of the target critic"})
    lr: float = dataclasses.field(default=3e-4, metadata={"help": "Adam lr of actor, critic and temperature"})
    batch_size: int = 256
    utd: int = dataclasses.field(default=1, metadata={"help": "critic updates per env step (actor: one)"})
    features: str = dataclasses.field(
        default="mlp", metadata={"help": "'mlp' (flattened obs) or 'lstm' (the paper's)"}
    )
    lstm_hidden: int = dataclasses.field(default=256, metadata={"help": "width of the LSTM features"})
    actor_hidden: tuple[int, ...] = (256, 256)
    critic_hidden: tuple[int, ...] = (512, 512, 512)
    layer_norm: bool = dataclasses.field(default=False, metadata={"help": "LayerNorm in hidden layers (RLPD)"})
    init_alpha: float = dataclasses.field(default=1.0, metadata={"help": "initial entropy temperature"})
    autotune_alpha: bool = dataclasses.field(default=True, metadata={"help": "learn the temperature"})
    target_entropy: Optional[float] = dataclasses.field(
        default=None, metadata={"help": "default: -dim(A) (continuous), entropy_scale*log K (discrete)"}
    )
    discrete_entropy_scale: float = dataclasses.field(
        default=0.3, metadata={"help": "discrete target entropy as a fraction of log K"}
    )
    actor_init_std: Optional[float] = dataclasses.field(
        default=None,
        metadata={"help": "continuous actor: start at mean ~0 with this std (pre-tanh); None: default init"},
    )
    bc_weight: float = dataclasses.field(
        default=0.0,
        metadata={"help": "weight of a behaviour-cloning term in the actor loss on the batch's offline rows "
                  "(0: the plain RLPD/TQC actor)"},
    )
    bc_rows: str = dataclasses.field(
        default="offline",
        metadata={"help": "with bc_weight: 'offline' (the demonstrated action on the offline rows) or 'all' "
                  "(every row, toward its stored expert action, schema.TD_EXPERT_ACTION)"},
    )
    bc_normalise_q: bool = dataclasses.field(
        default=False,
        metadata={"help": "with bc_weight: divide the actor's RL loss by mean |Q| (TD3+BC), so bc_weight is "
                  "relative to a unit-scale Q"},
    )
    bc_q_filter: bool = dataclasses.field(
        default=False,
        metadata={"help": "with bc_weight on the offline rows: clone only the rows where the critic rates the "
                  "demonstrated action at least as high as the actor's own (the Q-filter of Nair et al. 2018)"},
    )
    noise_beta: float = dataclasses.field(
        default=0.0,
        metadata={"help": "continuous actor: temporal colour of the acting noise, power ~ 1/f^beta over an episode "
                  "(0: white, TQC's own sampling; 1: pink, learners/colored_noise.py); the updates are unchanged"},
    )
    obs_norm: bool = dataclasses.field(
        default=False, metadata={"help": "standardise the inputs with per-feature statistics (fit_obs_norm)"}
    )
    obs_norm_min_std: float = dataclasses.field(default=0.01, metadata={"help": "floor of the input std"})
    obs_key: str = schema.TD_OBS
    action_key: str = schema.TD_ACTION
    reward_key: str = schema.TD_REWARD


BC_ROWS = ("offline", "all")
DEFAULT_NOISE_STEPS = 1_000  # coloured-noise sequence length where no trainer called start_episode


def quantile_huber_loss(
    quantiles: torch.Tensor, target: torch.Tensor, kappa: float = 1.0, target_sorted: bool = False
) -> torch.Tensor:
    """Mean quantile Huber loss of `quantiles` [..., B, M] (at tau_i = (i + 0.5) / M) against the
    target atoms [B, A] (no gradient), every quantile against every atom:
    mean over i, j of |tau_i - 1{t_j < q_i}| * huber_kappa(t_j - q_i) / kappa.

    The textbook form builds the [..., B, M, A] pairwise tensor (3.7 M entries at 5 x 25 critics and
    115 atoms), which dominates a TQC update on CPU. Here the atoms are sorted once per row and
    each quantile's sum is read from prefix sums (`_closed_form_quantile_huber`). On the CPU, in
    float32, the fused kernel (learners/quantile_kernels.cpp) does that arithmetic in one pass and
    returns the gradient with the loss (1.7 ms against 9.5 ms for the torch ops and their backward
    at 5 x 25 quantiles and batch 256, on one core); elsewhere (CUDA, float64) the torch ops run.
    `target_sorted` says the atoms are ascending in every row already (TQC's targets are), which
    skips the sort."""
    atoms = target.detach() if target_sorted else target.detach().sort(dim=-1).values
    if quantiles.device.type == "cpu" and quantiles.dtype == torch.float32 and atoms.dtype == torch.float32:
        return _fused_quantile_huber(quantiles, atoms, float(kappa))[0]
    return _closed_form_quantile_huber(quantiles, atoms, kappa)


@torch.library.custom_op("swrl_rlpd::quantile_huber", mutates_args=(), device_types="cpu")
def _fused_quantile_huber(quantiles: torch.Tensor, atoms: torch.Tensor, kappa: float) -> tuple[torch.Tensor, torch.Tensor]:
    """(loss, its gradient with respect to `quantiles`) from the CPU kernel. A torch operator rather
    than a Python call, so that `torch.compile` traces an update through it instead of breaking
    its graph there."""
    b, m = quantiles.shape[-2:]
    flat = quantiles.reshape(-1, b, m).contiguous()
    loss, grad = _quantile_kernels.quantile_huber(flat.numpy(), atoms.contiguous().numpy(), kappa)
    return torch.tensor(loss, dtype=quantiles.dtype), torch.from_numpy(grad).view(quantiles.shape)


@_fused_quantile_huber.register_fake
def _(quantiles: torch.Tensor, atoms: torch.Tensor, kappa: float) -> tuple[torch.Tensor, torch.Tensor]:
    return quantiles.new_empty(()), torch.empty_like(quantiles)


def _fused_setup(ctx, inputs, output) -> None:
    ctx.save_for_backward(output[1])
    ctx.mark_non_differentiable(output[1])


def _fused_backward(ctx, grad_loss: torch.Tensor, _grad_of_grad):
    (grad,) = ctx.saved_tensors
    return grad_loss * grad, None, None


_fused_quantile_huber.register_autograd(_fused_backward, setup_context=_fused_setup)


def _closed_form_quantile_huber(quantiles: torch.Tensor, atoms: torch.Tensor, kappa: float) -> torch.Tensor:
    """`quantile_huber_loss` in torch ops, against ascending atoms: with d = t - q the atoms fall in
    four ranges (d < -kappa, -kappa <= d < 0, 0 <= d < kappa, d >= kappa), where the loss is linear
    or quadratic in t, so count, sum t and sum t^2 over each range (found by `searchsorted`) give
    it exactly in O(M log A) per quantile set. float64 keeps sum t^2 - 2 q sum t + n q^2 free of
    cancellation. Autograd differentiates the closed form with respect to the quantiles."""
    m = quantiles.shape[-1]
    *lead, b, _ = quantiles.shape
    n_sets = math.prod(lead)
    atoms = atoms.to(torch.float64)  # [B, A], no gradient (detached by the caller)
    n_atoms = atoms.shape[-1]
    q = quantiles.to(torch.float64).movedim(-2, 0).reshape(b, n_sets * m)  # [B, sets*M]
    tau = ((torch.arange(m, device=q.device, dtype=q.dtype) + 0.5) / m).repeat(n_sets)
    zero = atoms.new_zeros(b, 1)
    p1 = torch.cat([zero, atoms.cumsum(-1)], dim=-1)  # p1[k] = sum of the k smallest atoms
    p2 = torch.cat([zero, atoms.square().cumsum(-1)], dim=-1)
    edges = [torch.zeros_like(q, dtype=torch.long)]
    edges += [torch.searchsorted(atoms, q + shift) for shift in (-kappa, 0.0, kappa)]
    edges.append(torch.full_like(edges[0], n_atoms))

    def range_sums(k: int):  # (count, sum t, sum t^2) over atoms edges[k] .. edges[k+1]
        lo, hi = edges[k], edges[k + 1]
        return (hi - lo).to(q.dtype), p1.gather(-1, hi) - p1.gather(-1, lo), p2.gather(-1, hi) - p2.gather(-1, lo)

    def squares(n, s1, s2):  # sum (t - q)^2 / 2
        return 0.5 * (s2 - 2.0 * q * s1 + n * q.square())

    n, s1, _ = range_sums(0)
    far_below = kappa * (n * (q - 0.5 * kappa) - s1)
    near = (1.0 - tau) * squares(*range_sums(1)) + tau * squares(*range_sums(2))
    n, s1, _ = range_sums(3)
    far_above = kappa * (s1 - n * (q + 0.5 * kappa))
    total = (1.0 - tau) * far_below + near + tau * far_above
    return (total.sum() / (total.numel() * n_atoms * kappa)).to(quantiles.dtype)


def truncated_atoms(quantiles: torch.Tensor, drop_per_critic: int) -> torch.Tensor:
    """Pool the N critics' atoms of `quantiles` [N, ..., M], sort them and drop the top d*N:
    returns [..., N * (M - d)]."""
    n, m = quantiles.shape[0], quantiles.shape[-1]
    pooled = quantiles.movedim(0, -2).flatten(-2)
    keep = n * (m - drop_per_critic)
    if pooled.device.type == "cpu" and pooled.dtype in (torch.float32, torch.float64) and not pooled.requires_grad:
        # numpy's SIMD sort: 0.1 ms against torch.sort's 1.2 ms (which also makes the indices) at
        # 256 x 125 atoms on one core, the same values
        return torch.from_numpy(np.sort(pooled.numpy(), axis=-1)[..., :keep])
    return pooled.sort(dim=-1).values[..., :keep]


def _polyak(target: nn.Module, source: nn.Module, tau: float) -> None:
    with torch.no_grad():
        torch._foreach_lerp_(list(target.parameters()), list(source.parameters()), tau)


class _TQCBase(nn.Module):
    def __init__(self, actor: nn.Module, critic: QuantileCritic, config: TQCConfig, target_entropy: float):
        super().__init__()
        self.actor, self.critic, self.config = actor, critic, config
        self.target_critic = copy.deepcopy(critic).requires_grad_(False)
        self.log_alpha = nn.Parameter(torch.tensor(math.log(config.init_alpha)))
        self.target_entropy = target_entropy
        self.generator: torch.Generator | None = None  # the update's noise; None: torch's global RNG

    @property
    def alpha(self) -> torch.Tensor:
        return self.log_alpha.detach().exp()

    def _critic_frozen(self, *args: torch.Tensor) -> torch.Tensor:
        """The critic with its parameters detached: the actor loss needs dQ/da, not dQ/dtheta."""
        params = {k: v.detach() for k, v in self.critic.named_parameters()}
        return torch.func.functional_call(self.critic, params, args)

    def _unpack(self, td: TensorDict):
        """(obs, action, reward, bootstrap, next obs): the target is reward + bootstrap * next value,
        bootstrap = gamma (n-step: the row's gamma^k) where the episode goes on, 0 where it ended."""
        c = self.config
        reward = td["next", c.reward_key].reshape(-1, 1)
        not_done = 1.0 - td["next", schema.TD_TERMINATED].reshape(-1, 1).to(reward.dtype)
        discount = td["next", schema.TD_DISCOUNT].reshape(-1, 1) if c.n_step > 1 or c.action_repeat > 1 else c.gamma
        return td[c.obs_key], td[c.action_key], reward, discount * not_done, td["next", c.obs_key]

    def update_target(self) -> None:
        _polyak(self.target_critic, self.critic, self.config.tau)

    def _bounded(self, atoms: torch.Tensor, td: TensorDict) -> torch.Tensor:
        """The target atoms [B, A], under mc_bound each at least its row's Monte-Carlo return (a
        max with one number per row keeps every row ascending)."""
        if not self.config.mc_bound:
            return atoms
        return torch.maximum(atoms, td[schema.TD_MC_RETURN].reshape(-1, 1).to(atoms.dtype))

    def _rl_scale(self, q: torch.Tensor, cloned: Optional[tuple]) -> torch.Tensor | float:
        """The divisor of the actor's RL loss: mean |Q| (no gradient) under bc_normalise_q while
        the BC term applies, else 1."""
        if cloned is None or not self.config.bc_normalise_q:
            return 1.0
        return q.detach().abs().mean().clamp_min(1e-6)

    def _cloned_rows(self, td: TensorDict) -> Optional[tuple[torch.Tensor | slice, torch.Tensor]]:
        """(row mask, target actions of those rows) when the BC term applies, else None: the
        offline rows and their demonstrated actions, or (`bc_rows="all"`) every row and its
        stored expert action."""
        if self.config.bc_weight <= 0:
            return None
        if self.config.bc_rows == "all":
            return slice(None), td[schema.TD_EXPERT_ACTION]  # every row, without copying the batch
        return self._offline_rows(td)

    def _offline_rows(self, td: TensorDict) -> Optional[tuple[torch.Tensor, torch.Tensor]]:
        """(mask of the offline rows, their demonstrated actions), or None when the batch has none."""
        if schema.TD_OFFLINE not in td.keys():
            return None
        mask = td[schema.TD_OFFLINE].reshape(-1)
        return (mask, td[self.config.action_key][mask]) if bool(mask.any()) else None


class TQCLoss(_TQCBase):
    """Continuous TQC: actions in [-1, 1]^d."""

    def target(self, td: TensorDict) -> torch.Tensor:
        """The truncated target atoms [B, N*(M-d)], ascending in each row (no gradient): the pooled
        atoms come sorted, and r + gamma * not_done * (atom - alpha * log pi) keeps their order,
        rounding included (each operation is monotone in the atom)."""
        _, _, reward, bootstrap, next_obs = self._unpack(td)
        with torch.no_grad():
            next_action, next_log_prob = self.actor.sample(next_obs, self.generator)
            atoms = truncated_atoms(self.target_critic(next_obs, next_action), self.config.drop_per_critic)
            return self._bounded(reward + bootstrap * (atoms - self.alpha * next_log_prob.unsqueeze(-1)), td)

    def critic_loss(self, td: TensorDict) -> torch.Tensor:
        obs, action, *_ = self._unpack(td)
        return quantile_huber_loss(self.critic(obs, action), self.target(td), target_sorted=True)

    def _bc_term(self, deterministic: torch.Tensor, td: TensorDict, cloned: tuple) -> torch.Tensor:
        """Squared error of the deterministic action against the cloned rows' targets. An expert
        label narrower than the action (the vanilla baseline's force coordinate) covers the first
        dims on every row; the other dims stay cloned toward the demonstrations on the offline rows."""
        rows, target = cloned
        width = target.shape[-1]
        error = (deterministic[rows][:, :width] - target).square().sum(-1)
        if self.config.bc_q_filter:  # the rows' labels are their demonstrated actions (bc_rows "offline")
            obs = td[self.config.obs_key][rows]
            with torch.no_grad():
                q = self._critic_frozen(torch.cat([obs, obs]), torch.cat([target, deterministic[rows].detach()]))
                q_demo, q_actor = q.mean(dim=(0, -1)).chunk(2)
            error = error * (q_demo >= q_actor)
        term = error.mean()
        if width < deterministic.shape[-1]:
            offline = self._offline_rows(td)
            if offline is not None:
                mask, demo = offline
                term = term + (deterministic[mask][:, width:] - demo[:, width:]).square().sum(-1).mean()
        return term

    def actor_loss(self, td: TensorDict) -> TensorDict:
        obs = td[self.config.obs_key]
        mean, log_std = self.actor(obs)
        action, log_prob = self.actor.sample_from(mean, log_std, self.generator)
        q = self._critic_frozen(obs, action).mean(dim=(0, -1))
        cloned = self._cloned_rows(td)
        loss = (self.alpha * log_prob - q).mean() / self._rl_scale(q, cloned)
        if cloned is not None:  # the deterministic action tanh(mean), from the same forward pass
            loss = loss + self.config.bc_weight * self._bc_term(torch.tanh(mean), td, cloned)
        return TensorDict(
            loss_actor=loss,
            loss_alpha=-(self.log_alpha * (log_prob.detach() + self.target_entropy)).mean(),
            entropy=-log_prob.detach().mean(),
        )


class DiscreteTQCLoss(_TQCBase):
    """Discrete TQC: a categorical actor, critics with M quantiles per action; the target is the
    expectation over pi(a'|s') of the truncated pooled atoms of Z(s', a') minus alpha log pi(a'|s')."""

    def target(self, td: TensorDict) -> torch.Tensor:
        """Ascending in each row, as the continuous target: a pi-weighted sum of ascending rows."""
        _, _, reward, bootstrap, next_obs = self._unpack(td)
        with torch.no_grad():
            log_pi = torch.log_softmax(self.actor(next_obs), dim=-1)  # [B, K]
            atoms = truncated_atoms(self.target_critic(next_obs), self.config.drop_per_critic)  # [B, K, A]
            soft = atoms - self.alpha * log_pi.unsqueeze(-1)
            next_atoms = (log_pi.exp().unsqueeze(-1) * soft).sum(dim=-2)  # [B, A]
            return self._bounded(reward + bootstrap * next_atoms, td)

    def critic_loss(self, td: TensorDict) -> torch.Tensor:
        obs, action, *_ = self._unpack(td)
        z = self.critic(obs)  # [N, B, K, M]
        index = action.reshape(1, -1, 1, 1).long().expand(z.shape[0], -1, 1, z.shape[-1])
        return quantile_huber_loss(z.gather(2, index).squeeze(2), self.target(td), target_sorted=True)

    def actor_loss(self, td: TensorDict) -> TensorDict:
        obs = td[self.config.obs_key]
        log_pi = torch.log_softmax(self.actor(obs), dim=-1)
        pi = log_pi.exp()
        q = self._critic_frozen(obs).mean(dim=(0, -1))  # [B, K]
        entropy = -(pi * log_pi).sum(-1)
        cloned = self._cloned_rows(td)
        loss = (pi * (self.alpha * log_pi - q)).sum(-1).mean() / self._rl_scale(q, cloned)
        if cloned is not None:
            rows, demo = cloned
            log_pi_demo = log_pi[rows].gather(-1, demo.reshape(-1, 1).long()).squeeze(-1)
            if self.config.bc_q_filter:  # the demonstrated index against the actor's own choice
                q_rows = q[rows]
                q_demo = q_rows.gather(-1, demo.reshape(-1, 1).long()).squeeze(-1)
                log_pi_demo = log_pi_demo * (q_demo >= q_rows.gather(-1, log_pi[rows].argmax(-1, keepdim=True)).squeeze(-1))
            loss = loss - self.config.bc_weight * log_pi_demo.mean()
        return TensorDict(
            loss_actor=loss,
            loss_alpha=-(self.log_alpha * (self.target_entropy - entropy.detach())).mean(),
            entropy=entropy.detach().mean(),
        )


def _start_near_zero(actor: TanhGaussianActor, action_dim: int, std: float) -> None:
    """Output layer with tiny weights (as DDPG's) and a log-std bias of log(std): the first actions
    are ~N(0, std) whatever the observation. Where action 0 is a safe default (SwRL's S_R
    accelerations: hold the grasp pose), early exploration then stays near it instead of a uniform
    spread over the box."""
    if std <= 0:
        raise ValueError(f"actor_init_std must be > 0, got {std}")
    out = actor.net[-1]
    with torch.no_grad():
        out.weight.uniform_(-3e-3, 3e-3)
        out.bias[:action_dim].zero_()
        out.bias[action_dim:].fill_(math.log(std))


def _flat_dim(space: gym.spaces.Box) -> int:
    return int(np.prod(space.shape))


class TQCAgent:
    """One TQC policy for a Box or Discrete action space.

    `act(obs, deterministic)` takes one observation (numpy) and returns an env action;
    `update(batch)` takes utd * batch_size transitions (policy-space actions: continuous ones in
    [-1, 1], see `action_to_policy`) and returns float metrics.
    """

    def __init__(
        self,
        observation_space: gym.spaces.Box,
        action_space: gym.spaces.Box | gym.spaces.Discrete,
        config: TQCConfig = TQCConfig(),
        device: str | torch.device = "cpu",
    ):
        for name in ("n_critics", "n_quantiles", "batch_size", "utd", "n_step"):
            if getattr(config, name) < 1:
                raise ValueError(f"TQC {name} must be >= 1, got {getattr(config, name)} (--{name.replace('_', '-')})")
        if not 0.0 <= config.gamma < 1.0:
            raise ValueError(f"gamma must be in [0, 1), got {config.gamma} (TQCConfig.gamma; --sr-gamma for the S_R policy)")
        if config.bc_weight < 0:
            raise ValueError(f"bc_weight must be >= 0, got {config.bc_weight}")
        if config.noise_beta < 0:
            raise ValueError(f"noise_beta must be >= 0 (0 white, 1 pink), got {config.noise_beta} (--sr-noise-beta)")
        if config.bc_rows not in BC_ROWS:
            raise ValueError(f"bc_rows must be one of {', '.join(BC_ROWS)}, got {config.bc_rows!r}")
        if config.bc_q_filter and config.bc_rows != "offline":
            raise ValueError("bc_q_filter compares the critic's value of the demonstrated action with the actor's: "
                             f"it needs bc_rows='offline', got {config.bc_rows!r}")
        if config.action_repeat < 1:
            raise ValueError(f"action_repeat must be >= 1, got {config.action_repeat} (--sr-action-repeat)")
        if config.action_repeat > 1 and (config.n_step > 1 or config.mc_bound):
            raise ValueError("action_repeat already sums each held action's rewards (a k-step target): it cannot be "
                             f"combined with n_step={config.n_step} or mc_bound={config.mc_bound}")
        if config.mc_bound and config.n_step > 1:
            raise ValueError(f"mc_bound lower-bounds 1-step targets; it cannot be combined with n_step={config.n_step}")
        if config.drop_per_critic >= config.n_quantiles:
            raise ValueError(
                f"drop_per_critic={config.drop_per_critic} must be below n_quantiles={config.n_quantiles}"
            )
        self.config, self.device = config, torch.device(device)
        self.discrete = isinstance(action_space, gym.spaces.Discrete)
        if self.discrete and config.action_repeat > 1:
            raise ValueError(f"action_repeat holds a continuous action; the discrete policy decides every step (got {config.action_repeat})")
        if not self.discrete and not isinstance(action_space, gym.spaces.Box):
            raise ValueError(f"TQCAgent handles Box or Discrete action spaces, got {action_space}")
        if not isinstance(observation_space, gym.spaces.Box):
            raise ValueError(f"TQCAgent needs a Box observation space, got {observation_space} (flatten it with a wrapper)")
        obs_shape = tuple(observation_space.shape)

        def features():
            return make_features(config.features, obs_shape, config.lstm_hidden)

        hidden = dict(layer_norm=config.layer_norm)
        critic_args = (config.n_critics, config.n_quantiles, tuple(config.critic_hidden), config.layer_norm)
        if self.discrete:
            n_actions = int(action_space.n)
            actor = CategoricalActor(features(), n_actions, tuple(config.actor_hidden), **hidden)
            critic = QuantileCritic(features(), *critic_args, n_actions=n_actions)
            target_entropy = config.discrete_entropy_scale * math.log(n_actions)
            loss_cls = DiscreteTQCLoss
        else:
            self.low = torch.as_tensor(action_space.low, dtype=torch.float32).flatten()
            self.high = torch.as_tensor(action_space.high, dtype=torch.float32).flatten()
            action_dim = _flat_dim(action_space)
            actor = TanhGaussianActor(features(), action_dim, tuple(config.actor_hidden), **hidden)
            if config.actor_init_std is not None:
                _start_near_zero(actor, action_dim, config.actor_init_std)
            critic = QuantileCritic(features(), *critic_args, action_dim=action_dim)
            target_entropy = -float(action_dim)
            loss_cls = TQCLoss
        if config.target_entropy is not None:
            target_entropy = config.target_entropy
        self.action_space = action_space
        self.loss = loss_cls(actor, critic, config, target_entropy).to(self.device)
        adam = dict(lr=config.lr, fused=True)  # one kernel per parameter group (CPU and CUDA)
        self.optimizers = {
            "actor": torch.optim.Adam(self.loss.actor.parameters(), **adam),
            "critic": torch.optim.Adam(self.loss.critic.parameters(), **adam),
            "alpha": torch.optim.Adam([self.loss.log_alpha], **adam),
        }
        self._acting_actor: nn.Module | None = None  # act_with_snapshot
        self._noise: NoiseStream | None = None  # coloured acting noise (noise_beta > 0), per episode
        self._held, self._held_for = None, 0  # action_repeat: the last decision and the steps it has acted

    def fit_obs_norm(self, frames: torch.Tensor) -> None:
        """Fit the input statistics of every network (actor, critic, target) on `frames`
        [N, frame_size]: the per-feature mean and std, the std floored at `obs_norm_min_std`."""
        frames = frames.reshape(-1, frames.shape[-1]).to(self.device, torch.float32)
        for module in self.loss.modules():
            if isinstance(module, Standardize):
                module.fit(frames, self.config.obs_norm_min_std)

    # acting -----------------------------------------------------------------------------------
    def act_with_snapshot(self, on: bool) -> None:
        """Act with a private copy of the actor, refreshed by `sync_snapshot`, instead of the live
        one that learners running meanwhile write (SwRL's `act_while_learning`); off: the live one."""
        self._acting_actor = copy.deepcopy(self.loss.actor) if on else None

    def sync_snapshot(self) -> None:
        self._acting_actor.load_state_dict(self.loss.actor.state_dict())  # in place: no new tensors

    def start_episode(self, max_steps: int) -> None:
        """A new episode of at most `max_steps` steps: coloured acting noise starts a new sequence
        of that length (white noise needs nothing), and a held action (action_repeat) ends."""
        self._held, self._held_for = None, 0
        if self.config.noise_beta > 0 and not self.discrete:
            self._noise = NoiseStream(self.config.noise_beta, len(self.low), max_steps)

    @torch.inference_mode()
    def act(self, obs, deterministic: bool = False):
        repeat = self.config.action_repeat  # > 1 only for a continuous actor (checked at init)
        if repeat > 1 and self._held is not None and self._held_for < repeat:
            self._held_for += 1  # between decisions: the last one's action, no forward pass
            return self._held.copy()
        x = torch.as_tensor(np.asarray(obs), dtype=torch.float32, device=self.device).unsqueeze(0)
        actor = self.loss.actor if self._acting_actor is None else self._acting_actor
        if self.discrete:
            logits = actor(x)[0]
            if deterministic:
                return int(logits.argmax())
            return int(torch.multinomial(torch.softmax(logits, -1), 1))
        if deterministic:
            a = actor.deterministic(x)
        elif self.config.noise_beta > 0:
            if self._noise is None:
                self.start_episode(DEFAULT_NOISE_STEPS)
            mean, log_std = actor(x)
            a = torch.tanh(mean + log_std.exp() * self._noise.next().to(mean.device))
        else:
            a = actor.sample_action(x)
        a = a[0].cpu()
        env_action = (self.low + (a + 1.0) * 0.5 * (self.high - self.low)).numpy().reshape(self.action_space.shape)
        if repeat > 1:
            self._held, self._held_for = env_action.copy(), 1
        return env_action

    def action_to_policy(self, env_action) -> torch.Tensor:
        """An env action as the learner stores it: the index, or the box mapped to [-1, 1]."""
        if self.discrete:
            return torch.as_tensor(int(env_action), dtype=torch.int64)
        a = torch.as_tensor(np.asarray(env_action), dtype=torch.float32).flatten()
        return (2.0 * (a - self.low) / (self.high - self.low) - 1.0).clamp(-1.0, 1.0)

    # learning ---------------------------------------------------------------------------------
    def use_generator(self, seed: int) -> None:
        """Draw the update's noise from a generator of this agent's own (seeded): the update then
        depends only on its batch and this agent's state, whichever thread runs it and whatever
        else draws random numbers meanwhile (SwRL's policies learn in parallel threads)."""
        self.loss.generator = torch.Generator(self.device).manual_seed(seed)

    def update(self, batch: TensorDict) -> dict[str, float]:
        """`utd` critic steps (one target update each) on consecutive batch_size chunks, then one
        actor and temperature step on the last chunk."""
        c, loss, opt = self.config, self.loss, self.optimizers
        n = batch.batch_size[0]
        if n != c.utd * c.batch_size:
            raise ValueError(f"update wants utd * batch_size = {c.utd * c.batch_size} transitions, got {n}")
        batch = batch.to(self.device)
        for chunk in batch.split(c.batch_size):
            loss_critic = loss.critic_loss(chunk)
            opt["critic"].zero_grad(set_to_none=True)
            loss_critic.backward()
            opt["critic"].step()
            loss.update_target()
        out = loss.actor_loss(chunk)
        opt["actor"].zero_grad(set_to_none=True)
        opt["alpha"].zero_grad(set_to_none=True)
        (out["loss_actor"] + (out["loss_alpha"] if c.autotune_alpha else 0.0)).backward()
        opt["actor"].step()
        if c.autotune_alpha:
            opt["alpha"].step()
        values = torch.stack([loss_critic.detach(), out["loss_actor"].detach(), out["entropy"], loss.alpha])
        return dict(zip(("loss_critic", "loss_actor", "entropy", "alpha"), values.tolist()))

    # state ------------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, torch.Tensor]:
        return self.loss.state_dict()

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        self.loss.load_state_dict(state)

    def optimizer_state_dict(self) -> dict:
        """Optimizer states, and the update generator's state where the agent has one."""
        out = {name: o.state_dict() for name, o in self.optimizers.items()}
        if self.loss.generator is not None:
            out["generator"] = self.loss.generator.get_state()
        return out

    def load_optimizer_state_dict(self, state: dict) -> None:
        for name, o in self.optimizers.items():
            o.load_state_dict(state[name])
        if self.loss.generator is not None and "generator" in state:
            self.loss.generator.set_state(state["generator"])
