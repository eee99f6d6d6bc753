"""A recording's stored occupancy (format 2): where each scene's packed voxels lie, how they are
packed, the grid they were made on, and one frame of them as read (`perception.v2xsim_layout`
describes the whole layout)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

import racooper_sumo
from racooper_sumo.perception.bev import VoxelGrid
from racooper_sumo.perception.v2xsim_layout import DatasetError

VOXELS_DIR = "voxels"

FORMAT_VERSION = 2
"""``format.version`` of a recording's provenance: 1 (no ``format`` entry) clouds only, 2 packed
voxels of every scene and, with ``format.points``, the clouds too."""

VOXELS_LAYOUT = (
    "uint8 [frames, agents, ceil(Z*X*Y/8)]: np.packbits of each agent's occupancy [Z, X, Y] "
    "(perception.bev.voxelize of its points in the RSU frame; absent agents all 0)"
)


class RecordedVoxels(NamedTuple):
    """One frame's occupancy as a recording stores it, and what it was made with."""

    grid: VoxelGrid
    packed: NDArray[np.uint8]
    """[A, ceil(Z*X*Y/8)]: np.packbits of each agent's occupancy [Z, X, Y] (`VOXELS_LAYOUT`)."""
    path: Path
    """The scene's voxel file, named in errors."""
    has_points: bool
    """The recording also holds the clouds (``record --points``)."""


def recording_format(
    provenance: Mapping[str, Any] | None, path: Path
) -> tuple[int, bool, VoxelGrid | None]:
    """(format version, has clouds, voxel grid or None) of a recording's provenance at
    ``path``; a folder without provenance (V2X-Sim) or without ``format`` is version 1."""
    entry = (provenance or {}).get("format")
    if entry is None:
        return 1, True, None
    version = entry.get("version") if isinstance(entry, dict) else None
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise DatasetError(f"recording provenance {path}: format.version must be a whole number")
    if version > FORMAT_VERSION:
        raise DatasetError(
            f"recording provenance {path}: format version {version}; this racooper-sumo "
            f"({racooper_sumo.__version__}) reads versions up to {FORMAT_VERSION}: update it"
        )
    if version == 1:
        return 1, True, None
    try:
        grid = VoxelGrid(**entry["voxels"]["grid"])
        has_points = entry["points"]
    except (KeyError, TypeError) as exc:
        raise DatasetError(
            f"recording provenance {path}: format.points and format.voxels.grid "
            f"({', '.join(VoxelGrid._fields)}) are needed ({exc})"
        ) from None
    return version, bool(has_points), grid
