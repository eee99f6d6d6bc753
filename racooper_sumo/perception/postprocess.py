"""Post-processing: decoded anchors -> detections (score threshold, rotated BEV NMS, top-N)."""

from __future__ import annotations

import numpy as np

from racooper_sumo.config import PerceptionConfig
from racooper_sumo.perception.boxes import rotated_nms
from racooper_sumo.perception.loss import decode_boxes
from racooper_sumo.perception.model import HeadOutput

PRE_NMS_CANDIDATES = 200
"""Highest-scoring anchors per frame kept before NMS (bounds the NMS cost)."""


def detect(head: HeadOutput, perception: PerceptionConfig) -> list[np.ndarray]:
    """Detections per sample, float arrays [N, 6] = x, y, length, width, yaw, score (RSU frame)."""
    boxes, scores = decode_boxes(head, perception)
    boxes = boxes.detach().cpu().numpy().astype(np.float64)
    scores = scores.detach().cpu().numpy().astype(np.float64)
    results = []
    for sample_boxes, sample_scores in zip(boxes, scores, strict=True):
        keep = np.flatnonzero(sample_scores >= perception.score_threshold)
        keep = keep[np.argsort(-sample_scores[keep], kind="stable")[:PRE_NMS_CANDIDATES]]
        chosen = keep[
            rotated_nms(sample_boxes[keep], sample_scores[keep], perception.nms_iou_threshold)
        ]
        chosen = chosen[: perception.max_detections]
        results.append(np.column_stack([sample_boxes[chosen], sample_scores[chosen]]))
    return results
