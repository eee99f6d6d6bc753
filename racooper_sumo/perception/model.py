"""BEV detector: encoder Gamma_theta (Eq. 1), fusion Gamma_phi (Eq. 9), heads Gamma_c / Gamma_r.

Encoder: V2X-Sim-style occupancy input (one channel per height bin, 0.5 m voxels over the
64 m x 64 m RSU grid, 128 x 128) reduced by two stride-2 stages to the 32 x 32 fusion map of
``FeatureConfig.channels`` channels. Its output passes a ReLU, so features are >= 0. The
occupancy encoder is chosen over PointPillars because it needs no point-wise network and
trains in minutes on a CPU; V2X-Sim's own benchmark detector uses the same input.

Heads on a (fused) map: a shared 3x3 trunk, then per cell and anchor (yaw 0 and pi/2, car-sized)
a classification logit, a 5-value regression (dx, dy, log l, log w, yaw residual) and a 2-way
direction bin. The confidence map (Eq. 2) is the sigmoid of the classification, max over anchors
(as in Where2comm).

Fusion: element-wise max over the RSU's features and the cells received from CAVs (F-Cooper,
the default) or a learned per-cell attention over agents (``perception.fusion = "attention"``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import torch
from torch import Tensor, nn

from racooper_sumo.config import FeatureConfig, PerceptionConfig
from racooper_sumo.perception.selection import max_fusion

ANCHOR_YAWS_RAD = (0.0, math.pi / 2)
"""Anchor headings [rad] per cell."""
ANCHOR_LENGTH_M = 4.5
ANCHOR_WIDTH_M = 1.8
REG_DIM = 5
"""Regression values per anchor: dx, dy (in cells), log(l / l_a), log(w / w_a), yaw - yaw_a."""


class HeadOutput(NamedTuple):
    cls_logits: Tensor
    """Shape [B, A, X, Y]."""
    reg: Tensor
    """Shape [B, A, REG_DIM, X, Y]."""
    dir_logits: Tensor
    """Shape [B, A, 2, X, Y]."""


def _conv(c_in: int, c_out: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, 3, stride=stride, padding=1, bias=False),
        nn.BatchNorm2d(c_out),
        nn.ReLU(inplace=True),
    )


class AttentionFusion(nn.Module):
    """Per-cell softmax attention over the agents that have a cell (RSU always has it)."""

    def __init__(self, channels: int) -> None:
        super().__init__()
        self.score = nn.Conv2d(2 * channels, 1, 1)

    def forward(
        self, rsu_features: Tensor, cav_features: Tensor, sent: Tensor, cav_mask: Tensor | None
    ) -> Tensor:
        agents = torch.cat([rsu_features[:, None], cav_features], dim=1)  # [E, 1+M, C, X, Y]
        num_envs, num_agents = agents.shape[:2]
        present = torch.ones(agents.shape[0], num_agents, *agents.shape[-2:], dtype=torch.bool)
        present = present.to(agents.device)
        cav_present = sent.bool()
        if cav_mask is not None:
            cav_present = cav_present & cav_mask[:, :, None, None]
        present[:, 1:] = cav_present
        ego = rsu_features[:, None].expand_as(agents)
        pair = torch.cat([agents, ego], dim=2).flatten(0, 1)
        logits = self.score(pair).view(num_envs, num_agents, *agents.shape[-2:])
        logits = logits.masked_fill(~present, float("-inf"))
        weights = torch.softmax(logits, dim=1)[:, :, None]
        return (weights * agents.masked_fill(~present[:, :, None], 0.0)).sum(dim=1)


class BevDetector(nn.Module):
    """Gamma_theta, Gamma_phi, Gamma_c and Gamma_r on the RSU's BEV grid."""

    def __init__(self, perception: PerceptionConfig, features: FeatureConfig) -> None:
        super().__init__()
        self.perception = perception
        self.features = features
        channels = features.channels
        reduction = perception.voxels_xy // features.grid_cells_x
        if reduction != 4 or features.grid_cells_x != features.grid_cells_y:
            raise ValueError(
                f"the encoder reduces the {perception.voxels_xy}-voxel grid by 4 to a square "
                f"fusion map; got features.grid_cells_x={features.grid_cells_x}, "
                f"grid_cells_y={features.grid_cells_y} (set voxel_xy_m so the ratio is 4)"
            )
        self.encoder = nn.Sequential(
            _conv(perception.voxels_z, 32, stride=2),
            _conv(32, 32),
            _conv(32, 64, stride=2),
            _conv(64, 64),
            _conv(64, channels),
        )
        self.trunk = nn.Sequential(_conv(channels, channels), _conv(channels, channels))
        anchors = len(ANCHOR_YAWS_RAD)
        self.cls_head = nn.Conv2d(channels, anchors, 1)
        self.reg_head = nn.Conv2d(channels, anchors * REG_DIM, 1)
        self.dir_head = nn.Conv2d(channels, anchors * 2, 1)
        # Focal-loss prior: start with p(object) = 0.01 so the background does not swamp training.
        nn.init.constant_(self.cls_head.bias, -math.log(99.0))
        self.attention = AttentionFusion(channels) if perception.fusion == "attention" else None

    def encode(self, voxels: Tensor) -> Tensor:
        """F_m = Gamma_theta(chi_m) (Eq. 1). voxels [B, Z, 128, 128] -> [B, C, 32, 32]."""
        return self.encoder(voxels.float())

    def fuse(
        self, rsu_features: Tensor, cav_features: Tensor, sent: Tensor, cav_mask: Tensor | None
    ) -> Tensor:
        """F_fused (Eq. 9) from F_0 [E, C, X, Y], F_m [E, M, C, X, Y] and the cells received."""
        if self.attention is not None:
            return self.attention(rsu_features, cav_features, sent, cav_mask)
        return max_fusion(rsu_features, cav_features, sent, cav_mask)

    def heads(self, features: Tensor) -> HeadOutput:
        """Gamma_c and Gamma_r on a BEV map [B, C, X, Y]."""
        trunk = self.trunk(features)
        batch, _, size_x, size_y = trunk.shape
        anchors = len(ANCHOR_YAWS_RAD)
        return HeadOutput(
            cls_logits=self.cls_head(trunk),
            reg=self.reg_head(trunk).view(batch, anchors, REG_DIM, size_x, size_y),
            dir_logits=self.dir_head(trunk).view(batch, anchors, 2, size_x, size_y),
        )

    @staticmethod
    def confidence_from(head: HeadOutput) -> Tensor:
        """C = sigmoid of the classification, max over anchors (Eq. 2-3). Shape [B, X, Y]."""
        return torch.sigmoid(head.cls_logits).amax(dim=1)

    def confidence(self, features: Tensor) -> Tensor:
        return self.confidence_from(self.heads(features))
