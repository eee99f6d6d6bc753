"""Rotated bird's-eye-view boxes: corners, pairwise IoU and greedy non-maximum suppression.

A box is a row ``[x, y, length, width, yaw]`` in metres and radians: centre ``(x, y)``, yaw
counter-clockwise from +x, length along the heading. Box sets are float arrays of shape [N, 5].
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

BOX_DIM = 5
"""Columns of a box row: x [m], y [m], length [m], width [m], yaw [rad]."""


def as_boxes(boxes: ArrayLike, name: str = "boxes") -> NDArray[np.float64]:
    """Checked float copy of a box set. Shape [N, 5]; any empty input becomes [0, 5].

    Raises ``ValueError`` for another shape, non-finite values or negative sizes.
    """
    array = np.asarray(boxes, dtype=np.float64)
    if array.size == 0:
        return np.zeros((0, BOX_DIM))
    if array.ndim != 2 or array.shape[1] != BOX_DIM:
        raise ValueError(
            f"{name} must have shape [N, {BOX_DIM}] (x, y, length, width, yaw); got {array.shape}"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite; got NaN or inf")
    if np.any(array[:, 2:4] < 0.0):
        raise ValueError(f"{name}: length and width must be >= 0 m; got a negative size")
    return array


def box_corners(boxes: ArrayLike) -> NDArray[np.float64]:
    """Corners of each box [m], counter-clockwise from front-right. Shape [N, 4, 2].

    Order: front-right, front-left, rear-left, rear-right ("front" = +length/2 along the yaw).
    """
    b = as_boxes(boxes)
    # Unit-box corners in the box frame (u along the heading, v to its left), CCW.
    u = np.array([0.5, 0.5, -0.5, -0.5])
    v = np.array([-0.5, 0.5, 0.5, -0.5])
    du = u[None, :] * b[:, 2:3]
    dv = v[None, :] * b[:, 3:4]
    cos_yaw = np.cos(b[:, 4:5])
    sin_yaw = np.sin(b[:, 4:5])
    x = b[:, 0:1] + du * cos_yaw - dv * sin_yaw
    y = b[:, 1:2] + du * sin_yaw + dv * cos_yaw
    return np.stack([x, y], axis=-1)


def box_polygons(boxes: ArrayLike) -> NDArray[np.object_]:
    """Shapely polygons of the boxes. Shape [N] (object array)."""
    return shapely.polygons(box_corners(boxes))


def candidate_pairs(
    boxes_a: NDArray[np.float64],
    boxes_b: NDArray[np.float64],
    polygons_a: NDArray[np.object_],
    polygons_b: NDArray[np.object_],
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Index pairs (i, j) whose boxes may overlap; every other pair has zero intersection.

    Two cheap necessary conditions: the axis-aligned bounding boxes overlap (an STR-tree
    query, so far pairs are never enumerated) and the bounding circles overlap (tighter for
    boxes placed diagonally). Pairs that only touch are dropped: their intersection area is 0.
    """
    rows, cols = shapely.STRtree(polygons_b).query(polygons_a)
    radius_a = 0.5 * np.hypot(boxes_a[rows, 2], boxes_a[rows, 3])
    radius_b = 0.5 * np.hypot(boxes_b[cols, 2], boxes_b[cols, 3])
    distance_sq = np.sum((boxes_a[rows, :2] - boxes_b[cols, :2]) ** 2, axis=1)
    near = distance_sq < (radius_a + radius_b) ** 2
    return rows[near], cols[near]


def rotated_iou_matrix(boxes_a: ArrayLike, boxes_b: ArrayLike) -> NDArray[np.float64]:
    """BEV intersection over union of every pair of rotated boxes. Shape [N, M], in [0, 1].

    Exact polygon intersection (shapely/GEOS) on the pairs that pass the axis-aligned and
    bounding-circle prefilter; the others are 0 without an intersection call. A pair whose
    union has zero area (two degenerate boxes) has IoU 0.
    """
    a = as_boxes(boxes_a, "boxes_a")
    b = as_boxes(boxes_b, "boxes_b")
    iou = np.zeros((len(a), len(b)))
    if iou.size == 0:
        return iou
    polygons_a = box_polygons(a)
    polygons_b = box_polygons(b)
    rows, cols = candidate_pairs(a, b, polygons_a, polygons_b)
    if rows.size == 0:
        return iou
    # Areas from the same polygons as the intersection, so identical boxes give exactly 1.
    area_a = shapely.area(polygons_a)
    area_b = shapely.area(polygons_b)
    intersection = shapely.area(shapely.intersection(polygons_a[rows], polygons_b[cols]))
    union = area_a[rows] + area_b[cols] - intersection
    positive = union > 0.0
    iou[rows, cols] = np.where(positive, intersection / np.where(positive, union, 1.0), 0.0)
    return np.clip(iou, 0.0, 1.0)


def rotated_nms(boxes: ArrayLike, scores: ArrayLike, iou_threshold: float) -> NDArray[np.intp]:
    """Greedy rotated NMS: indices of the kept boxes, by descending score. Shape [K].

    Boxes are visited by descending score (ties: lower index first); a box is kept unless a
    kept box overlaps it with IoU strictly above ``iou_threshold``. The IoU matrix is computed
    once; only the greedy pass over the sorted boxes is a loop.
    """
    b = as_boxes(boxes)
    s = np.asarray(scores, dtype=np.float64).reshape(-1)
    if s.shape != (len(b),):
        raise ValueError(f"scores must have shape [{len(b)}] (one per box); got {s.shape}")
    if not np.all(np.isfinite(s)):
        raise ValueError("scores must be finite; got NaN or inf")
    if not 0.0 <= iou_threshold <= 1.0:
        raise ValueError(f"iou_threshold={iou_threshold} must lie in [0, 1]")
    order = np.argsort(-s, kind="stable")
    overlaps = rotated_iou_matrix(b[order], b[order]) > iou_threshold
    suppressed = np.zeros(len(b), dtype=bool)
    keep = []
    for rank in range(len(b)):
        if suppressed[rank]:
            continue
        keep.append(rank)
        suppressed |= overlaps[rank]
    return order[np.asarray(keep, dtype=np.intp)]
