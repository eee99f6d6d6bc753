"""What the RSU receives of BEV features sent at Q bits a value (Eq. 13's Q)."""

from __future__ import annotations

import torch
from torch import Tensor


def quantise(features: Tensor, bits_per_value: int) -> Tensor:
    """Features as received when each value travels in ``bits_per_value`` bits. Same shape.

    32: float32, unchanged. 16: IEEE half precision (rounded to nearest). 8: uniform levels
    over [0, max] of each map's channel (the encoder's ReLU makes features >= 0), rounded to
    nearest; the C per-channel scales travel with the map's first cell (negligible beside the
    cells). Shapes: any [..., C', H, W]; the max is taken over the last two axes.
    """
    if bits_per_value == 32:
        return features
    if bits_per_value == 16:
        return features.to(torch.float16).to(features.dtype)
    if bits_per_value == 8:
        levels = 255.0
        scale = features.amax(dim=(-2, -1), keepdim=True).clamp_min(1e-12) / levels
        return torch.round(features / scale).clamp(0, levels) * scale
    raise ValueError(f"bits_per_value={bits_per_value} must be 32, 16 or 8")
