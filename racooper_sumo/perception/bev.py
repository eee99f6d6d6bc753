"""BEV grid of the RSU frame: voxelisation of points and the cell geometry of the fusion map.

Axis convention everywhere in perception: a BEV tensor is [..., X, Y] with index i along +x and
j along +y of the RSU frame; cell (i, j) spans x in [-E + i s, -E + (i + 1) s) (E the grid's
half extent, s the cell size), likewise for y.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from racooper_sumo.config import PerceptionConfig


class VoxelGrid(NamedTuple):
    """The `PerceptionConfig` fields that decide `voxelize`'s output, and its shape [Z, X, Y].

    Two configurations with equal grids voxelise any points to the same bits, so a recording's
    stored occupancy (voxel_cache.py) is valid exactly for the configurations of its grid.
    """

    grid_half_extent_m: float
    voxel_xy_m: float
    voxel_z_m: float
    z_min_m: float
    z_max_m: float
    voxels_xy: int
    voxels_z: int

    @classmethod
    def of(cls, perception: PerceptionConfig) -> VoxelGrid:
        return cls(
            grid_half_extent_m=float(perception.grid_half_extent_m),
            voxel_xy_m=float(perception.voxel_xy_m),
            voxel_z_m=float(perception.voxel_z_m),
            z_min_m=float(perception.z_min_m),
            z_max_m=float(perception.z_max_m),
            voxels_xy=int(perception.voxels_xy),
            voxels_z=int(perception.voxels_z),
        )

    @property
    def shape(self) -> tuple[int, int, int]:
        """[Z, X, Y] of one agent's occupancy."""
        return (self.voxels_z, self.voxels_xy, self.voxels_xy)

    def first_difference(self, other: VoxelGrid) -> str | None:
        """Name of the first field where ``other`` differs, or None where the grids are equal."""
        for name in self._fields:
            if getattr(self, name) != getattr(other, name):
                return name
        return None


def voxelize(points_rsu: np.ndarray, perception: PerceptionConfig) -> np.ndarray:
    """Binary occupancy of the points (RSU frame, [P, >=3]) as uint8 [Z, X, Y].

    V2X-Sim-style occupancy input: one channel per height bin of ``voxel_z_m`` between
    ``z_min_m`` and ``z_max_m``; points outside the grid are dropped.
    """
    size = perception.voxels_xy
    depth = perception.voxels_z
    grid = np.zeros((depth, size, size), dtype=np.uint8)
    if len(points_rsu) == 0:
        return grid
    half = perception.grid_half_extent_m
    ix = np.floor((points_rsu[:, 0] + half) / perception.voxel_xy_m).astype(np.int64)
    iy = np.floor((points_rsu[:, 1] + half) / perception.voxel_xy_m).astype(np.int64)
    iz = np.floor((points_rsu[:, 2] - perception.z_min_m) / perception.voxel_z_m).astype(np.int64)
    keep = (ix >= 0) & (ix < size) & (iy >= 0) & (iy < size) & (iz >= 0) & (iz < depth)
    grid[iz[keep], ix[keep], iy[keep]] = 1
    return grid


def cell_centres_m(perception: PerceptionConfig, cells: int) -> np.ndarray:
    """Centres [m] of ``cells`` equal cells across the grid width, along x or y. Shape [cells]."""
    half = perception.grid_half_extent_m
    size_m = 2 * half / cells
    return -half + (np.arange(cells) + 0.5) * size_m


def cell_index(xy_m: np.ndarray, perception: PerceptionConfig, cells: int) -> np.ndarray:
    """Cell (i, j) holding each point [N, 2] (RSU frame); -1 where outside. Shape [N, 2] int."""
    half = perception.grid_half_extent_m
    size_m = 2 * half / cells
    index = np.floor((np.asarray(xy_m, dtype=np.float64) + half) / size_m).astype(np.int64)
    outside = (index < 0) | (index >= cells)
    index[outside.any(axis=1)] = -1
    return index
