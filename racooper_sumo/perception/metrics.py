"""Average precision of BEV rotated-box detections, the VOC / mmdet rule of V2X-Sim's benchmark.

Rule (DESIGN.md, "Perception defaults"):

- All detections of all frames are ranked by score globally (descending). Ties keep frame
  order, then the detection's index inside its frame (a stable sort of the concatenation).
- Each detection is compared with every ground-truth box of its own frame. Its best box is the
  one of highest BEV IoU (ties: the lower ground-truth index). It is a true positive when that
  IoU reaches the threshold (``>=``) and that box is not yet matched by a higher-ranked
  detection; otherwise a false positive, even when another, unmatched box overlaps it above
  the threshold.
- Recall = cumulative TP / all ground-truth boxes of all frames (frames without detections
  count); precision = cumulative TP / (cumulative TP + cumulative FP).
- VOC all-points interpolation: AP = sum over recall steps of (delta recall * precision
  envelope), the envelope being the running maximum of precision from the right.

No ground truth in any frame, or no detection at all, gives AP 0.0 (as mmdet's ``eval_map``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from racooper_sumo.perception.boxes import BOX_DIM, as_boxes, rotated_iou_matrix

DETECTION_DIM = BOX_DIM + 1
"""Columns of a detection row: the five box columns, then the score."""

DEFAULT_IOU_THRESHOLDS = (0.5, 0.7)
"""BEV IoU thresholds reported by V2X-Sim's benchmark (AP@0.5, AP@0.7)."""


class MatchResult(NamedTuple):
    """Every detection of every frame in global rank order, with its best ground-truth box.

    All arrays have shape [D], D = number of detections over all frames.
    """

    scores: NDArray[np.float64]
    """Detection scores, descending."""
    frame: NDArray[np.intp]
    """Frame of each detection."""
    index: NDArray[np.intp]
    """Row of each detection inside its frame's array."""
    best_gt: NDArray[np.intp]
    """Ground-truth row of highest IoU in the same frame; -1 when the frame has none."""
    best_iou: NDArray[np.float64]
    """That highest BEV IoU; 0 when the frame has no ground truth."""
    num_gt: int
    """Ground-truth boxes over all frames (the recall denominator)."""


class PrecisionRecall(NamedTuple):
    """Precision and recall after each ranked detection. Shapes [D]."""

    precision: NDArray[np.float64]
    recall: NDArray[np.float64]


def _as_detections(detections: ArrayLike, frame: int) -> NDArray[np.float64]:
    array = np.asarray(detections, dtype=np.float64)
    if array.size == 0:
        return np.zeros((0, DETECTION_DIM))
    if array.ndim != 2 or array.shape[1] != DETECTION_DIM:
        raise ValueError(
            f"detections[{frame}] must have shape (N, {DETECTION_DIM}) "
            f"[x, y, length, width, yaw, score]; got {array.shape}"
        )
    if not np.all(np.isfinite(array[:, BOX_DIM])):
        raise ValueError(f"detections[{frame}]: scores must be finite; got NaN or inf")
    as_boxes(array[:, :BOX_DIM], f"detections[{frame}]")
    return array


def match_detections(
    detections: Sequence[ArrayLike], ground_truth: Sequence[ArrayLike]
) -> MatchResult:
    """Rank all detections globally and find each one's best ground-truth box in its frame.

    ``detections``: one array (N_f, 6) ``[x, y, length, width, yaw, score]`` per frame;
    ``ground_truth``: one array (M_f, 5) ``[x, y, length, width, yaw]`` per frame; metres,
    radians. Empty frames may be (0, 6) / (0, 5) or any empty array such as ``[]``.
    The result does not depend on the IoU threshold, so one match serves several thresholds.
    """
    if len(detections) != len(ground_truth):
        raise ValueError(
            f"detections has {len(detections)} frames but ground_truth has "
            f"{len(ground_truth)}; pass one array per frame to both"
        )
    scores, frames, indices, best_gts, best_ious = [], [], [], [], []
    num_gt = 0
    for frame, (frame_detections, frame_gt) in enumerate(
        zip(detections, ground_truth, strict=True)
    ):
        dets = _as_detections(frame_detections, frame)
        gt = as_boxes(frame_gt, f"ground_truth[{frame}]")
        num_gt += len(gt)
        count = len(dets)
        if gt.shape[0] and count:
            iou = rotated_iou_matrix(dets[:, :BOX_DIM], gt)
            best_gt = np.argmax(iou, axis=1)
            best_iou = iou[np.arange(count), best_gt]
        else:
            best_gt = np.full(count, -1, dtype=np.intp)
            best_iou = np.zeros(count)
        scores.append(dets[:, BOX_DIM])
        frames.append(np.full(count, frame, dtype=np.intp))
        indices.append(np.arange(count, dtype=np.intp))
        best_gts.append(best_gt.astype(np.intp))
        best_ious.append(best_iou)
    if not scores:
        empty = np.zeros(0, dtype=np.intp)
        return MatchResult(np.zeros(0), empty, empty, empty, np.zeros(0), 0)
    all_scores = np.concatenate(scores)
    # Stable sort of the frame-ordered concatenation: ties keep frame order, then index.
    order = np.argsort(-all_scores, kind="stable")
    return MatchResult(
        scores=all_scores[order],
        frame=np.concatenate(frames)[order],
        index=np.concatenate(indices)[order],
        best_gt=np.concatenate(best_gts)[order],
        best_iou=np.concatenate(best_ious)[order],
        num_gt=num_gt,
    )


def true_positives(matches: MatchResult, iou_threshold: float) -> NDArray[np.bool_]:
    """Whether each ranked detection is a true positive at ``iou_threshold``. Shape [D].

    The best box of a detection does not depend on what is matched already, so greedy
    matching reduces to: among the detections whose best IoU reaches the threshold, the
    first-ranked one of each (frame, ground-truth box) is the TP; the rest are FPs.
    """
    if not 0.0 < iou_threshold <= 1.0:
        raise ValueError(f"iou_threshold={iou_threshold} must lie in (0, 1]")
    is_tp = np.zeros(len(matches.scores), dtype=bool)
    candidates = np.flatnonzero(matches.best_iou >= iou_threshold)
    if candidates.size == 0:
        return is_tp
    # One integer per (frame, ground-truth box); candidates are in rank order and np.unique
    # returns the first occurrence of each value.
    gt_key = matches.frame[candidates] * (int(matches.best_gt.max()) + 1)
    gt_key = gt_key + matches.best_gt[candidates]
    _, first = np.unique(gt_key, return_index=True)
    is_tp[candidates[first]] = True
    return is_tp


def precision_recall(matches: MatchResult, iou_threshold: float) -> PrecisionRecall:
    """Precision and recall after each ranked detection at ``iou_threshold``. Shapes [D].

    Requires ground truth somewhere (``matches.num_gt > 0``): recall is undefined otherwise.
    """
    if matches.num_gt <= 0:
        raise ValueError("recall is undefined without ground truth; num_gt must be > 0")
    is_tp = true_positives(matches, iou_threshold)
    cum_tp = np.cumsum(is_tp, dtype=np.float64)
    cum_fp = np.cumsum(~is_tp, dtype=np.float64)
    return PrecisionRecall(precision=cum_tp / (cum_tp + cum_fp), recall=cum_tp / matches.num_gt)


def voc_ap(recall: ArrayLike, precision: ArrayLike) -> float:
    """VOC all-points interpolated AP of a ranked precision/recall curve, in [0, 1].

    ``mrec = [0, recall, 1]``, ``mpre = [0, precision, 0]``; ``mpre`` is made non-increasing
    from the right; AP = sum of (mrec[i+1] - mrec[i]) * mpre[i+1] where recall changes.
    """
    rec = np.asarray(recall, dtype=np.float64).reshape(-1)
    pre = np.asarray(precision, dtype=np.float64).reshape(-1)
    if rec.shape != pre.shape:
        raise ValueError(
            f"recall and precision must have the same length; got {rec.size} and {pre.size}"
        )
    mrec = np.concatenate([[0.0], rec, [1.0]])
    mpre = np.concatenate([[0.0], pre, [0.0]])
    mpre = np.maximum.accumulate(mpre[::-1])[::-1]
    steps = np.flatnonzero(mrec[1:] != mrec[:-1])
    return float(np.sum((mrec[steps + 1] - mrec[steps]) * mpre[steps + 1]))


def _ap_from_matches(matches: MatchResult, iou_threshold: float) -> float:
    if matches.num_gt == 0 or len(matches.scores) == 0:
        # Still validate the threshold, so a bad one fails on empty input too.
        true_positives(matches, iou_threshold)
        return 0.0
    curve = precision_recall(matches, iou_threshold)
    return float(np.clip(voc_ap(curve.recall, curve.precision), 0.0, 1.0))


def average_precision(
    detections: Sequence[ArrayLike], ground_truth: Sequence[ArrayLike], iou_threshold: float
) -> float:
    """BEV AP of rotated-box detections over a set of frames, in [0, 1]. The module's rule.

    ``detections``: list (one per frame) of float arrays (N, 6)
    ``[x, y, length, width, yaw, score]``; ``ground_truth``: list of arrays (M, 5)
    ``[x, y, length, width, yaw]``; metres, radians; ``iou_threshold`` in (0, 1].
    Returns 0.0 when no frame has ground truth or there is no detection.
    """
    return _ap_from_matches(match_detections(detections, ground_truth), iou_threshold)


def ap_at(
    detections: Sequence[ArrayLike],
    ground_truth: Sequence[ArrayLike],
    thresholds: Sequence[float] = DEFAULT_IOU_THRESHOLDS,
) -> dict[str, float]:
    """AP at each IoU threshold, keyed ``"ap50"``, ``"ap70"``, ... (threshold x 100, rounded).

    The IoUs are computed once and shared by all thresholds.
    """
    matches = match_detections(detections, ground_truth)
    result: dict[str, float] = {}
    for threshold in thresholds:
        key = f"ap{round(threshold * 100):d}"
        if key in result:
            raise ValueError(f"thresholds {tuple(thresholds)} give the key {key!r} twice")
        result[key] = _ap_from_matches(matches, threshold)
    return result
