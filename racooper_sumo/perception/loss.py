"""Training targets and the detection loss L_det (Eq. 16): focal classification, smooth-L1
localisation with the sin-difference trick, direction-bin cross-entropy.

Assignment: a ground-truth box is positive at the fusion-map cell holding its centre, for the
anchor whose heading is nearer its yaw modulo pi; every other (cell, anchor) is negative. The
loss of each sample is normalised by its count of positive anchors (at least 1), so per-sample
losses (one per environment) are comparable across frames with few or many vehicles.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor

from racooper_sumo.config import FeatureConfig, PerceptionConfig
from racooper_sumo.perception.bev import cell_centres_m, cell_index
from racooper_sumo.perception.model import (
    ANCHOR_LENGTH_M,
    ANCHOR_WIDTH_M,
    ANCHOR_YAWS_RAD,
    REG_DIM,
    HeadOutput,
)


class Targets(NamedTuple):
    labels: Tensor
    """1 at positive (anchor, cell), else 0. Shape [B, A, X, Y], float."""
    reg: Tensor
    """Regression targets at positives. Shape [B, A, REG_DIM, X, Y]."""
    direction: Tensor
    """Direction bin at positives (1: heading flipped against the anchor). [B, A, X, Y], long."""


class DetectionLoss(NamedTuple):
    """Per-sample parts of Eq. (16), unweighted, and their weighted sum. Each shape [B]."""

    total: Tensor
    cls: Tensor
    loc: Tensor
    dir: Tensor


def _wrap_pi(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def encode_targets(
    gt_boxes: Sequence[np.ndarray], perception: PerceptionConfig, features: FeatureConfig
) -> Targets:
    """Targets for a batch of frames; ``gt_boxes[b]`` is [N, 5] (x, y, l, w, yaw), RSU frame."""
    cells = features.grid_cells_x
    anchors = len(ANCHOR_YAWS_RAD)
    batch = len(gt_boxes)
    labels = np.zeros((batch, anchors, cells, cells), dtype=np.float32)
    reg = np.zeros((batch, anchors, REG_DIM, cells, cells), dtype=np.float32)
    direction = np.zeros((batch, anchors, cells, cells), dtype=np.int64)
    centres = cell_centres_m(perception, cells)
    cell_m = 2 * perception.grid_half_extent_m / cells
    anchor_yaws = np.array(ANCHOR_YAWS_RAD)
    for b, boxes in enumerate(gt_boxes):
        boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 5)
        index = cell_index(boxes[:, :2], perception, cells)
        inside = index[:, 0] >= 0
        boxes, index = boxes[inside], index[inside]
        if len(boxes) == 0:
            continue
        # Heading residual to each anchor, folded to (-pi/2, pi/2]: the anchor fits modulo pi.
        residual = _wrap_pi(boxes[:, 4:5] - anchor_yaws[None])
        folded = residual - np.pi * np.round(residual / np.pi)
        best = np.argmin(np.abs(folded), axis=1)
        i, j = index[:, 0], index[:, 1]
        rows = np.arange(len(boxes))
        labels[b, best, i, j] = 1.0
        reg[b, best, 0, i, j] = (boxes[:, 0] - centres[i]) / cell_m
        reg[b, best, 1, i, j] = (boxes[:, 1] - centres[j]) / cell_m
        reg[b, best, 2, i, j] = np.log(boxes[:, 2] / ANCHOR_LENGTH_M)
        reg[b, best, 3, i, j] = np.log(boxes[:, 3] / ANCHOR_WIDTH_M)
        reg[b, best, 4, i, j] = folded[rows, best]
        direction[b, best, i, j] = (np.cos(residual[rows, best]) < 0).astype(np.int64)
    return Targets(torch.from_numpy(labels), torch.from_numpy(reg), torch.from_numpy(direction))


def _sigmoid_focal(logits: Tensor, labels: Tensor, alpha: float, gamma: float) -> Tensor:
    p = torch.sigmoid(logits)
    ce = F.binary_cross_entropy_with_logits(logits, labels, reduction="none")
    p_t = p * labels + (1 - p) * (1 - labels)
    alpha_t = alpha * labels + (1 - alpha) * (1 - labels)
    return alpha_t * (1 - p_t) ** gamma * ce


def _anchor_terms(
    head: HeadOutput, targets: Targets, perception: PerceptionConfig
) -> tuple[Tensor, Tensor, Tensor]:
    """L_cls, L_loc and L_dir of every anchor of every cell, before the division by the
    positives: three tensors [B, A, X, Y]."""
    positives = targets.labels
    cls = _sigmoid_focal(head.cls_logits, positives, perception.focal_alpha, perception.focal_gamma)
    pred, target = head.reg, targets.reg
    # sin-difference trick: the yaw term is sin(pred - target), written as products so the
    # loss is smooth and blind to a flip by pi (which the direction bin resolves).
    yaw_pred, yaw_target = pred[:, :, 4], target[:, :, 4]
    yaw_diff = torch.sin(yaw_pred) * torch.cos(yaw_target) - torch.cos(yaw_pred) * torch.sin(
        yaw_target
    )
    loc_terms = F.smooth_l1_loss(pred[:, :, :4], target[:, :, :4], reduction="none", beta=1 / 9)
    yaw_term = F.smooth_l1_loss(yaw_diff, torch.zeros_like(yaw_diff), reduction="none", beta=1 / 9)
    loc = (loc_terms.sum(dim=2) + yaw_term) * positives
    dir_ce = F.cross_entropy(
        head.dir_logits.permute(0, 1, 3, 4, 2).reshape(-1, 2),
        targets.direction.reshape(-1),
        reduction="none",
    ).view_as(positives)
    return cls, loc, dir_ce * positives


def detection_loss(
    head: HeadOutput, targets: Targets, perception: PerceptionConfig
) -> DetectionLoss:
    """L_det = w_cls L_cls + w_loc L_loc + w_dir L_dir per sample (Eq. 16)."""
    num_pos = targets.labels.flatten(1).sum(dim=1).clamp(min=1.0)
    cls, loc, direction = (
        t.flatten(1).sum(dim=1) / num_pos for t in _anchor_terms(head, targets, perception)
    )
    total = (
        perception.loss_cls_weight * cls
        + perception.loss_loc_weight * loc
        + perception.loss_dir_weight * direction
    )
    return DetectionLoss(total=total, cls=cls, loc=loc, dir=direction)


def cell_loss_sums(
    head: HeadOutput, targets: Targets, perception: PerceptionConfig
) -> DetectionLoss:
    """Each cell's share of every term of L_det times the sample's positives, each [B, X, Y].
    A term of a sample is the sum of its cells' shares over max(1, its positives), so a change
    confined to a few cells changes L_det by the change of their shares alone (the step's
    incremental loss and the oracle's look-ahead)."""
    cls, loc, direction = (t.sum(dim=1) for t in _anchor_terms(head, targets, perception))
    total = (
        perception.loss_cls_weight * cls
        + perception.loss_loc_weight * loc
        + perception.loss_dir_weight * direction
    )
    return DetectionLoss(total=total, cls=cls, loc=loc, dir=direction)


def decode_boxes(head: HeadOutput, perception: PerceptionConfig) -> tuple[Tensor, Tensor]:
    """Boxes [B, A*X*Y, 5] (x, y, l, w, yaw) and scores [B, A*X*Y] for every anchor."""
    batch, anchors, size_x, size_y = head.cls_logits.shape
    cell_m = 2 * perception.grid_half_extent_m / size_x
    centres = torch.as_tensor(
        cell_centres_m(perception, size_x), dtype=head.reg.dtype, device=head.reg.device
    )
    reg = head.reg
    x = centres[None, None, :, None] + reg[:, :, 0] * cell_m
    y = centres[None, None, None, :] + reg[:, :, 1] * cell_m
    length = ANCHOR_LENGTH_M * torch.exp(reg[:, :, 2].clamp(max=4.0))
    width = ANCHOR_WIDTH_M * torch.exp(reg[:, :, 3].clamp(max=4.0))
    anchor_yaw = torch.as_tensor(ANCHOR_YAWS_RAD, dtype=reg.dtype, device=reg.device)
    residual = reg[:, :, 4]
    residual = residual - math.pi * torch.round(residual / math.pi)
    flipped = head.dir_logits.argmax(dim=2) == 1
    yaw = anchor_yaw[None, :, None, None] + residual + math.pi * flipped
    yaw = torch.remainder(yaw + math.pi, 2 * math.pi) - math.pi
    boxes = torch.stack([x, y, length, width, yaw], dim=-1).reshape(batch, -1, 5)
    scores = torch.sigmoid(head.cls_logits).reshape(batch, -1)
    return boxes, scores
