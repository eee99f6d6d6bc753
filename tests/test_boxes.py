"""Rotated BEV boxes: corners, IoU against hand values and a plain shapely loop, greedy NMS."""

import numpy as np
import pytest
from shapely import affinity
from shapely.geometry import box as shapely_box

from racooper_sumo.perception.boxes import box_corners, rotated_iou_matrix, rotated_nms

IOU_TOL = 1e-9


def _reference_polygon(x, y, length, width, yaw):
    """Independent of box_corners: an axis-aligned shapely box, rotated, then moved."""
    polygon = shapely_box(-length / 2, -width / 2, length / 2, width / 2)
    polygon = affinity.rotate(polygon, yaw, origin=(0.0, 0.0), use_radians=True)
    return affinity.translate(polygon, x, y)


def _reference_iou(a, b):
    pa, pb = _reference_polygon(*a), _reference_polygon(*b)
    union = pa.union(pb).area
    return pa.intersection(pb).area / union if union > 0 else 0.0


def _iou(a, b):
    return rotated_iou_matrix(np.array([a], float), np.array([b], float))[0, 0]


def test_corners_of_a_box_heading_north():
    # Centre (1, 2), 4 m long, 2 m wide, heading +y: the front edge is at y = 2 + 2 = 4, the
    # left side (seen along the heading) at x = 1 - 1 = 0.
    corners = box_corners(np.array([[1.0, 2.0, 4.0, 2.0, np.pi / 2]]))
    expected = [[2.0, 4.0], [0.0, 4.0], [0.0, 0.0], [2.0, 0.0]]
    np.testing.assert_allclose(corners[0], expected, atol=1e-12)


def test_corners_are_counter_clockwise_with_the_box_area():
    rng = np.random.default_rng(0)
    boxes = np.column_stack(
        [rng.uniform(-5, 5, (20, 2)), rng.uniform(0.5, 5, (20, 2)), rng.uniform(-4, 4, 20)]
    )
    c = box_corners(boxes)
    x, y = c[..., 0], c[..., 1]
    shoelace = 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)
    np.testing.assert_allclose(shoelace, boxes[:, 2] * boxes[:, 3], rtol=1e-12)


def test_identical_boxes_have_iou_one():
    box = [3.0, -1.0, 4.5, 1.8, 0.7]
    assert _iou(box, box) == pytest.approx(1.0, abs=IOU_TOL)


def test_disjoint_boxes_have_iou_zero():
    assert _iou([0, 0, 4, 2, 0.3], [10, 0, 4, 2, -0.3]) == 0.0


def test_axis_aligned_squares_offset_by_one_metre():
    # 2x2 squares, centres 1 m apart in x: intersection 1 x 2 = 2, union 4 + 4 - 2 = 6 -> 1/3.
    assert _iou([0, 0, 2, 2, 0], [1, 0, 2, 2, 0]) == pytest.approx(1 / 3, abs=IOU_TOL)


def test_square_rotated_ninety_degrees_is_unchanged():
    base = _iou([0, 0, 2, 2, 0], [1, 0.5, 2, 2, 0])
    assert _iou([0, 0, 2, 2, np.pi / 2], [1, 0.5, 2, 2, 0]) == pytest.approx(base, abs=IOU_TOL)


def test_box_against_itself_rotated_ninety_degrees():
    # 4x2 and the same box turned 90 deg about its centre: the overlap is the central 2x2
    # square, intersection 4, union 8 + 8 - 4 = 12 -> 1/3.
    assert _iou([0, 0, 4, 2, 0], [0, 0, 4, 2, np.pi / 2]) == pytest.approx(1 / 3, abs=IOU_TOL)


def test_yaw_plus_pi_is_the_same_rectangle():
    assert _iou([0, 0, 4, 2, 0.4], [0.5, 0.3, 4, 2, 0.4 + np.pi]) == pytest.approx(
        _iou([0, 0, 4, 2, 0.4], [0.5, 0.3, 4, 2, 0.4]), abs=IOU_TOL
    )


def test_matrix_matches_a_plain_shapely_loop_on_random_boxes():
    rng = np.random.default_rng(7)

    def random_boxes(n):
        return np.column_stack(
            [
                rng.uniform(-6, 6, (n, 2)),
                rng.uniform(1.0, 5.0, n),
                rng.uniform(0.5, 2.5, n),
                rng.uniform(-np.pi, np.pi, n),
            ]
        )

    a, b = random_boxes(40), random_boxes(30)
    expected = np.array([[_reference_iou(ra, rb) for rb in b] for ra in a])
    iou = rotated_iou_matrix(a, b)
    assert iou.shape == (40, 30)
    # The scene is dense enough that both zero and overlapping pairs are exercised.
    assert 0 < np.count_nonzero(expected) < expected.size
    np.testing.assert_allclose(iou, expected, atol=IOU_TOL, rtol=0)
    np.testing.assert_allclose(rotated_iou_matrix(b, a), iou.T, atol=IOU_TOL, rtol=0)


def test_prefilter_keeps_pairs_that_overlap_only_near_a_corner():
    # A 45-deg rotated 4x4 square reaches 2*sqrt(2) = 2.83 m along x; a 1x1 square at x = 3.2
    # starts at 2.7 m, so they overlap by a sliver that both prefilters must let through.
    a = [0.0, 0.0, 4.0, 4.0, np.pi / 4]
    b = [3.2, 0.0, 1.0, 1.0, 0.0]
    assert _iou(a, b) > 0
    assert _iou(a, b) == pytest.approx(_reference_iou(a, b), abs=IOU_TOL)


def test_empty_inputs_give_empty_matrices():
    assert rotated_iou_matrix(np.zeros((0, 5)), np.zeros((3, 5))).shape == (0, 3)
    assert rotated_iou_matrix(np.ones((2, 5)), []).shape == (2, 0)


def test_degenerate_boxes_have_iou_zero():
    assert _iou([0, 0, 0, 0, 0], [0, 0, 0, 0, 0]) == 0.0


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.zeros((2, 4)), "shape"),
        (np.array([[0, 0, 1, 1, np.nan]]), "finite"),
        (np.array([[0, 0, -1, 1, 0]]), ">= 0"),
    ],
)
def test_bad_boxes_are_rejected(bad, message):
    with pytest.raises(ValueError, match=message):
        rotated_iou_matrix(bad, np.zeros((1, 5)))


def test_nms_keeps_the_best_of_a_cluster_and_the_far_box():
    boxes = np.array(
        [
            [0.0, 0.0, 4.0, 2.0, 0.0],
            [0.2, 0.1, 4.0, 2.0, 0.05],
            [-0.3, 0.0, 4.2, 2.0, -0.05],
            [20.0, 5.0, 4.0, 2.0, 1.0],
        ]
    )
    scores = np.array([0.7, 0.9, 0.8, 0.5])
    np.testing.assert_array_equal(rotated_nms(boxes, scores, 0.5), [1, 3])


def test_nms_suppression_is_greedy_not_transitive():
    # A (x=0) and B (x=1) overlap with IoU 1/3, B and C (x=2) too, A and C only touch. With a
    # 0.3 threshold A suppresses B; B, suppressed, no longer suppresses C.
    boxes = np.array([[0, 0, 2, 2, 0], [1, 0, 2, 2, 0], [2, 0, 2, 2, 0]], float)
    scores = np.array([0.9, 0.8, 0.7])
    np.testing.assert_array_equal(rotated_nms(boxes, scores, 0.3), [0, 2])
    # Above 1/3 nothing is suppressed; kept indices come by descending score.
    np.testing.assert_array_equal(rotated_nms(boxes, scores[::-1], 0.5), [2, 1, 0])


def test_nms_ties_keep_the_lower_index_and_empty_input_is_fine():
    boxes = np.array([[0, 0, 2, 2, 0], [0, 0, 2, 2, 0]], float)
    np.testing.assert_array_equal(rotated_nms(boxes, [0.5, 0.5], 0.5), [0])
    kept = rotated_nms(np.zeros((0, 5)), np.zeros(0), 0.5)
    assert kept.shape == (0,) and kept.dtype == np.intp


def test_nms_rejects_mismatched_scores():
    with pytest.raises(ValueError, match="scores"):
        rotated_nms(np.zeros((2, 5)), [0.1], 0.5)
