"""BEV average precision: hand-computed cases, the matching rule, and an independent loop."""

import numpy as np
import pytest
from shapely import affinity
from shapely.geometry import box as shapely_box

from racooper_sumo.perception.metrics import (
    ap_at,
    average_precision,
    match_detections,
    true_positives,
    voc_ap,
)

AP_TOL = 1e-12


def _box(x, y=0.0, length=4.0, width=2.0, yaw=0.0):
    return [x, y, length, width, yaw]


def _det(x, score, y=0.0, length=4.0, width=2.0, yaw=0.0):
    return [x, y, length, width, yaw, score]


def _frames(*rows_per_frame, width):
    return [np.array(rows, float).reshape(-1, width) for rows in rows_per_frame]


def test_perfect_detections_give_one():
    gt = _frames([_box(0), _box(10, 5)], [_box(-8, 3, yaw=0.4)], width=5)
    dets = [np.column_stack([g, np.array([0.3, 0.8][: len(g)])]) for g in gt]
    assert average_precision(dets, gt, 0.5) == 1.0
    assert average_precision(dets, gt, 0.7) == 1.0


def test_no_detections_give_zero():
    gt = _frames([_box(0)], [_box(5)], width=5)
    assert average_precision([np.zeros((0, 6)), np.zeros((0,))], gt, 0.5) == 0.0
    assert average_precision([[], []], gt, 0.5) == 0.0


def test_no_ground_truth_anywhere_gives_zero():
    dets = _frames([_det(0, 0.9)], [], width=6)
    assert average_precision(dets, [np.zeros((0, 5)), []], 0.5) == 0.0
    assert average_precision([], [], 0.5) == 0.0


def test_two_frames_with_a_false_positive_and_a_miss():
    # Frame 0: GT A at x=0 and B at x=20; frame 1: GT C at x=0. 3 GT in all; B is missed.
    # Ranked: 0.9 on A (TP), 0.8 far from everything in frame 1 (FP), 0.7 on C (TP).
    #   cum TP 1, 1, 2; cum FP 0, 1, 1
    #   precision 1/1, 1/2, 2/3; recall 1/3, 1/3, 2/3
    #   mrec = [0, 1/3, 1/3, 2/3, 1], mpre = [0, 1, 1/2, 2/3, 0]
    #   envelope from the right: [1, 1, 2/3, 2/3, 0]
    #   recall steps: 0 -> 1/3 at precision 1, 1/3 -> 2/3 at 2/3, 2/3 -> 1 at 0
    #   AP = 1/3 * 1 + 1/3 * 2/3 + 1/3 * 0 = 3/9 + 2/9 = 5/9 = 0.5556
    gt = _frames([_box(0), _box(20)], [_box(0)], width=5)
    dets = _frames([_det(0, 0.9)], [_det(10, 0.8, y=10), _det(0, 0.7)], width=6)
    assert average_precision(dets, gt, 0.5) == pytest.approx(5 / 9, abs=AP_TOL)


def test_duplicate_of_a_matched_box_is_a_false_positive():
    # GT A (x=0), B (x=10). Ranked: 0.9 on A (TP), 0.8 on A again (FP), 0.7 on B (TP).
    #   precision 1, 1/2, 2/3; recall 1/2, 1/2, 1
    #   envelope [1, 1, 2/3, 2/3, 0] over mrec [0, 1/2, 1/2, 1, 1]
    #   AP = 1/2 * 1 + 1/2 * 2/3 = 5/6
    gt = _frames([_box(0), _box(10)], width=5)
    dets = _frames([_det(0, 0.9), _det(0.1, 0.8), _det(10, 0.7)], width=6)
    matches = match_detections(dets, gt)
    np.testing.assert_array_equal(true_positives(matches, 0.5), [True, False, True])
    assert average_precision(dets, gt, 0.5) == pytest.approx(5 / 6, abs=AP_TOL)


def test_best_box_already_matched_is_a_false_positive_even_if_another_box_overlaps():
    # GT A at x=0 and B at x=1, both 4x2. Detection 1 (0.9) sits on A: TP.
    # Detection 2 (0.8) at x=0.4:
    #   IoU with A: overlap 3.6 x 2 = 7.2, union 16 - 7.2 = 8.8 -> 0.818 (best, but matched)
    #   IoU with B: overlap 3.4 x 2 = 6.8, union 16 - 6.8 = 9.2 -> 0.739 (>= 0.5, unmatched)
    # The VOC / mmdet rule looks only at the best box, so detection 2 is a FP:
    #   precision 1, 1/2; recall 1/2, 1/2 -> AP = 1/2 * 1 = 0.5
    # (matching the best *unmatched* box instead would give TP, TP and AP = 1.)
    gt = _frames([_box(0), _box(1)], width=5)
    dets = _frames([_det(0, 0.9), _det(0.4, 0.8)], width=6)
    matches = match_detections(dets, gt)
    np.testing.assert_array_equal(matches.best_gt, [0, 0])
    np.testing.assert_allclose(matches.best_iou, [1.0, 7.2 / 8.8], atol=1e-9)
    np.testing.assert_array_equal(true_positives(matches, 0.5), [True, False])
    assert average_precision(dets, gt, 0.5) == pytest.approx(0.5, abs=AP_TOL)


def test_detections_are_ranked_globally_not_per_frame():
    # Frame 0: GT A; detections 0.3 on A (TP), 0.2 far (FP). Frame 1: GT B; 0.9 on B (TP).
    # Global ranking: 0.9 TP, 0.3 TP, 0.2 FP
    #   precision 1, 1, 2/3; recall 1/2, 1, 1 -> AP = 1/2 * 1 + 1/2 * 1 = 1.0
    # Frame by frame (frame 0 sorted, then frame 1): 0.3 TP, 0.2 FP, 0.9 TP
    #   precision 1, 1/2, 2/3; recall 1/2, 1/2, 1 -> AP = 1/2 * 1 + 1/2 * 2/3 = 5/6
    gt = _frames([_box(0)], [_box(0)], width=5)
    dets = _frames([_det(0, 0.3), _det(15, 0.2)], [_det(0, 0.9)], width=6)
    assert average_precision(dets, gt, 0.5) == pytest.approx(1.0, abs=AP_TOL)
    per_frame = voc_ap(recall=[1 / 2, 1 / 2, 1], precision=[1, 1 / 2, 2 / 3])
    assert per_frame == pytest.approx(5 / 6, abs=AP_TOL)
    # Global ranking makes AP independent of the frame order.
    assert average_precision(dets[::-1], gt[::-1], 0.5) == pytest.approx(1.0, abs=AP_TOL)


def test_ties_keep_frame_order_then_index():
    gt = _frames([_box(0)], [_box(0)], width=5)
    dets = _frames([_det(0, 0.5), _det(0.1, 0.5)], [_det(0, 0.5)], width=6)
    matches = match_detections(dets, gt)
    np.testing.assert_array_equal(matches.frame, [0, 0, 1])
    np.testing.assert_array_equal(matches.index, [0, 1, 0])


def test_frame_with_ground_truth_but_no_detections_lowers_recall():
    # Frame 0: GT A found (TP); frame 1: GT B, no detections. 2 GT in all.
    #   precision [1]; recall [1/2] -> AP = 1/2 * 1 = 0.5
    gt = _frames([_box(0)], [_box(0)], width=5)
    for empty in (np.zeros((0, 6)), np.zeros((0,)), []):
        dets = [np.array([_det(0, 0.9)]), empty]
        assert average_precision(dets, gt, 0.5) == pytest.approx(0.5, abs=AP_TOL)
    # Without the second frame the same detection gives full recall.
    assert average_precision([np.array([_det(0, 0.9)])], gt[:1], 0.5) == 1.0


def test_threshold_decides_a_box_with_iou_zero_point_six():
    # 4x2 boxes offset 1 m along their length: overlap 3 x 2 = 6, union 8 + 8 - 6 = 10 -> 0.6.
    gt = _frames([_box(0)], width=5)
    dets = _frames([_det(1, 0.9)], width=6)
    assert match_detections(dets, gt).best_iou[0] == pytest.approx(0.6, abs=1e-9)
    assert average_precision(dets, gt, 0.5) == 1.0
    assert average_precision(dets, gt, 0.7) == 0.0
    assert ap_at(dets, gt) == {"ap50": 1.0, "ap70": 0.0}


def test_ap_at_custom_thresholds_and_duplicate_keys():
    gt = _frames([_box(0)], width=5)
    dets = _frames([_det(1, 0.9)], width=6)
    assert ap_at(dets, gt, thresholds=(0.25, 0.65)) == {"ap25": 1.0, "ap65": 0.0}
    with pytest.raises(ValueError, match="twice"):
        ap_at(dets, gt, thresholds=(0.5, 0.501))


def test_frame_count_mismatch_names_both_lengths():
    with pytest.raises(ValueError, match=r"detections has 2 frames.*ground_truth has 1"):
        average_precision([[], []], [[]], 0.5)


@pytest.mark.parametrize(
    "dets, gt, threshold, message",
    [
        ([np.zeros((1, 5))], [np.zeros((1, 5))], 0.5, r"detections\[0\] must have shape"),
        ([np.zeros((1, 6))], [np.zeros((1, 6))], 0.5, r"ground_truth\[0\] must have shape"),
        ([[_det(0, np.nan)]], [[_box(0)]], 0.5, "scores must be finite"),
        ([[_det(0, 0.9, length=-4.0)]], [[]], 0.5, r"detections\[0\]: length and width"),
        ([[_det(0, 0.9)]], [[_box(0)]], 0.0, "iou_threshold"),
        ([[]], [[]], 1.5, "iou_threshold"),
    ],
)
def test_bad_input_is_rejected(dets, gt, threshold, message):
    with pytest.raises(ValueError, match=message):
        average_precision(dets, gt, threshold)


def _reference_ap(detections, ground_truth, iou_threshold):
    """Straightforward loops: shapely polygons, a Python sort, greedy matching, VOC sums."""

    def polygon(x, y, length, width, yaw):
        shape = shapely_box(-length / 2, -width / 2, length / 2, width / 2)
        return affinity.translate(affinity.rotate(shape, yaw, (0, 0), use_radians=True), x, y)

    ranked = []
    for frame, dets in enumerate(detections):
        for index, row in enumerate(dets):
            ranked.append((-row[5], frame, index, row))
    ranked.sort(key=lambda item: item[:3])
    num_gt = sum(len(g) for g in ground_truth)
    if num_gt == 0 or not ranked:
        return 0.0
    matched = [[False] * len(g) for g in ground_truth]
    tp, fp = [], []
    for _, frame, _, row in ranked:
        best_iou, best = 0.0, -1
        det_polygon = polygon(*row[:5])
        for j, g in enumerate(ground_truth[frame]):
            gt_polygon = polygon(*g)
            union = det_polygon.union(gt_polygon).area
            iou = det_polygon.intersection(gt_polygon).area / union
            if iou > best_iou:
                best_iou, best = iou, j
        hit = best >= 0 and best_iou >= iou_threshold and not matched[frame][best]
        if hit:
            matched[frame][best] = True
        tp.append(1.0 if hit else 0.0)
        fp.append(0.0 if hit else 1.0)
    cum_tp = np.cumsum(tp)
    cum_fp = np.cumsum(fp)
    recall = list(cum_tp / num_gt)
    precision = list(cum_tp / (cum_tp + cum_fp))
    mrec = [0.0] + recall + [1.0]
    mpre = [0.0] + precision + [0.0]
    for i in range(len(mpre) - 2, -1, -1):
        mpre[i] = max(mpre[i], mpre[i + 1])
    return sum((mrec[i + 1] - mrec[i]) * mpre[i + 1] for i in range(len(mrec) - 1))


def _random_scene(rng, num_frames):
    detections, ground_truth = [], []
    for _ in range(num_frames):
        num_gt = int(rng.integers(0, 6))
        gt = np.column_stack(
            [
                rng.uniform(-15, 15, (num_gt, 2)),
                rng.uniform(3.5, 5.0, num_gt),
                rng.uniform(1.6, 2.2, num_gt),
                rng.uniform(-np.pi, np.pi, num_gt),
            ]
        ).reshape(-1, 5)
        # Jittered copies of some ground truth (some twice), plus clutter.
        copies = gt[rng.random(num_gt) < 0.8]
        copies = np.concatenate([copies, copies[rng.random(len(copies)) < 0.3]])
        copies = copies + rng.normal(0, [0.6, 0.6, 0.2, 0.1, 0.15], copies.shape)
        num_clutter = int(rng.integers(0, 4))
        clutter = np.column_stack(
            [
                rng.uniform(-15, 15, (num_clutter, 2)),
                rng.uniform(3.5, 5.0, num_clutter),
                rng.uniform(1.6, 2.2, num_clutter),
                rng.uniform(-np.pi, np.pi, num_clutter),
            ]
        ).reshape(-1, 5)
        boxes = np.concatenate([copies, clutter])
        boxes[:, 2:4] = np.abs(boxes[:, 2:4])
        # Scores on a coarse grid, so ties across frames exercise the tie order.
        scores = np.round(rng.random(len(boxes)), 1)
        detections.append(np.column_stack([boxes, scores]).reshape(-1, 6))
        ground_truth.append(gt)
    return detections, ground_truth


@pytest.mark.parametrize("seed", range(6))
def test_matches_an_independent_loop_on_random_scenes(seed):
    rng = np.random.default_rng(seed)
    detections, ground_truth = _random_scene(rng, num_frames=int(rng.integers(3, 9)))
    for threshold in (0.3, 0.5, 0.7):
        expected = _reference_ap(detections, ground_truth, threshold)
        got = average_precision(detections, ground_truth, threshold)
        assert isinstance(got, float)
        assert 0.0 <= got <= 1.0
        assert got == pytest.approx(expected, abs=AP_TOL)
    both = ap_at(detections, ground_truth)
    assert both["ap50"] == pytest.approx(_reference_ap(detections, ground_truth, 0.5), abs=AP_TOL)
    assert both["ap70"] == pytest.approx(_reference_ap(detections, ground_truth, 0.7), abs=AP_TOL)
