"""The actor and critic networks of an HPPO level.

Layout of the states, for M links, K RBs (`rl.env`, `rl.period.observation`):

- s_eta [N, D], D = 3M + MK + 1: ``[alpha_m (M), fading (M*K, link-major), v_m (M),
  link mask (M), t / T (1)]``;
- s_p [N, D + MK]: s_eta, then the one-hot of each link's chosen RB (M*K, link-major)
  (:func:`power_level_state`).

Every actor maps a state [N, S] to logits that view as [N, M, C] (C = K at the RB level, P at
the power level); every critic maps it to [N, 1]. Weights are initialised orthogonally
(CleanRL) from the caller's ``torch.Generator``; nothing here draws from the global RNG.
"""

from __future__ import annotations

import math

import torch
from torch import nn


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
