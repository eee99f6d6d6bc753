"""The actor and critic networks of an HPPO level: an MLP on the flat state, or a set network
that reads the state link by link.

Layout of the states, for M links, K RBs (`rl.env`, `rl.period.observation`):

- s_eta [N, D], D = 3M + MK + 1: ``[alpha_m (M), fading (M*K, link-major), v_m (M),
  link mask (M), t / T (1)]``;
- s_p [N, D + MK]: s_eta, then the one-hot of each link's chosen RB (M*K, link-major)
  (:func:`power_level_state`).

Every actor maps a state [N, S] to logits that view as [N, M, C] (C = K at the RB level, P at
the power level); every critic maps it to [N, 1]. Weights are initialised orthogonally
(CleanRL) from the caller's ``torch.Generator``; nothing here draws from the global RNG.

``"mlp"`` (Table II): a ReLU MLP on the flat state, so each output is tied to a slot index.
``"set"``: per-link features ``[alpha_m, fading_m (K), v_m, mask_m, t/T]`` (the power level
adds the one-hot of RB_m and the number of present links on each RB), a per-link encoder
shared by all links, :data:`SET_BLOCKS` residual blocks of masked self-attention over the
present links, then a per-link head giving that link's C logits (actor), or mean and max
pooling over the present links and an MLP to one value (critic). The actor is permutation-
equivariant over links and the critic invariant, up to floating-point rounding. None of its
weights depends on M: it reads a state of any M (`links_of_state`), and a padded slot changes
nothing on the present links (attention and pooling leave it out), so its present links' outputs
at M slots equal those at M' > M slots with the extra slots padded, up to rounding.
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional

NETWORKS = ("mlp", "set")
"""Choices of `HPPOConfig.network`."""

SET_WIDTH = 64
"""Width of the set network's per-link features, attention and heads."""
SET_HEADS = 2
"""Attention heads of each block (SET_WIDTH / SET_HEADS features a head)."""
SET_BLOCKS = 1
"""Self-attention blocks over links."""


def power_level_state(
    s_eta: torch.Tensor, rb_index: torch.Tensor, num_rbs: int, out: torch.Tensor | None = None
) -> torch.Tensor:
    """s_p of Eq. (20): s_eta followed by the one-hot of each link's RB. Shape [N, D + M*K].

    ``out``, when given, is written in place (a rollout buffer's row) and returned."""
    num_envs, obs_dim = s_eta.shape
    if out is None:
        out = s_eta.new_empty(num_envs, obs_dim + rb_index.shape[1] * num_rbs)
    out[:, :obs_dim] = s_eta
    one_hot = out[:, obs_dim:].view(num_envs, -1, num_rbs)
    one_hot.zero_().scatter_(2, rb_index.unsqueeze(-1), 1.0)
    return out


def orthogonal_linear(
    in_features: int, out_features: int, gain: float, generator: torch.Generator
) -> nn.Linear:
    """nn.Linear with orthogonal weights (``gain``) drawn from ``generator`` and zero bias."""
    # skip_init: nn.Linear's default init would draw from the global RNG.
    linear = nn.utils.skip_init(nn.Linear, in_features, out_features)
    nn.init.orthogonal_(linear.weight, gain, generator)
    nn.init.zeros_(linear.bias)
    return linear


class MLP(nn.Module):
    """Fully connected ReLU network; orthogonal init from the caller's generator (CleanRL)."""

    def __init__(
        self,
        in_features: int,
        hidden_sizes: tuple[int, ...],
        out_features: int,
        out_gain: float,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        widths = (in_features, *hidden_sizes, out_features)
        layers: list[nn.Module] = []
        for index, (width_in, width_out) in enumerate(zip(widths[:-1], widths[1:], strict=True)):
            last = index == len(widths) - 2
            layers.append(
                orthogonal_linear(
                    width_in, width_out, out_gain if last else math.sqrt(2), generator
                )
            )
            if not last:
                layers.append(nn.ReLU())
        self.net = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


def set_state_dim(num_links: int, num_rbs: int, power_level: bool) -> int:
    """The state length the set network reads: D for s_eta, D + MK for s_p."""
    obs_dim = 3 * num_links + num_links * num_rbs + 1
    return obs_dim + (num_links * num_rbs if power_level else 0)


def links_of_state(width: int, num_rbs: int, power_level: bool) -> int:
    """M of a state of ``width`` values (s_eta: 3M + MK + 1; s_p: 3M + 2MK + 1); ValueError
    for a width no M gives."""
    per_link = 3 + num_rbs * (2 if power_level else 1)
    links, rest = divmod(width - 1, per_link)
    if rest or links < 1:
        name = "s_p: 3M + 2MK + 1" if power_level else "s_eta: 3M + MK + 1"
        raise ValueError(
            f"a state of {width} values fits no number of links M at K={num_rbs} ({name} "
            "values, the layout of rl.env)"
        )
    return links


def link_feature_index(num_links: int, num_rbs: int, power_level: bool) -> torch.Tensor:
    """Where each link's features sit in a state of M links: int64 [M, F] (`LinkFeatures`)."""
    m, k = num_links, num_rbs
    obs_dim = set_state_dim(m, k, power_level=False)
    rows = []
    for link in range(m):
        row = [link, *range(m + link * k, m + (link + 1) * k), m + m * k + link]
        row += [2 * m + m * k + link, obs_dim - 1]
        if power_level:
            row += range(obs_dim + link * k, obs_dim + (link + 1) * k)
        rows.append(row)
    return torch.tensor(rows)


class LinkFeatures(nn.Module):
    """Per-link features of a flat state [N, S] -> [N, M, F], and the present links [N, M],
    for a state of any M (read from S, `links_of_state`).

    F = K + 4 at the RB level: ``[alpha_m, fading_m (K), v_m, mask_m, t/T]``; the power level
    adds the one-hot of RB_m (K) and the number of present links on each RB (K). ``num_links``
    is the M whose index is built first (the one trained at); others are built when met."""

    def __init__(self, num_links: int, num_rbs: int, power_level: bool) -> None:
        super().__init__()
        k = num_rbs
        # One gather reads every link's features; one index a state width, not saved with
        # the weights (they do not depend on M).
        self._index = {
            set_state_dim(num_links, k, power_level): link_feature_index(num_links, k, power_level)
        }
        self.mask_column = k + 2  # mask_m's place in a row
        self.power_level = power_level
        self.num_rbs = k
        self.out_features = k + 4 + (2 * k if power_level else 0)

    def index_for(self, width: int) -> torch.Tensor:
        """The gather index of a state of ``width`` values. Shape [M, F]."""
        index = self._index.get(width)
        if index is None:
            links = links_of_state(width, self.num_rbs, self.power_level)
            index = self._index[width] = link_feature_index(links, self.num_rbs, self.power_level)
        return index

    def forward(self, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        features = state[:, self.index_for(state.shape[1]).to(state.device)]
        present = features[..., self.mask_column] > 0.5
        if self.power_level:
            one_hot = features[..., -self.num_rbs :]
            per_rb = (one_hot * present.unsqueeze(-1)).sum(1, keepdim=True)
            features = torch.cat([features, per_rb.expand_as(one_hot)], dim=-1)
        return features, present


class AttentionBlock(nn.Module):
    """Residual block: masked multi-head self-attention over links, then a residual per-link
    feed-forward layer."""

    def __init__(self, width: int, heads: int, generator: torch.Generator) -> None:
        super().__init__()
        self.heads = heads
        self.qkv = orthogonal_linear(width, 3 * width, 1.0, generator)
        self.project = orthogonal_linear(width, width, 1.0, generator)
        self.feed_forward = nn.Sequential(
            orthogonal_linear(width, width, math.sqrt(2), generator),
            nn.ReLU(),
            orthogonal_linear(width, width, 1.0, generator),
        )

    def forward(self, x: torch.Tensor, attend: torch.Tensor) -> torch.Tensor:
        """x [N, M, W]; attend [N, 1, 1, M] (True: that link is attended to)."""
        n, m, width = x.shape
        qkv = self.qkv(x).view(n, m, 3, self.heads, width // self.heads)
        q, k, v = qkv.permute(2, 0, 3, 1, 4)
        mixed = functional.scaled_dot_product_attention(q, k, v, attn_mask=attend)
        x = x + self.project(mixed.transpose(1, 2).reshape(n, m, width))
        return x + self.feed_forward(x)


class LinkEncoder(nn.Module):
    """Flat state [N, S] -> per-link encodings [N, M, W] after self-attention over the present
    links, and the present links [N, M]."""

    def __init__(
        self, num_links: int, num_rbs: int, power_level: bool, generator: torch.Generator
    ) -> None:
        super().__init__()
        self.features = LinkFeatures(num_links, num_rbs, power_level)
        self.embed = nn.Sequential(
            orthogonal_linear(self.features.out_features, SET_WIDTH, math.sqrt(2), generator),
            nn.ReLU(),
            orthogonal_linear(SET_WIDTH, SET_WIDTH, math.sqrt(2), generator),
        )
        self.blocks = nn.ModuleList(
            AttentionBlock(SET_WIDTH, SET_HEADS, generator) for _ in range(SET_BLOCKS)
        )

    def forward(self, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        features, present = self.features(state)
        # A state with no link present attends to all of them (its actions are all ignored).
        attend = (present | ~present.any(-1, keepdim=True))[:, None, None, :]
        x = self.embed(features)
        for block in self.blocks:
            x = block(x, attend)
        return x, present


class SetActor(nn.Module):
    """Per-link logits [N, M, C] from a shared head on each link's encoding."""

    def __init__(
        self,
        num_links: int,
        num_rbs: int,
        num_choices: int,
        power_level: bool,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        self.encoder = LinkEncoder(num_links, num_rbs, power_level, generator)
        self.head = nn.Sequential(
            orthogonal_linear(SET_WIDTH, SET_WIDTH, math.sqrt(2), generator),
            nn.ReLU(),
            orthogonal_linear(SET_WIDTH, num_choices, 0.01, generator),
        )

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        encoded, _ = self.encoder(state)
        return self.head(encoded)


class SetCritic(nn.Module):
    """One value [N, 1] from the mean and max of the present links' encodings."""

    def __init__(
        self, num_links: int, num_rbs: int, power_level: bool, generator: torch.Generator
    ) -> None:
        super().__init__()
        self.encoder = LinkEncoder(num_links, num_rbs, power_level, generator)
        self.head = nn.Sequential(
            orthogonal_linear(2 * SET_WIDTH, SET_WIDTH, math.sqrt(2), generator),
            nn.ReLU(),
            orthogonal_linear(SET_WIDTH, 1, 1.0, generator),
        )

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        encoded, present = self.encoder(state)
        weight = present.unsqueeze(-1).to(encoded.dtype)
        mean = (encoded * weight).sum(1) / weight.sum(1).clamp(min=1.0)
        largest = encoded.masked_fill(~present.unsqueeze(-1), -math.inf).amax(1)
        largest = torch.where(present.any(-1, keepdim=True), largest, 0.0)
        return self.head(torch.cat([mean, largest], dim=-1))


def build_networks(
    network: str,
    state_dim: int,
    num_links: int,
    num_rbs: int,
    num_choices: int,
    power_level: bool,
    hidden_sizes: tuple[int, ...],
    generator: torch.Generator,
) -> tuple[nn.Module, nn.Module]:
    """(actor, critic) of one level, the actor drawn first from ``generator``."""
    if network == "mlp":
        # Small last-layer gain: the policy starts near uniform, the critic near zero scale.
        actor = MLP(state_dim, hidden_sizes, num_links * num_choices, 0.01, generator)
        return actor, MLP(state_dim, hidden_sizes, 1, 1.0, generator)
    if network != "set":
        raise ValueError(f"network={network!r}: unknown; known: {', '.join(NETWORKS)}")
    obs_dim = set_state_dim(num_links, num_rbs, power_level=False)
    given = state_dim - (num_links * num_rbs if power_level else 0)
    if given != obs_dim:
        raise ValueError(
            f"network 'set' reads the s_eta layout of rl.env: 3M + MK + 1 = {obs_dim} values "
            f"for M={num_links}, K={num_rbs}; this observation has {given}: use network 'mlp'"
        )
    actor = SetActor(num_links, num_rbs, num_choices, power_level, generator)
    return actor, SetCritic(num_links, num_rbs, power_level, generator)
