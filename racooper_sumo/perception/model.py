"""BEV detector: encoder Gamma_theta (Eq. 1), fusion Gamma_phi (Eq. 9), heads Gamma_c / Gamma_r.

Encoder: V2X-Sim-style occupancy input (one channel per height bin, 0.5 m voxels over the
RSU grid: 256 x 256 over the default 128 m x 128 m) reduced to a 1 m map of
``FeatureConfig.channels`` (C = 128) channels, 128 x 128. Its output passes a ReLU, so features
are >= 0. The occupancy encoder is chosen over PointPillars because it needs no point-wise
network and trains in minutes on a CPU; V2X-Sim's own benchmark detector uses the same input.

Cells: selection works on the 2 m cells of the confidence grid (the heads' resolution, V2X-Sim's
coperception cell size; 64 x 64 by default). A cell carries the s x s positions of the fine map
under it (``FeatureConfig.positions_per_cell`` = s^2 = 4 at 1 m): the encoder's output is
rearranged space-to-depth (`torch.nn.functional.pixel_unshuffle`) so that F_m is [C s^2, H, W]
and one cell of F_m is exactly what the CAV sends for it, ``values_per_cell`` = C s^2 = 512 values.
Fusion reads all of them: the element-wise max runs per fine position and channel.

Heads on a (fused) map: a per-cell 1x1 reduction of the C s^2 values to
``PerceptionConfig.head_channels`` (64), a shared 3x3 trunk, then per cell and anchor (yaw 0
and pi/2, car-sized) a classification logit, a 5-value regression (dx, dy, log l, log w, yaw
residual) and a 2-way direction bin. The confidence map (Eq. 2) is the sigmoid of the
classification, max over anchors (as in Where2comm).

Fusion: element-wise max over the RSU's features and the cells received from CAVs (F-Cooper,
the default) or a learned per-cell attention over agents (``perception.fusion = "attention"``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import torch
from torch import Tensor, nn

from racooper_sumo.config import FeatureConfig, PerceptionConfig
from racooper_sumo.perception.selection import max_fusion

ANCHOR_YAWS_RAD = (0.0, math.pi / 2)
"""Anchor headings [rad] per cell."""
ANCHOR_LENGTH_M = 4.5
ANCHOR_WIDTH_M = 1.8
REG_DIM = 5
"""Regression values per anchor: dx, dy (in cells), log(l / l_a), log(w / w_a), yaw - yaw_a."""


class HeadOutput(NamedTuple):
    cls_logits: Tensor
    """Shape [B, A, X, Y]."""
    reg: Tensor
    """Shape [B, A, REG_DIM, X, Y]."""
    dir_logits: Tensor
    """Shape [B, A, 2, X, Y]."""


def _conv(c_in: int, c_out: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, 3, stride=stride, padding=1, bias=False),
        nn.BatchNorm2d(c_out),
        nn.ReLU(inplace=True),
    )


class AttentionFusion(nn.Module):
    """Per-cell softmax attention over the agents that have a cell (RSU always has it)."""

    def __init__(self, channels: int) -> None:
        super().__init__()
        self.score = nn.Conv2d(2 * channels, 1, 1)

    def forward(
        self, rsu_features: Tensor, cav_features: Tensor, sent: Tensor, cav_mask: Tensor | None
    ) -> Tensor:
        agents = torch.cat([rsu_features[:, None], cav_features], dim=1)  # [E, 1+M, C, X, Y]
        num_envs, num_agents = agents.shape[:2]
        present = torch.ones(agents.shape[0], num_agents, *agents.shape[-2:], dtype=torch.bool)
        present = present.to(agents.device)
        cav_present = sent.bool()
        if cav_mask is not None:
            cav_present = cav_present & cav_mask[:, :, None, None]
        present[:, 1:] = cav_present
        ego = rsu_features[:, None].expand_as(agents)
        pair = torch.cat([agents, ego], dim=2).flatten(0, 1)
        logits = self.score(pair).view(num_envs, num_agents, *agents.shape[-2:])
        logits = logits.masked_fill(~present, float("-inf"))
        weights = torch.softmax(logits, dim=1)[:, :, None]
        return (weights * agents.masked_fill(~present[:, :, None], 0.0)).sum(dim=1)


def _conv1x1(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, 1, bias=False), nn.BatchNorm2d(c_out), nn.ReLU(inplace=True)
    )


def cell_side(features: FeatureConfig) -> int:
    """s: fine-map positions along each side of a cell (``positions_per_cell = s^2``)."""
    side = math.isqrt(features.positions_per_cell)
    if side * side != features.positions_per_cell or side & (side - 1):
        raise ValueError(
            f"features.positions_per_cell={features.positions_per_cell} must be a square of a "
            "power of two (1, 4 or 16: the fine map at 2, 1 or 0.5 m under a 2 m cell)"
        )
    return side


class BevDetector(nn.Module):
    """Gamma_theta, Gamma_phi, Gamma_c and Gamma_r on the RSU's BEV grid."""

    def __init__(self, perception: PerceptionConfig, features: FeatureConfig) -> None:
        super().__init__()
        self.perception = perception
        self.features = features
        channels = features.channels
        side = cell_side(features)
        fine_cells = features.grid_cells_x * side
        reduction = perception.voxels_xy // fine_cells
        if (
            features.grid_cells_x != features.grid_cells_y
            or reduction * fine_cells != perception.voxels_xy
            or reduction not in (1, 2, 4)
        ):
            raise ValueError(
                f"the encoder reduces the {perception.voxels_xy}-voxel grid by 1, 2 or 4 to a "
                f"square fine map of grid_cells x s positions; got features.grid_cells_x="
                f"{features.grid_cells_x}, grid_cells_y={features.grid_cells_y}, "
                f"positions_per_cell={features.positions_per_cell} (s = {side})"
            )
        self.cell_side = side
        stride_1 = 2 if reduction >= 2 else 1
        stride_2 = 2 if reduction == 4 else 1
        # The last layer widens per position (1x1): a 3x3 there would cost 9x at the fine map.
        self.encoder = nn.Sequential(
            _conv(perception.voxels_z, 32, stride=stride_1),
            _conv(32, 32),
            _conv(32, 64, stride=stride_2),
            _conv1x1(64, channels),
        )
        head = perception.head_channels
        self.reduce = _conv1x1(features.values_per_cell, head)
        self.trunk = nn.Sequential(_conv(head, head), _conv(head, head))
        anchors = len(ANCHOR_YAWS_RAD)
        self.cls_head = nn.Conv2d(head, anchors, 1)
        self.reg_head = nn.Conv2d(head, anchors * REG_DIM, 1)
        self.dir_head = nn.Conv2d(head, anchors * 2, 1)
        # Focal-loss prior: start with p(object) = 0.01 so the background does not swamp training.
        nn.init.constant_(self.cls_head.bias, -math.log(99.0))
        self.attention = (
            AttentionFusion(features.values_per_cell) if perception.fusion == "attention" else None
        )

    def encode(self, voxels: Tensor) -> Tensor:
        """F_m = Gamma_theta(chi_m) (Eq. 1), one cell's values along the channel axis.

        voxels [B, Z, 128, 128] -> fine map [B, C, 32 s, 32 s] -> [B, C s^2, 32, 32].
        """
        fine = self.encoder(voxels.float())
        return torch.nn.functional.pixel_unshuffle(fine, self.cell_side)

    def fuse(
        self, rsu_features: Tensor, cav_features: Tensor, sent: Tensor, cav_mask: Tensor | None
    ) -> Tensor:
        """F_fused (Eq. 9) from F_0 [E, C, X, Y], F_m [E, M, C, X, Y] and the cells received."""
        if self.attention is not None:
            return self.attention(rsu_features, cav_features, sent, cav_mask)
        return max_fusion(rsu_features, cav_features, sent, cav_mask)

    def heads(self, features: Tensor) -> HeadOutput:
        """Gamma_c and Gamma_r on a BEV map [B, C s^2, X, Y]."""
        return self.heads_on_reduced(self.reduce(features))

    def reduce_cells(self, cells: Tensor) -> Tensor:
        """The per-cell 1x1 reduction on cells one by one: [N, C s^2] -> [N, head_channels].

        Equal to ``reduce`` on a map, cell by cell (it is a 1x1 convolution), so a caller that
        fuses incrementally recomputes only the cells that changed (in eval mode)."""
        return self.reduce(cells[:, :, None, None])[:, :, 0, 0]

    def heads_on_reduced(self, reduced: Tensor) -> HeadOutput:
        """The heads after the reduction: [B, head_channels, X, Y]."""
        trunk = self.trunk(reduced)
        batch, _, size_x, size_y = trunk.shape
        anchors = len(ANCHOR_YAWS_RAD)
        return HeadOutput(
            cls_logits=self.cls_head(trunk),
            reg=self.reg_head(trunk).view(batch, anchors, REG_DIM, size_x, size_y),
            dir_logits=self.dir_head(trunk).view(batch, anchors, 2, size_x, size_y),
        )

    @staticmethod
    def confidence_from(head: HeadOutput) -> Tensor:
        """C = sigmoid of the classification, max over anchors (Eq. 2-3). Shape [B, X, Y]."""
        return torch.sigmoid(head.cls_logits).amax(dim=1)

    def confidence(self, features: Tensor) -> Tensor:
        return self.confidence_from(self.heads(features))


class HeadsStart(NamedTuple):
    """`IncrementalHeads`' cache of one map at a period's start (`IncrementalHeads.start_of`),
    kept where a period can read it: per trunk layer, flat indices into the zero-bordered map
    [N_l] (int32) and that layer's input there [N_l, C]; and the whole map's head rows
    [X, Y, O] (the detections read every cell)."""

    cells: tuple[Tensor, ...]
    inputs: tuple[Tensor, ...]
    outputs: Tensor


def _dilate(reach: Tensor) -> Tensor:
    """The cells within one cell (3x3, 8-neighbourhood) of any True cell of ``reach`` [B, X, Y]
    (bool): where a 3x3 convolution's output changes when its input changes at ``reach``."""
    maps, size_x, size_y = reach.shape
    padded = torch.zeros(maps, size_x + 2, size_y + 2, dtype=torch.bool)
    padded[:, 1:-1, 1:-1] = reach
    rows = padded[:, :-2] | padded[:, 1:-1] | padded[:, 2:]
    return rows[:, :, :-2] | rows[:, :, 1:-1] | rows[:, :, 2:]


def _within(
    local: Tensor, row: Tensor, col: Tensor, radius: int, size: tuple[int, int]
) -> tuple[Tensor, Tensor, Tensor]:
    """(map, x, y) of every cell of an [B, X, Y] grid within ``radius`` cells (Chebyshev) of
    the cells (``local``, ``row``, ``col``), each once, in row-major order: ``radius``
    `_dilate`s of those cells, then ``nonzero``, found from the cells' neighbours alone (a
    step's few dozen cells, not a pass over every changed map)."""
    size_x, size_y = size
    step = torch.arange(-radius, radius + 1)
    x = (row[:, None, None] + step[None, :, None]).expand(-1, len(step), len(step))
    y = (col[:, None, None] + step[None, None, :]).expand(-1, len(step), len(step))
    inside = (x >= 0) & (x < size_x) & (y >= 0) & (y < size_y)
    maps = local[:, None, None].expand_as(x)
    flat = torch.unique((maps[inside] * size_x + x[inside]) * size_y + y[inside])
    return (
        torch.div(flat, size_x * size_y, rounding_mode="floor"),
        torch.div(flat, size_y, rounding_mode="floor") % size_x,
        flat % size_y,
    )


class IncrementalHeads:
    """The heads of a frozen (eval-mode) detector kept up to date cell by cell, for E maps.

    A period's fused map changes only at the cells received in a step, and the trunk's 3x3
    layers carry a change one cell further per layer, so after a step only the received cells
    dilated by one cell per layer are recomputed: each trunk layer (convolution with its batch
    norm folded in, then ReLU) as a gather of the 3x3 neighbourhoods and one matrix product,
    the 1x1 heads on the last layer's recomputed cells. A map whose cells did not change keeps
    its outputs. The caches are channel-last with a zero border (the convolutions' padding):
    ``inputs[l]`` [E, X + 2, Y + 2, C] is layer l's input; ``outputs`` [E, X, Y, O] holds the
    classification, regression and direction channels of `BevDetector`'s heads, in order.

    Equal to ``detector.heads_on_reduced`` up to float rounding (a test holds them within
    1e-4); a whole map costs the same as the dense heads, one received cell about 1/20 of it.
    """

    def __init__(self, detector: BevDetector, num_maps: int, size_x: int, size_y: int) -> None:
        if detector.training:
            raise ValueError("IncrementalHeads needs the detector in eval mode (frozen heads)")
        self.layers: list[tuple[Tensor, Tensor]] = []
        """Per trunk layer: weight [3, 3, C_in, C_out] and bias [C_out], batch norm folded."""
        for block in detector.trunk:
            conv, norm = block[0], block[1]
            scale = norm.weight / torch.sqrt(norm.running_var + norm.eps)
            weight = (conv.weight * scale[:, None, None, None]).detach()
            bias = (norm.bias - norm.running_mean * scale).detach()
            self.layers.append((weight.permute(2, 3, 1, 0).contiguous(), bias))
        heads = (detector.cls_head, detector.reg_head, detector.dir_head)
        self.head_weight = torch.cat([h.weight[:, :, 0, 0] for h in heads]).t().detach()
        self.head_bias = torch.cat([h.bias for h in heads]).detach()
        self.anchors = detector.cls_head.out_channels
        self.size = (size_x, size_y)
        self.inputs = [
            torch.zeros(num_maps, size_x + 2, size_y + 2, w.shape[2]) for w, _ in self.layers
        ]
        self.outputs = torch.zeros(num_maps, size_x, size_y, len(self.head_bias))
        offsets = [dx * (size_y + 2) + dy for dx in range(3) for dy in range(3)]
        self._offsets = torch.tensor(offsets, dtype=torch.long)
        self.last_rows: tuple[Tensor, Tensor, Tensor, Tensor] | None = None
        """(map, x, y, rows before) of the head rows the last `update` rewrote."""

    def _trunk(self, reduced: Tensor) -> tuple[list[Tensor], Tensor]:
        """Each trunk layer's input channel-last [B, X, Y, C] and the head rows [B, X, Y, O]
        of whole reduced maps [B, C, X, Y] (what `reset` loads)."""
        x, inputs = reduced, []
        for weight, bias in self.layers:
            inputs.append(x.permute(0, 2, 3, 1))
            kernel = weight.permute(3, 2, 0, 1)
            x = torch.relu(torch.nn.functional.conv2d(x, kernel, bias, padding=1))
        return inputs, x.permute(0, 2, 3, 1) @ self.head_weight + self.head_bias

    @torch.no_grad()
    def reset(self, maps: Tensor, reduced: Tensor) -> HeadOutput:
        """Load whole reduced maps [B, C, X, Y] into rows ``maps`` [B]; their heads' output."""
        inputs, rows = self._trunk(reduced)
        for cache, layer_input in zip(self.inputs, inputs, strict=True):
            cache[maps, 1:-1, 1:-1] = layer_input
        self.outputs[maps] = rows
        return self.head_output(maps)

    @torch.no_grad()
    def start_of(self, reduced: Tensor, changeable: Tensor) -> HeadsStart:
        """What `reset` would load for one reduced map [1, C, X, Y], kept only where a period
        can read it: where the map can change at ``changeable`` [X, Y] (bool; the cells a CAV
        can send), `update` and `variants` read layer l's input within l + 2 cells of them.
        `load` of it gives the same cache there, number for number (batch-independent
        convolutions, as `reset`'s)."""
        inputs, rows = self._trunk(reduced)
        reach, cells, kept = _dilate(changeable[None]), [], []
        size_y = self.size[1]
        for layer_input in inputs:
            reach = _dilate(reach)
            x, y = reach[0].nonzero(as_tuple=True)
            cells.append(((x + 1) * (size_y + 2) + y + 1).to(torch.int32))
            kept.append(layer_input[0, x, y].clone())
        return HeadsStart(tuple(cells), tuple(kept), rows[0].clone())

    @torch.no_grad()
    def load(self, maps: Tensor, starts: list[HeadsStart]) -> HeadOutput:
        """Load one `start_of` per row of ``maps`` [B]; their heads' output. Outside the cells
        kept, the layers' caches keep what they held: nothing reads them there."""
        for map_row, start in zip(maps.tolist(), starts, strict=True):
            for cache, cells, values in zip(self.inputs, start.cells, start.inputs, strict=True):
                cache[map_row].view(-1, cache.shape[-1])[cells.long()] = values
        self.outputs[maps] = torch.stack([start.outputs for start in starts])
        return self.head_output(maps)

    @torch.no_grad()
    def update(self, cells: Tensor, values: Tensor) -> Tensor:
        """Set the reduced map's ``cells`` [N] (flat indices ``b X Y + x Y + y``, as
        `scatter_max_cells` returns them) to ``values`` [N, C] and recompute what they reach.
        Returns the maps that changed, sorted and unique; ``last_rows`` holds (map, x, y) of
        every head row rewritten and those rows as they were before."""
        size_x, size_y = self.size
        maps = torch.div(cells, size_x * size_y, rounding_mode="floor")
        if len(cells) == 0:
            return maps
        row = torch.div(cells % (size_x * size_y), size_y, rounding_mode="floor")
        col = cells % size_y
        self.inputs[0][maps, row + 1, col + 1] = values
        changed = torch.unique(maps)
        received = torch.searchsorted(changed, maps)
        for index, (weight, bias) in enumerate(self.layers):
            local, i, j = _within(received, row, col, index + 1, self.size)
            env = changed[local]
            source = self.inputs[index]
            corner = (env * (size_x + 2) + i) * (size_y + 2) + j
            flat = source.view(-1, source.shape[-1])
            patches = flat.index_select(0, (corner[:, None] + self._offsets).flatten())
            out = torch.relu(patches.view(len(env), -1) @ weight.flatten(0, 2) + bias)
            if index + 1 < len(self.layers):
                self.inputs[index + 1][env, i + 1, j + 1] = out
        self.last_rows = (env, i, j, self.outputs[env, i, j])
        self.outputs[env, i, j] = out @ self.head_weight + self.head_bias
        return changed

    @torch.no_grad()
    def variants(
        self, row: int, count: int, cells: Tensor, values: Tensor
    ) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """The heads of ``count`` variants of map ``row``, the cache left untouched.

        Variant b is map ``row`` with its reduced cells ``cells`` (flat indices ``b X Y + x Y +
        y``, b < count) set to ``values`` [N, C]. Each trunk layer is recomputed only where
        `update` would recompute it, reading the cached row wherever a variant did not change
        it. Returns (variant, x, y) of every head row that may differ from the row's and those
        rows [N', O]; every other head row of a variant equals ``outputs[row]``.
        """
        size_x, size_y = self.size
        padded = (size_x + 2) * (size_y + 2)
        variant = torch.div(cells, size_x * size_y, rounding_mode="floor")
        x = torch.div(cells % (size_x * size_y), size_y, rounding_mode="floor")
        y = cells % size_y
        reach = torch.zeros(count, size_x, size_y, dtype=torch.bool)
        reach[variant, x, y] = True
        written = (variant * (size_x + 2) + x + 1) * (size_y + 2) + y + 1
        override = values
        out = values
        for index, (weight, bias) in enumerate(self.layers):
            slot = torch.full((count * padded,), -1, dtype=torch.long)
            slot[written] = torch.arange(len(written))
            reach = _dilate(reach)
            variant, x, y = reach.nonzero(as_tuple=True)
            corner = (variant * (size_x + 2) + x) * (size_y + 2) + y
            where = corner[:, None] + self._offsets  # [N, 9] in the variants' padded maps
            source = self.inputs[index][row].view(-1, self.inputs[index].shape[-1])
            patches = source.index_select(0, (where % padded).flatten()).view(*where.shape, -1)
            taken = slot[where]
            hit = taken >= 0
            patches[hit] = override[taken[hit]]
            out = torch.relu(patches.view(len(variant), -1) @ weight.flatten(0, 2) + bias)
            written = (variant * (size_x + 2) + x + 1) * (size_y + 2) + y + 1
            override = out
        return variant, x, y, out @ self.head_weight + self.head_bias

    def rows_as_heads(self, rows: Tensor) -> HeadOutput:
        """Head rows [N, O] as the heads' output of N one-cell maps."""
        return self._split(rows[:, :, None, None])

    def head_output(self, maps: Tensor | None = None) -> HeadOutput:
        """The heads' output of rows ``maps`` (all when None), as `BevDetector.heads` gives it."""
        out = self.outputs if maps is None else self.outputs[maps]
        return self._split(out.permute(0, 3, 1, 2))

    def _split(self, out: Tensor) -> HeadOutput:
        batch, _, size_x, size_y = out.shape
        a = self.anchors
        return HeadOutput(
            cls_logits=out[:, :a],
            reg=out[:, a : a * (1 + REG_DIM)].reshape(batch, a, REG_DIM, size_x, size_y),
            dir_logits=out[:, a * (1 + REG_DIM) :].reshape(batch, a, 2, size_x, size_y),
        )
