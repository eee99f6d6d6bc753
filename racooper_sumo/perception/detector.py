"""The pretrained detector: per-frame tensors, training with random partial delivery, evaluation
of the bounds, and the weights shipped inside the package.

Training (``racooper-sumo perception train``) teaches the detector to work at every delivery
level an allocator can produce: for each frame and CAV a budget of cells is drawn (none, all, or
a fraction skewed towards few cells), the CAV sends its top-gain cells (Eq. 4-6, gains from the
current model's own confidence maps), and the loss is taken on the fused map (Eq. 9), on the RSU
alone, and on one CAV alone (its own confidence map drives its selection).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch

from racooper_sumo.config import FeatureConfig, PerceptionConfig
from racooper_sumo.io import torch_save_atomic
from racooper_sumo.perception.bev import voxelize
from racooper_sumo.perception.loss import DetectionLoss, detection_loss, encode_targets
from racooper_sumo.perception.metrics import ap_at
from racooper_sumo.perception.model import BevDetector
from racooper_sumo.perception.postprocess import detect
from racooper_sumo.perception.selection import (
    gain_map,
    request_map,
    top_budget_masks,
)

WEIGHTS_DIR = Path(__file__).resolve().parents[1] / "data"
DEFAULT_WEIGHTS = WEIGHTS_DIR / "detector.pt"
"""Weights shipped in the package, trained by ``racooper-sumo perception train``."""


class FrameSample(NamedTuple):
    """One frame ready for the detector: packed occupancy per agent, presence, ground truth."""

    voxels_packed: np.ndarray
    """np.packbits of uint8 [A, Z, X, Y] occupancy (A = 1 + M agents), flattened."""
    present: np.ndarray
    """Shape [A], bool; agent 0 (the RSU) is always present."""
    gt_boxes: np.ndarray
    """Shape [N, 5] (x, y, length, width, yaw), RSU frame, centres inside the grid."""


def frame_sample(
    points_rsu: Sequence[np.ndarray],
    present: np.ndarray,
    gt_boxes: np.ndarray,
    perception: PerceptionConfig,
) -> FrameSample:
    """Voxelise every agent's points (already in the RSU frame) into one packed sample."""
    grids = np.stack([voxelize(points, perception) for points in points_rsu])
    return voxels_sample(grids, present, gt_boxes)


def voxels_sample(voxels: np.ndarray, present: np.ndarray, gt_boxes: np.ndarray) -> FrameSample:
    """One packed sample of every agent's occupancy, uint8 [A, Z, X, Y] of 0/1 (`voxelize`)."""
    return FrameSample(
        voxels_packed=np.packbits(np.asarray(voxels, dtype=np.uint8).reshape(-1)),
        present=np.asarray(present, dtype=bool),
        gt_boxes=np.asarray(gt_boxes, dtype=np.float64).reshape(-1, 5),
    )


def unpack_voxels(samples: Sequence[FrameSample], perception: PerceptionConfig) -> torch.Tensor:
    """Occupancy of a batch of samples as a float tensor [B, A, Z, X, Y]."""
    agents = len(samples[0].present)
    shape = (agents, perception.voxels_z, perception.voxels_xy, perception.voxels_xy)
    count = int(np.prod(shape))
    grids = [np.unpackbits(s.voxels_packed, count=count).reshape(shape) for s in samples]
    return torch.from_numpy(np.stack(grids)).float()


class EncodedBatch(NamedTuple):
    """Frozen-backbone output for a batch of frames (computed once per period)."""

    rsu_features: torch.Tensor
    """F_0. Shape [B, C, X, Y]."""
    cav_features: torch.Tensor
    """F_m. Shape [B, M, C, X, Y]."""
    cav_mask: torch.Tensor
    """Shape [B, M], bool."""


def encode_batch(model: BevDetector, samples: Sequence[FrameSample]) -> EncodedBatch:
    voxels = unpack_voxels(samples, model.perception)
    batch, agents = voxels.shape[:2]
    features = model.encode(voxels.flatten(0, 1)).view(batch, agents, *model_feature_shape(model))
    present = torch.from_numpy(np.stack([s.present for s in samples]))
    return EncodedBatch(features[:, 0], features[:, 1:], present[:, 1:])


def model_feature_shape(model: BevDetector) -> tuple[int, int, int]:
    features = model.features
    return (features.values_per_cell, features.grid_cells_x, features.grid_cells_y)


def _draw_budgets(rng: np.random.Generator, shape: tuple[int, int], num_cells: int) -> torch.Tensor:
    """Per (frame, CAV) budget in cells: 20% none, 20% all, else num_cells u^3 (mostly few)."""
    kind = rng.random(shape)
    fraction = rng.random(shape) ** 3
    fraction = np.where(kind < 0.2, 0.0, np.where(kind < 0.4, 1.0, fraction))
    return torch.from_numpy(np.floor(fraction * num_cells))


def training_loss(
    model: BevDetector,
    samples: Sequence[FrameSample],
    rng: np.random.Generator,
) -> DetectionLoss:
    """Mean loss over fused-partial, RSU-alone and one-CAV-alone maps of a batch."""
    encoded = encode_batch(model, samples)
    batch, cavs = encoded.cav_mask.shape
    with torch.no_grad():
        rsu_confidence = model.confidence(encoded.rsu_features)
        cav_confidence = model.confidence(encoded.cav_features.flatten(0, 1)).view(
            batch, cavs, *rsu_confidence.shape[-2:]
        )
        gain = gain_map(cav_confidence, request_map(rsu_confidence))
        budgets = _draw_budgets(rng, (batch, cavs), model.features.num_cells)
        budgets = budgets * encoded.cav_mask
        sent = top_budget_masks(gain, budgets, torch.zeros_like(gain, dtype=torch.bool))
    fused = model.fuse(encoded.rsu_features, encoded.cav_features, sent, encoded.cav_mask)
    present_index = []
    for sample in samples:
        cav_ids = np.flatnonzero(sample.present[1:])
        present_index.append(int(rng.choice(cav_ids)) if len(cav_ids) else -1)
    alone = torch.stack(
        [
            encoded.cav_features[b, k] if k >= 0 else encoded.rsu_features[b]
            for b, k in enumerate(present_index)
        ]
    )
    maps = torch.cat([fused, encoded.rsu_features, alone])
    head = model.heads(maps)
    gt = [s.gt_boxes for s in samples]
    targets = encode_targets(gt * 3, model.perception, model.features)
    loss = detection_loss(head, targets, model.perception)
    return DetectionLoss(*(part.mean() for part in loss))


class BoundResult(NamedTuple):
    setting: str
    ap50: float
    ap70: float
    det_loss: float


@torch.no_grad()
def evaluate_bounds(
    model: BevDetector, samples: Sequence[FrameSample], batch_size: int = 16
) -> list[BoundResult]:
    """AP@0.5/0.7 and mean L_det for the RSU alone, RSU + each single CAV, and all fused."""
    model.eval()
    cavs = len(samples[0].present) - 1
    settings = ["rsu_alone"] + [f"rsu+cav{k + 1}" for k in range(cavs)] + ["all_fused"]
    detections: dict[str, list[np.ndarray]] = {s: [] for s in settings}
    losses: dict[str, list[float]] = {s: [] for s in settings}
    for start in range(0, len(samples), batch_size):
        chunk = samples[start : start + batch_size]
        encoded = encode_batch(model, chunk)
        cells = encoded.cav_features.shape[-2:]
        batch = len(chunk)
        targets = encode_targets([s.gt_boxes for s in chunk], model.perception, model.features)
        for setting in settings:
            send = torch.zeros(batch, cavs, dtype=torch.bool)
            if setting == "all_fused":
                send[:] = True
            elif setting.startswith("rsu+cav"):
                send[:, int(setting.removeprefix("rsu+cav")) - 1] = True
            sent = send[:, :, None, None].expand(batch, cavs, *cells)
            fused = model.fuse(encoded.rsu_features, encoded.cav_features, sent, encoded.cav_mask)
            head = model.heads(fused)
            detections[setting].extend(detect(head, model.perception))
            losses[setting].extend(detection_loss(head, targets, model.perception).total.tolist())
    gt = [s.gt_boxes for s in samples]
    results = []
    for setting in settings:
        ap = ap_at(detections[setting], gt)
        results.append(
            BoundResult(setting, ap["ap50"], ap["ap70"], float(np.mean(losses[setting])))
        )
    return results


def save_detector(model: BevDetector, path: Path, summary: dict) -> None:
    """Weights + the configuration they were trained with, written atomically."""
    torch_save_atomic(
        {
            "state_dict": model.state_dict(),
            "perception": asdict(model.perception),
            "features": asdict(model.features),
            "summary": summary,
        },
        path,
    )


def safe_torch_load(path: Path):
    """``torch.load`` with ``weights_only=True`` (no code in a file can run), allowing the
    numpy scalars and dtypes a training summary holds."""
    core = getattr(np, "_core", None) or np.core
    allowed = [core.multiarray.scalar, np.dtype, *(type(np.dtype(t)) for t in "fdilqb?")]
    with torch.serialization.safe_globals(allowed):
        return torch.load(path, map_location="cpu", weights_only=True)


def load_error_reason(exc: BaseException) -> str:
    """A short reason for a file that would not load (torch's own messages run to pages)."""
    import pickle
    import zipfile

    if isinstance(exc, pickle.UnpicklingError):
        return "it holds objects a weights-only load refuses, or is not a torch file"
    if isinstance(exc, EOFError | zipfile.BadZipFile) or "central directory" in str(exc):
        return "not a torch/zip file, or truncated"
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[0][:200]}" if lines else type(exc).__name__


def _weights_error(path: Path, what: str, option: str = "--weights") -> ValueError:
    return ValueError(f"detector weights {path} ({option}): {what}")


def load_detector(
    path: str | Path | None = None,
    perception: PerceptionConfig | None = None,
    features: FeatureConfig | None = None,
) -> BevDetector:
    """The detector in eval mode; default: the weights shipped in the package.

    When ``perception``/``features`` are given they must match what the weights were trained
    with in every field that changes the network's shape or input (voxels, z range, channels,
    positions per cell, fusion, head width) and in the cell size [m] (grid width over cells).
    The grid's extent may differ: the network is fully convolutional and its box targets are
    relative to their cell, so weights trained on one extent run on a wider or narrower grid
    of the same resolution (objects far from every sensor get fewer points, as they should).
    """
    path = Path(path) if path is not None else DEFAULT_WEIGHTS
    if not path.is_file():
        raise _weights_error(
            path, "not found; train them with `racooper-sumo perception train --data DIR`"
        )
    try:
        checkpoint = safe_torch_load(path)
        trained_perception = PerceptionConfig(**checkpoint["perception"])
        trained_features = FeatureConfig(**checkpoint["features"])
        model = BevDetector(perception or trained_perception, features or trained_features)
    except Exception as exc:  # unpickling, zip, EOF, key, type and shape errors alike
        raise _weights_error(
            path,
            f"not a racooper-sumo detector checkpoint ({load_error_reason(exc)}); pass a file "
            "written by "
            "`racooper-sumo perception train`",
        ) from None
    shape_fields = ("z_min_m", "z_max_m", "voxel_xy_m", "voxel_z_m", "fusion", "head_channels")
    if perception is not None:
        for name in shape_fields:
            if getattr(perception, name) != getattr(trained_perception, name):
                raise _weights_error(
                    path,
                    f"trained with perception.{name}={getattr(trained_perception, name)!r}, "
                    f"configured {getattr(perception, name)!r}; retrain or use the trained value",
                )
    if features is not None:
        for name in ("channels", "positions_per_cell"):
            if getattr(features, name) != getattr(trained_features, name):
                raise _weights_error(
                    path,
                    f"trained with features.{name}={getattr(trained_features, name)}, "
                    f"configured {getattr(features, name)}; retrain or use the trained value",
                )
    if perception is not None and features is not None:
        trained_cell_m = 2 * trained_perception.grid_half_extent_m / trained_features.grid_cells_x
        cell_m = 2 * perception.grid_half_extent_m / features.grid_cells_x
        if abs(cell_m - trained_cell_m) > 1e-9:
            raise _weights_error(
                path,
                f"trained on {trained_cell_m:g} m cells (perception.grid_half_extent_m="
                f"{trained_perception.grid_half_extent_m:g}, features.grid_cells_x="
                f"{trained_features.grid_cells_x}), configured {cell_m:g} m cells; keep "
                f"2 x grid_half_extent_m / grid_cells_x = {trained_cell_m:g} m or retrain",
            )
    try:
        model.load_state_dict(checkpoint["state_dict"])
    except (KeyError, RuntimeError) as exc:
        first = str(exc).strip().splitlines()[-1].strip()
        raise _weights_error(path, f"does not fit this detector ({first}); retrain") from None
    model.eval()
    for parameter in model.parameters():
        parameter.requires_grad_(False)
    return model


def warm_start(model: BevDetector, path: str | Path) -> list[str]:
    """Copy into ``model`` every tensor of the detector checkpoint at ``path`` whose name and
    shape match (a head start when the architecture changed in part). Returns the names."""
    try:
        source = safe_torch_load(Path(path))["state_dict"]
    except Exception as exc:  # unpickling, zip, EOF, key and type errors alike
        reason = f"not a racooper-sumo detector checkpoint ({load_error_reason(exc)})"
        raise _weights_error(Path(path), reason, "--init") from None
    target = model.state_dict()
    copied = [k for k, v in source.items() if k in target and target[k].shape == v.shape]
    model.load_state_dict({**target, **{k: source[k] for k in copied}})
    return copied


def train_detector(
    model: BevDetector,
    train: Sequence[FrameSample],
    val: Sequence[FrameSample],
    epochs: int,
    checkpoint_path: Path,
    batch_size: int = 8,
    lr: float = 2e-3,
    seed: int = 0,
    resume: bool = False,
    log: Callable[[str], None] = print,
) -> dict:
    """Adam with a cosine schedule; a checkpoint after every epoch; ``resume`` continues one."""
    rng = np.random.default_rng(seed)
    # Denormal floats slow CPU convolutions badly once weights settle; flush them to zero.
    torch.set_flush_denormal(True)
    optimizer = torch.optim.Adam(model.parameters(), lr=lr, weight_decay=1e-5)
    steps_per_epoch = math.ceil(len(train) / batch_size)
    scheduler = torch.optim.lr_scheduler.OneCycleLR(
        optimizer, max_lr=lr, total_steps=epochs * steps_per_epoch, pct_start=0.1
    )
    start_epoch = 0
    history: list[dict] = []
    state_path = checkpoint_path.with_suffix(".train_state.pt")
    if resume and not state_path.is_file():
        raise ValueError(
            f"--resume: no training state {state_path} to continue; run without --resume to "
            "start fresh, or pass the --out of the run to continue"
        )
    if resume:
        state = safe_torch_load(state_path)
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        scheduler.load_state_dict(state["scheduler"])
        rng.bit_generator.state = state["rng_state"]
        start_epoch = state["epoch"]
        history = state["history"]
        log(f"resumed at epoch {start_epoch}")
    for epoch in range(start_epoch, epochs):
        model.train()
        order = rng.permutation(len(train))
        sums = np.zeros(4)
        started = time.perf_counter()
        for step in range(steps_per_epoch):
            batch = [train[i] for i in order[step * batch_size : (step + 1) * batch_size]]
            loss = training_loss(model, batch, rng)
            optimizer.zero_grad()
            loss.total.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 10.0)
            optimizer.step()
            scheduler.step()
            sums += [part.item() for part in loss]
        means = sums / steps_per_epoch
        val_results = evaluate_bounds(model, val) if val else []
        record = {
            "epoch": epoch + 1,
            "seconds": time.perf_counter() - started,
            "loss": means[0],
            "cls": means[1],
            "loc": means[2],
            "dir": means[3],
            **{f"val_{r.setting}_ap50": r.ap50 for r in val_results},
        }
        history.append(record)
        log(json.dumps({k: round(v, 4) if isinstance(v, float) else v for k, v in record.items()}))
        torch_save_atomic(
            {
                "model": model.state_dict(),
                "optimizer": optimizer.state_dict(),
                "scheduler": scheduler.state_dict(),
                "rng_state": rng.bit_generator.state,
                "epoch": epoch + 1,
                "history": history,
            },
            state_path,
        )
        save_detector(model, checkpoint_path, {"history": history})
    return {"history": history}


class Split(NamedTuple):
    """Frame indices of a dataset, split by scene so no scene is in two parts."""

    train: list[int]
    val: list[int]
    test: list[int]


def split_by_scene(dataset, val_frames: int = 15, test_frames: int = 300) -> Split:
    """Last scenes to test (until ``test_frames``); the scenes before them give validation
    ``val_frames`` frames, taking whole scenes from the last backwards and the first frames of
    the earliest one it reaches (the rest of that scene unused); the others train. Table II:
    2578 / 15 / 300 frames, 15 frames of one scene; ``val_frames = 300`` on 100-frame scenes
    validates on three scenes. At least one scene always trains."""
    scene_ranges = []
    start = 0
    for scene in dataset.scenes:
        scene_ranges.append(list(range(start, start + scene.num_frames)))
        start += scene.num_frames
    if len(scene_ranges) < 3:
        count = len(scene_ranges)
        raise ValueError(
            f"dataset {dataset.root}: {count} scene{'' if count == 1 else 's'} of {start} "
            "frames; a train/val/test split by scene needs at least 3: record at least 3 "
            "scenes (`racooper-sumo record --frames N --scene-frames S` with N >= 3 S)"
        )
    test: list[int] = []
    while scene_ranges and len(test) < test_frames and len(scene_ranges) > 2:
        test = scene_ranges.pop() + test
    val: list[int] = []
    while len(val) < val_frames and len(scene_ranges) > 1:
        val = scene_ranges.pop()[: val_frames - len(val)] + val
    train = [i for frames in scene_ranges for i in frames]
    return Split(train, val, test)


def load_samples(
    dataset, indices: Sequence[int], perception: PerceptionConfig
) -> list[FrameSample]:
    """Frame samples of ``indices`` (packed, about 100 kB a frame): a recording's stored voxels,
    or the clouds voxelised once (`LoadedFrame.voxels`)."""
    samples = []
    for index in indices:
        frame = dataset[index]
        samples.append(voxels_sample(frame.voxels(perception), frame.present, frame.gt_boxes))
    return samples
