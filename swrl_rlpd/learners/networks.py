"""Feature extractors, actors and quantile critics for the TQC and BC learners.

Observations are either flat vectors (Pendulum, CartPole) or the SwRL window [HISTORY, FRAME_SIZE].
Features: `"mlp"` flattens the observation and lets the following MLP read it; `"lstm"` runs an LSTM
over the window (oldest frame first) and keeps its last hidden state (the paper's extractor). A GRU
and a two-layer 1-D convolution over time were measured as cheaper options and did not pay (cpu
preset, one update on a quiet core: LSTM 23 ms, GRU 25 ms, convolution 22 ms, flattened MLP 12 ms).
Both first standardise each frame feature (`Standardize`, identity until fitted: TQC's `obs_norm`,
BC always).

The critic ensemble is ONE module: its N heads are batched linear layers (weights [N, in, out],
evaluated with one `baddbmm` per layer), so N critics cost one kernel per layer instead of a Python
loop. The N heads share one feature extractor: the LSTM is the expensive part of a forward pass
(HISTORY sequential steps) and running it once instead of N times keeps updates fast; the heads
still start from independent weights, which is what gives the ensemble its spread.
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.distributions import Normal

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


def mlp(in_dim: int, hidden: tuple[int, ...], out_dim: int, layer_norm: bool = False) -> nn.Sequential:
    layers: list[nn.Module] = []
    for width in hidden:
        layers.append(nn.Linear(in_dim, width))
        if layer_norm:
            layers.append(nn.LayerNorm(width))
        layers.append(nn.ReLU(inplace=True))  # no backward needs the pre-activation: one tensor less a layer
        in_dim = width
    layers.append(nn.Linear(in_dim, out_dim))
    return nn.Sequential(*layers)


class Standardize(nn.Module):
    """x -> (x - mean) / std over the last axis; mean and std are buffers, saved with the weights.
    Until `fit` they are 0 and 1, which change no bits: an unfitted extractor sees the raw input."""

    def __init__(self, n_features: int):
        super().__init__()
        self.register_buffer("mean", torch.zeros(n_features))
        self.register_buffer("std", torch.ones(n_features))

    @torch.no_grad()
    def fit(self, frames: torch.Tensor, min_std: float) -> None:
        """Per-feature mean and std of `frames` [N, n_features]; the std is floored at `min_std` so
        that a constant feature stays finite."""
        if min_std <= 0:
            raise ValueError(f"min_std must be > 0 (it keeps constant features finite), got {min_std}")
        if not torch.isfinite(frames).all():
            raise ValueError("cannot fit input statistics on non-finite frames")
        self.mean.copy_(frames.mean(0))
        self.std.copy_(frames.std(0, correction=0).clamp_min(min_std))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std


class FlattenFeatures(nn.Module):
    def __init__(self, obs_shape: tuple[int, ...]):
        super().__init__()
        self.n_obs_dims = len(obs_shape)
        self.out_dim = math.prod(obs_shape)
        self.norm = Standardize(obs_shape[-1])

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.norm(obs).flatten(-self.n_obs_dims)


class LSTMFeatures(nn.Module):
    def __init__(self, obs_shape: tuple[int, ...], hidden: int):
        super().__init__()
        if len(obs_shape) != 2:
            raise ValueError(
                f"LSTM features need a [history, frame] observation, got shape {obs_shape}; "
                "use features='mlp' for flat observations"
            )
        self.norm = Standardize(obs_shape[1])
        self.lstm = nn.LSTM(obs_shape[1], hidden, batch_first=True)
        self.out_dim = hidden

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        lead = obs.shape[:-2]
        _, (h, _) = self.lstm(self.norm(obs).reshape(-1, *obs.shape[-2:]))
        return h[-1].reshape(*lead, -1)


FEATURES = ("mlp", "lstm")


def make_features(kind: str, obs_shape: tuple[int, ...], lstm_hidden: int) -> nn.Module:
    if kind == "mlp":
        return FlattenFeatures(obs_shape)
    if kind == "lstm":
        return LSTMFeatures(obs_shape, lstm_hidden)
    raise ValueError(f"unknown features {kind!r}: choose one of {', '.join(FEATURES)}")


class EnsembleLinear(nn.Module):
    """N independent linear layers applied at once: x [B, in] or [N, B, in] -> [N, B, out]."""

    def __init__(self, n: int, in_dim: int, out_dim: int):
        super().__init__()
        bound = 1.0 / math.sqrt(in_dim)  # the same init as nn.Linear, per member
        self.weight = nn.Parameter(torch.empty(n, in_dim, out_dim).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.empty(n, 1, out_dim).uniform_(-bound, bound))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.dim() == 2:
            x = x.expand(self.weight.shape[0], *x.shape)
        return torch.baddbmm(self.bias, x, self.weight)

    def forward_blocks(self, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        """`forward` of the input [x, y] (both [B, .]) without concatenating them: one product per
        block, so that a gradient wanted for y alone skips x's block in the backward pass."""
        n, split = self.weight.shape[0], x.shape[-1]
        out = torch.baddbmm(self.bias, x.expand(n, *x.shape), self.weight[:, :split])
        return torch.baddbmm(out, y.expand(n, *y.shape), self.weight[:, split:])


class EnsembleLayerNorm(nn.Module):
    """LayerNorm with a separate affine per ensemble member."""

    def __init__(self, n: int, width: int):
        super().__init__()
        self.weight = nn.Parameter(torch.ones(n, 1, width))
        self.bias = nn.Parameter(torch.zeros(n, 1, width))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return nn.functional.layer_norm(x, x.shape[-1:]) * self.weight + self.bias


def ensemble_mlp(n: int, in_dim: int, hidden: tuple[int, ...], out_dim: int, layer_norm: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    for width in hidden:
        layers.append(EnsembleLinear(n, in_dim, width))
        if layer_norm:
            layers.append(EnsembleLayerNorm(n, width))
        layers.append(nn.ReLU(inplace=True))  # no backward needs the pre-activation: one tensor less a layer
        in_dim = width
    layers.append(EnsembleLinear(n, in_dim, out_dim))
    return nn.Sequential(*layers)


class TanhGaussianActor(nn.Module):
    """a = tanh(u), u ~ N(mu(s), sigma(s)); actions in [-1, 1] (the agent rescales to the env's box)."""

    def __init__(self, features: nn.Module, action_dim: int, hidden: tuple[int, ...], layer_norm: bool):
        super().__init__()
        self.features = features
        self.net = mlp(features.out_dim, hidden, 2 * action_dim, layer_norm)

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mean, log_std = self.net(self.features(obs)).chunk(2, dim=-1)
        return mean, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)

    def sample(self, obs: torch.Tensor, generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """A reparameterised sample and its log-probability [B] (tanh correction included); the
        noise comes from `generator` (default: torch's global one)."""
        return self.sample_from(*self(obs), generator)

    @staticmethod
    def sample_from(
        mean: torch.Tensor, log_std: torch.Tensor, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """`sample` from the outputs of a forward pass already made (the actor loss reuses its
        mean for the behaviour-cloning term instead of running the actor again)."""
        u = TanhGaussianActor._pre_tanh(mean, log_std, generator)
        # log(1 - tanh(u)^2) written in a numerically stable form
        correction = 2.0 * (math.log(2.0) - u - nn.functional.softplus(-2.0 * u))
        log_prob = (Normal(mean, log_std.exp()).log_prob(u) - correction).sum(-1)
        return torch.tanh(u), log_prob

    @staticmethod
    def _pre_tanh(mean: torch.Tensor, log_std: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
        noise = torch.randn(mean.shape, generator=generator, device=mean.device, dtype=mean.dtype)
        return mean + log_std.exp() * noise

    def sample_action(self, obs: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """`sample`'s action alone, the same draw from the same noise: acting needs no
        log-probability, which costs about as much as the rest of a one-row forward pass."""
        return torch.tanh(self._pre_tanh(*self(obs), generator))

    def deterministic(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self(obs)[0])


class CategoricalActor(nn.Module):
    """Logits over K discrete actions."""

    def __init__(self, features: nn.Module, n_actions: int, hidden: tuple[int, ...], layer_norm: bool):
        super().__init__()
        self.features = features
        self.net = mlp(features.out_dim, hidden, n_actions, layer_norm)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(self.features(obs))


class QuantileCritic(nn.Module):
    """N critics x M quantiles in one module.

    Continuous (`action_dim > 0`): Z(s, a) -> [N, B, M]. Discrete (`n_actions > 0`): Z(s, .) ->
    [N, B, K, M], one quantile set per action.
    """

    def __init__(
        self,
        features: nn.Module,
        n_critics: int,
        n_quantiles: int,
        hidden: tuple[int, ...],
        layer_norm: bool,
        action_dim: int = 0,
        n_actions: int = 0,
    ):
        super().__init__()
        if (action_dim > 0) == (n_actions > 0):
            raise ValueError("QuantileCritic needs exactly one of action_dim (continuous) or n_actions (discrete)")
        self.features = features
        self.n_quantiles = n_quantiles
        self.n_actions = n_actions
        out = n_quantiles * max(n_actions, 1)
        self.heads = ensemble_mlp(n_critics, features.out_dim + action_dim, tuple(hidden), out, layer_norm)

    def forward(self, obs: torch.Tensor, action: torch.Tensor | None = None) -> torch.Tensor:
        x = self.features(obs)
        if action is not None and action.requires_grad and not self.heads[0].weight.requires_grad:
            # the actor loss (frozen weights, dQ/da wanted): the first layer in a features block and
            # an action block, whose backward is the action block's alone
            z = self.heads[0].forward_blocks(x, action)
            for layer in self.heads[1:]:
                z = layer(z)
        else:
            z = self.heads(x if action is None else torch.cat([x, action], dim=-1))
        if self.n_actions:
            z = z.unflatten(-1, (self.n_actions, self.n_quantiles))
        return z
