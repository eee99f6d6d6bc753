"""Detector pieces: voxels, targets <-> decoding, the loss, training, weights on disk."""

import dataclasses
import types

import numpy as np
import pytest
import torch
from grid32 import config_32m

from racooper_sumo.perception.bev import voxelize
from racooper_sumo.perception.datasets import V2XSimDataset
from racooper_sumo.perception.detector import (
    evaluate_bounds,
    load_detector,
    load_samples,
    save_detector,
    split_by_scene,
    train_detector,
    training_loss,
    warm_start,
)
from racooper_sumo.perception.loss import detection_loss, encode_targets
from racooper_sumo.perception.metrics import average_precision
from racooper_sumo.perception.model import BevDetector, HeadOutput
from racooper_sumo.perception.postprocess import detect

PERCEPTION = config_32m().perception
FEATURES = config_32m().features


def test_voxelize_marks_the_right_voxel_and_drops_outside_points():
    points = np.array([[0.1, -0.1, 0.2, 0.5, 3], [40.0, 0.0, 1.0, 0.5, 1], [1.0, 1.0, 9.0, 0, 0]])
    grid = voxelize(points.astype(np.float32), PERCEPTION)
    assert grid.shape == (PERCEPTION.voxels_z, 128, 128)
    assert grid.sum() == 1
    # x = 0.1 -> (0.1 + 32) / 0.5 = 64.2 -> 64; y = -0.1 -> 63; z = 0.2 -> (0.2 + 0.5) / 0.5 -> 1
    assert grid[1, 64, 63] == 1


def _perfect_head(gt_boxes):
    """Heads whose logits are +20 exactly at the targets (and -20 elsewhere)."""
    targets = encode_targets(gt_boxes, PERCEPTION, FEATURES)
    logits = torch.where(targets.labels > 0, 20.0, -20.0)
    direction = torch.stack([targets.direction == 0, targets.direction == 1], dim=2).float() * 20
    return HeadOutput(logits, targets.reg.clone(), direction), targets


def test_targets_decode_back_to_the_ground_truth():
    gt = [
        np.array([[3.3, -7.9, 4.5, 1.8, 0.4], [-20.0, 11.0, 12.0, 2.55, 2.9]]),
        np.array([[10.0, 10.0, 8.0, 2.5, -1.6]]),
    ]
    head, _ = _perfect_head(gt)
    detections = detect(head, PERCEPTION)
    assert [len(d) for d in detections] == [2, 1]
    assert average_precision(detections, gt, 0.7) == pytest.approx(1.0)
    boxes = detections[0][np.argsort(detections[0][:, 0])]
    expected = gt[0][np.argsort(gt[0][:, 0])]
    np.testing.assert_allclose(boxes[:, :4], expected[:, :4], atol=1e-4)
    # Heading recovered with its direction, not only modulo pi.
    np.testing.assert_allclose(np.cos(boxes[:, 4] - expected[:, 4]), 1.0, atol=1e-6)


def test_loss_small_for_perfect_heads_and_large_for_wrong_ones():
    gt = [np.array([[3.3, -7.9, 4.5, 1.8, 0.4]])]
    head, targets = _perfect_head(gt)
    perfect = detection_loss(head, targets, PERCEPTION)
    assert float(perfect.total[0]) < 1e-3
    wrong = HeadOutput(-head.cls_logits, head.reg + 0.5, head.dir_logits.flip(2))
    bad = detection_loss(wrong, targets, PERCEPTION)
    assert float(bad.cls[0]) > 1 and float(bad.loc[0]) > 0.1 and float(bad.dir[0]) > 1
    weighted = (
        PERCEPTION.loss_cls_weight * bad.cls
        + PERCEPTION.loss_loc_weight * bad.loc
        + PERCEPTION.loss_dir_weight * bad.dir
    )
    torch.testing.assert_close(bad.total, weighted)


def test_the_validation_split_spans_several_scenes_when_one_is_too_small():
    class Scenes:
        root = "toy"
        scenes = [types.SimpleNamespace(num_frames=10) for _ in range(6)]  # frames 0-59

    one = split_by_scene(Scenes(), val_frames=4, test_frames=20)
    assert one.test == list(range(40, 60)) and one.val == [30, 31, 32, 33]
    assert one.train == list(range(30))  # the rest of the validation scene is unused
    several = split_by_scene(Scenes(), val_frames=25, test_frames=20)
    assert several.val == [*range(10, 15), *range(20, 40)]  # three scenes, the earliest cut
    assert several.train == list(range(10))
    capped = split_by_scene(Scenes(), val_frames=1000, test_frames=20)
    assert capped.train == list(range(10)) and capped.val == list(range(10, 40))


def test_training_reduces_the_loss_and_weights_round_trip(tiny_recording, tmp_path):
    dataset = V2XSimDataset(tiny_recording)
    split = split_by_scene(dataset, val_frames=2, test_frames=3)
    assert not set(split.train) & set(split.test) and not set(split.val) & set(split.test)
    samples = load_samples(dataset, split.train, PERCEPTION)
    torch.manual_seed(0)
    model = BevDetector(PERCEPTION, FEATURES)
    with torch.no_grad():
        before = float(training_loss(model, samples, np.random.default_rng(0)).total)
    weights = tmp_path / "det.pt"
    train_detector(model, samples, [], epochs=3, checkpoint_path=weights, batch_size=3, lr=3e-3)
    model.eval()
    with torch.no_grad():
        after = float(training_loss(model, samples, np.random.default_rng(0)).total)
    assert after < before
    loaded = load_detector(weights, PERCEPTION, FEATURES)
    for a, b in zip(model.state_dict().values(), loaded.state_dict().values(), strict=True):
        torch.testing.assert_close(a, b)
    results = evaluate_bounds(loaded, samples[:3])
    assert [r.setting for r in results] == [
        "rsu_alone",
        "rsu+cav1",
        "rsu+cav2",
        "rsu+cav3",
        "rsu+cav4",
        "all_fused",
    ]
    assert all(0.0 <= r.ap50 <= 1.0 and r.det_loss > 0 for r in results)


def test_load_detector_refuses_other_shapes_and_missing_files(tmp_path):
    model = BevDetector(PERCEPTION, FEATURES)
    path = tmp_path / "det.pt"
    save_detector(model, path, {})
    with pytest.raises(ValueError, match="features.channels"):
        load_detector(path, PERCEPTION, dataclasses.replace(FEATURES, channels=32))
    with pytest.raises(ValueError, match="not found"):
        load_detector(tmp_path / "absent.pt")


def test_warm_start_copies_matching_tensors_and_refuses_other_files(tmp_path):
    source = BevDetector(PERCEPTION, FEATURES)
    path = tmp_path / "source.pt"
    save_detector(source, path, {})
    target = BevDetector(PERCEPTION, FEATURES)
    copied = warm_start(target, path)
    assert copied and all(
        torch.equal(target.state_dict()[name], source.state_dict()[name]) for name in copied
    )
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match=r"junk\.pt \(--init\): not a racooper-sumo"):
        warm_start(target, junk)
