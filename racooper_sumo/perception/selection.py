"""Which BEV cells each CAV uploads at a decision step, and how the RSU fuses them (Eq. 3-9, 19).

Pure torch, batched over environments E and CAV links M: no Python loop over cells, links or
environments (only ``run_selection_episode`` loops over the T decision steps, which are
sequential by nature).

Layouts, shared with the rest of ``perception``:
    confidence maps   [E, H, W] (RSU) and [E, M, H, W] (CAVs), values in [0, 1];
    BEV features      [E, C, H, W] (RSU) and [E, M, C, H, W] (CAVs), channel-first
                      (channel-last, a cell's values side by side, where cells are read one
                      by one: `scatter_max_cells`);
    masks             bool [E, M, H, W];
    budgets           [E, M] feature cells (float from Eq. 14 or int; floored here, Eq. 6);
    cav_mask          bool [E, M], False for a padded (absent) link.

All maps share the RSU's grid (the CAVs transform their points into the RSU frame before
encoding, Section II-A), so a cell index means the same place for every participant.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import torch
from torch import Tensor

#: Signature of a fusion network Gamma_phi (Eq. 9): (F_0, F_m, cumulative sent, cav_mask) -> F.
FuseFn = Callable[[Tensor, Tensor, Tensor, Tensor | None], Tensor]


def _check_shape(name: str, tensor: Tensor, expected: tuple[int, ...], where: str) -> None:
    if tuple(tensor.shape) != expected:
        raise ValueError(
            f"{where}: {name} must have shape {list(expected)}, got {list(tensor.shape)}"
        )


def _default_cav_mask(cav_mask: Tensor | None, num_envs: int, num_cavs: int, device) -> Tensor:
    if cav_mask is None:
        return torch.ones(num_envs, num_cavs, dtype=torch.bool, device=device)
    if cav_mask.dtype != torch.bool:
        raise ValueError(f"cav_mask must be a bool tensor [E, M], got dtype {cav_mask.dtype}")
    _check_shape("cav_mask", cav_mask, (num_envs, num_cavs), "cav_mask")
    return cav_mask


def request_map(rsu_confidence: Tensor) -> Tensor:
    """RSU request map ``R^t = 1 - C_0^t``. Shape [E, H, W]. Paper Eq. (4)."""
    return 1.0 - rsu_confidence


def gain_map(cav_confidence_masked: Tensor, request: Tensor) -> Tensor:
    """Perception gain ``G_m^t = C_m^t * R^t``. Shape [E, M, H, W]. Paper Eq. (5).

    Args:
        cav_confidence_masked: C_m^t, CAV confidence with already-sent cells zeroed, [E, M, H, W].
        request: R^t, [E, H, W]; broadcast over the M links.
    """
    return cav_confidence_masked * request.unsqueeze(1)


def remaining_value(gain: Tensor) -> Tensor:
    """Feature value ``v_m^t = sum_{h,w} G_m^t(h, w)``. Shape [E, M]. Paper Eq. (19)."""
    return gain.sum(dim=(-2, -1))


def top_budget_masks(gain: Tensor, budget_cells: Tensor, sent: Tensor) -> Tensor:
    """Cells each CAV uploads this step, ``M_m^t = F_top(G_m^t | floor(B_m^t))``. Paper Eq. (6).

    The top ``floor(B)`` cells of ``G_m^t`` among the cells not sent before and with positive
    gain: a cell is never sent twice, and a cell of zero gain is never sent (as Where2comm
    transmits only the cells its sparse confidence map marks; with a dense map every cell's
    gain is positive). The count is clamped at the number of such cells, so a budget beyond
    them is left unused.

    Ties are broken deterministically by the row-major cell index ``h * W + w``: of equal gains
    the lower index is sent first (a stable descending sort).

    Args:
        gain: G_m^t, [E, M, H, W].
        budget_cells: B_m^t [cells], [E, M], float or int, >= 0 (``inf`` means "everything").
        sent: cells sent at earlier steps, bool [E, M, H, W].

    Returns:
        This step's mask, bool [E, M, H, W], disjoint from ``sent``.
    """
    return _top_budget(gain, budget_cells, sent)[0]


def _top_budget(gain: Tensor, budget_cells: Tensor, sent: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """`top_budget_masks` (its checks, its mask [E, M, H, W]), with the cells each map takes
    (int64 [E, M]) and the mask's cells as flat indices ``e M H W + m H W + h W + w``,
    ascending (int64 [N]), which its callers would otherwise count and search the mask for."""
    num_envs, num_cavs, height, width = gain.shape
    _check_shape("sent", sent, tuple(gain.shape), "top_budget_masks")
    budget_cells = torch.as_tensor(budget_cells, device=gain.device)
    _check_shape("budget_cells", budget_cells, (num_envs, num_cavs), "top_budget_masks")
    if budget_cells.is_floating_point():
        if torch.isnan(budget_cells).any() or (budget_cells < 0).any():
            raise ValueError(
                f"top_budget_masks: budget_cells must be >= 0 and not NaN, got {budget_cells}; "
                "pass features_per_step(...) of the links' rates"
            )
        budget_cells = torch.floor(budget_cells)
    elif (budget_cells < 0).any():
        raise ValueError(f"top_budget_masks: budget_cells must be >= 0, got {budget_cells}")

    maps, cells = num_envs * num_cavs, height * width
    flat_gain = gain.reshape(maps, cells)
    budget_cells = budget_cells.to(torch.float64).flatten()
    mask = torch.zeros(maps * cells, dtype=torch.bool, device=gain.device)
    count = torch.zeros(maps, dtype=torch.long, device=gain.device)
    count_map = count.view(num_envs, num_cavs)
    asking = (budget_cells > 0).nonzero().flatten()  # a step's budget is 0 on most maps
    sendable = ~sent.reshape(maps, cells)[asking] & (flat_gain[asking] > 0)
    # Clamp before the integer cast so that an infinite budget is safe.
    count[asking] = torch.minimum(
        budget_cells[asking], sendable.sum(dim=-1).to(torch.float64)
    ).long()
    taking = count[asking].nonzero().flatten()
    if len(taking) == 0:
        empty = torch.zeros(0, dtype=torch.long, device=gain.device)
        return mask.reshape(num_envs, num_cavs, height, width), count_map, empty

    # Only the sendable cells of the maps that take any are ranked (a step's budget is a few
    # cells of a map's few dozen sendable ones, not a pass over all H W cells of every map):
    # by gain, descending, then by map, both sorts stable, so each map's cells come in the
    # order of a stable descending sort of its gains (ties to the lower cell index, the order
    # `nonzero` lists them in); a map takes the first ``count`` of its cells.
    which, cell = sendable[taking].nonzero(as_tuple=True)
    row = asking[taking][which]
    by_gain = torch.sort(flat_gain[row, cell], descending=True, stable=True).indices
    order = by_gain[torch.sort(row[by_gain], stable=True).indices]
    row, cell = row[order], cell[order]
    rank = torch.arange(len(row), device=gain.device) - torch.searchsorted(row, row)
    taken = torch.sort((row * cells + cell)[rank < count[row]]).values
    mask[taken] = True
    return mask.reshape(num_envs, num_cavs, height, width), count_map, taken


def sparse_confidence(confidence: Tensor, threshold: float) -> Tensor:
    """Where2comm's sparse confidence map: values below ``threshold`` set to 0. Any shape.

    A CAV's gains (Eq. 5) and value (Eq. 19) are taken from its sparse map, so the value counts
    only the cells where it sees something, and only those cells are ever sent.
    """
    return torch.where(confidence >= threshold, confidence, torch.zeros_like(confidence))


def masked_confidence(cav_confidence: Tensor, sent: Tensor) -> Tensor:
    """CAV confidence with sent cells zeroed, ``C_m^{t+1} = C_m * (1 - sum_tau M_m^tau)``. Eq. (7).

    Args:
        cav_confidence: C_m of the period (Eq. 2), [E, M, H, W].
        sent: cumulative mask ``sum_tau M_m^tau`` (0/1 since no cell is sent twice), bool.
    """
    return torch.where(sent, torch.zeros_like(cav_confidence), cav_confidence)


def accumulated_features(cav_features: Tensor, sent: Tensor) -> Tensor:
    """Features the RSU holds from each CAV, ``A_m^t = (sum_tau M_m^tau) * F_m``. Eq. (8).

    Args:
        cav_features: F_m, [E, M, C, H, W].
        sent: cumulative mask, bool [E, M, H, W].

    Returns:
        [E, M, C, H, W], zero on cells not received. Zero is a placeholder here, not a neutral
        value for fusion: ``max_fusion`` takes ``sent`` itself.
    """
    received = sent.unsqueeze(2)
    return torch.where(received, cav_features, torch.zeros_like(cav_features))


def max_fusion(
    rsu_features: Tensor,
    cav_features: Tensor,
    sent: Tensor,
    cav_mask: Tensor | None = None,
) -> Tensor:
    """F-Cooper element-wise max over the RSU's and the received CAV features. Eq. (9).

    Only cells actually received take part: unsent cells and padded CAVs are filled with
    ``-inf`` before the max, so features of any sign fuse correctly (zero is not neutral for
    negative features). The RSU's own features are always present, so the result is finite.

    Args:
        rsu_features: F_0, [E, C, H, W].
        cav_features: F_m, [E, M, C, H, W].
        sent: cumulative mask, bool [E, M, H, W].
        cav_mask: bool [E, M], False for padded links (never fused); default all True.

    Returns:
        F_fused, [E, C, H, W].
    """
    num_envs, num_cavs, channels, height, width = cav_features.shape
    _check_shape("rsu_features", rsu_features, (num_envs, channels, height, width), "max_fusion")
    _check_shape("sent", sent, (num_envs, num_cavs, height, width), "max_fusion")
    cav_mask = _default_cav_mask(cav_mask, num_envs, num_cavs, cav_features.device)
    if num_cavs == 0:
        return rsu_features.clone()
    received = (sent & cav_mask[:, :, None, None]).unsqueeze(2)
    candidates = cav_features.masked_fill(~received, float("-inf"))
    return torch.maximum(rsu_features, candidates.amax(dim=1))


def scatter_max_cells(fused_cells: Tensor, cav_features: Tensor, new_cells: Tensor) -> Tensor:
    """Max fusion (Eq. 9) of this step's cells only, into ``fused_cells`` in place.

    Max fusion is monotone: the fused map after a step is the element-wise max of the map
    before it and the cells received in the step, so only those cells are read, not the
    [E, M, C, H, W] stack. Equal to `max_fusion` over everything received so far when
    ``fused_cells`` starts as the RSU's features (a test holds the two equal).

    Args:
        fused_cells: fused features channel-last, [E, H, W, C], updated in place.
        cav_features: F_m channel-last, [E, M, H, W, C] (a cell's values side by side).
        new_cells: cells received at this step, bool [E, M, H, W], or the same as flat
            indices ``e M H W + m H W + h W + w``, ascending (`StepOutput.mask_cells`).

    Returns:
        Flat indices ``e H W + h W + w`` of the cells that received something, unique, int64.
    """
    num_envs, height, width, channels = fused_cells.shape
    if new_cells.dtype == torch.bool:
        new_cells = new_cells.flatten().nonzero().flatten()
    num_cavs = cav_features.shape[1]
    env = torch.div(new_cells, num_cavs * height * width, rounding_mode="floor")
    cav = torch.div(new_cells, height * width, rounding_mode="floor") % num_cavs
    cell = new_cells % (height * width)
    values = cav_features[env, cav, torch.div(cell, width, rounding_mode="floor"), cell % width]
    flat = env * (height * width) + cell
    index = flat[:, None].expand(-1, channels)
    fused_cells.view(-1, channels).scatter_reduce_(0, index, values, "amax", include_self=True)
    return torch.unique(flat)


@dataclass(frozen=True)
class SelectionState:
    """What selection remembers within a period, for E environments and M CAV links.

    Attributes:
        cav_confidence: C_m of the period (Eq. 2, computed once per period), [E, M, H, W].
        sent: cells uploaded so far, ``sum_tau M_m^tau``, bool [E, M, H, W].
        cav_mask: bool [E, M], False for padded links.
    """

    cav_confidence: Tensor
    sent: Tensor
    cav_mask: Tensor

    @classmethod
    def initial(cls, cav_confidence: Tensor, cav_mask: Tensor | None = None) -> SelectionState:
        """State at the start of a period: nothing sent yet."""
        if cav_confidence.dim() != 4:
            raise ValueError(
                "SelectionState.initial: cav_confidence must have shape [E, M, H, W], "
                f"got {list(cav_confidence.shape)}"
            )
        num_envs, num_cavs = cav_confidence.shape[:2]
        cav_mask = _default_cav_mask(cav_mask, num_envs, num_cavs, cav_confidence.device)
        sent = torch.zeros_like(cav_confidence, dtype=torch.bool)
        return cls(cav_confidence=cav_confidence, sent=sent, cav_mask=cav_mask)

    @functools.cached_property
    def cav_confidence_masked(self) -> Tensor:
        """C_m^t (Eq. 7); a padded link's confidence is 0, so it shows no gain and no value.
        Computed once per state (a state's tensors are never changed in place)."""
        live = self.cav_mask[:, :, None, None]
        return masked_confidence(self.cav_confidence, self.sent | ~live)

    def after(self, mask: Tensor, mask_cells: Tensor) -> SelectionState:
        """The state once ``mask`` (bool [E, M, H, W], its cells ``mask_cells`` as flat
        indices) is sent. Its masked confidence (Eq. 7) is this state's with those cells
        zeroed, the same numbers as computing it again over every cell."""
        state = SelectionState(
            cav_confidence=self.cav_confidence, sent=self.sent | mask, cav_mask=self.cav_mask
        )
        masked = self.cav_confidence_masked.clone()
        masked.view(-1)[mask_cells] = 0.0
        state.__dict__["cav_confidence_masked"] = masked  # where cached_property keeps it
        return state


class StepOutput(NamedTuple):
    """One decision step of selection (Eq. 4-7, 19); shapes for E environments, M links."""

    mask: Tensor  # M_m^t, cells sent at this step, bool [E, M, H, W]
    sent: Tensor  # sum_{tau<=t} M_m^tau, bool [E, M, H, W]
    cav_confidence_masked: Tensor  # C_m^{t+1}, after this step's mask, [E, M, H, W]
    gain: Tensor  # G_m^t, the gain the mask was chosen from, [E, M, H, W]
    request: Tensor  # R^t, [E, H, W]
    remaining_value: Tensor  # v_m^t, before this step's mask, [E, M]
    cells_sent: Tensor  # cells sent at this step, int64 [E, M]
    next_state: SelectionState  # state for step t + 1
    mask_cells: Tensor  # M_m^t's cells, flat indices e M H W + m H W + h W + w, ascending [N]


def selection_step(
    state: SelectionState,
    budget_cells: Tensor,
    rsu_confidence: Tensor,
    gain: Tensor | None = None,
    value: Tensor | None = None,
) -> StepOutput:
    """Advance selection by one decision step; the state itself is not modified.

    Request from the RSU's current confidence (Eq. 4), gain from the masked CAV confidence
    (Eq. 5), value (Eq. 19), top-budget masks (Eq. 6), then the update of ``sent`` and of the
    masked confidence (Eq. 7). A padded link's budget is treated as 0.

    Args:
        state: selection state before step t.
        budget_cells: B_m^t [cells], [E, M] (Eq. 14, not floored).
        rsu_confidence: C_0^t (Eq. 3), [E, H, W].
        gain, value: G_m^t of ``state`` and ``rsu_confidence`` (Eq. 5) and its v_m^t (Eq.
            19) where the caller has them (a period computes both for the value it
            observes), so they are not computed twice.
    """
    num_envs, num_cavs, height, width = state.cav_confidence.shape
    _check_shape("rsu_confidence", rsu_confidence, (num_envs, height, width), "selection_step")
    budget_cells = torch.as_tensor(budget_cells, device=state.cav_confidence.device)
    _check_shape("budget_cells", budget_cells, (num_envs, num_cavs), "selection_step")

    request = request_map(rsu_confidence)
    if gain is None:
        gain = gain_map(state.cav_confidence_masked, request)
    if value is None:
        value = remaining_value(gain)
    budget_cells = torch.where(state.cav_mask, budget_cells, torch.zeros_like(budget_cells))
    mask, cells_sent, mask_cells = _top_budget(gain, budget_cells, state.sent)
    next_state = state.after(mask, mask_cells)
    return StepOutput(
        mask=mask,
        sent=next_state.sent,
        cav_confidence_masked=next_state.cav_confidence_masked,
        gain=gain,
        request=request,
        remaining_value=value,
        cells_sent=cells_sent,
        next_state=next_state,
        mask_cells=mask_cells,
    )


class EpisodeOutput(NamedTuple):
    """A whole period of selection and fusion (T decision steps)."""

    cells_sent: Tensor  # cells sent at each step, int64 [T, E, M]
    remaining_value: Tensor  # v_m^t at each step, before its mask, [T, E, M]
    fused_features: Tensor  # F_fused^T, [E, C, H, W] (F_0 itself when T = 0)
    rsu_confidence: Tensor  # C_0^1 .. C_0^{T+1}, [T + 1, E, H, W]
    sent: Tensor  # cells received by the end of the period, bool [E, M, H, W]


def run_selection_episode(
    rsu_features: Tensor,
    cav_features: Tensor,
    cav_confidence: Tensor,
    cav_mask: Tensor | None,
    budgets: Tensor,
    confidence_fn: Callable[[Tensor], Tensor],
    fuse_fn: FuseFn = max_fusion,
) -> EpisodeOutput:
    """Run T steps of selection and fusion with given budgets (Eq. 3-9, 19).

    ``C_0^1 = confidence_fn(F_0)``; at each step t the masks are chosen from ``C_0^t``, the RSU
    fuses everything received so far into ``F_fused^t`` and ``C_0^{t+1} = confidence_fn(F_fused^t)``
    (Eq. 3). All T steps run even when nothing is left to send (later steps then send 0 cells),
    so a batch keeps one shape; the caller ends the episode early if it wants to.

    Args:
        rsu_features: F_0, [E, C, H, W].
        cav_features: F_m, [E, M, C, H, W].
        cav_confidence: C_m, [E, M, H, W].
        cav_mask: bool [E, M], False for padded links; None means all links live.
        budgets: B_m^t [cells] for every step, [T, E, M].
        confidence_fn: the classification head Gamma_c, features [E, C, H, W] -> [E, H, W].
        fuse_fn: the fusion network Gamma_phi, called as ``fuse_fn(F_0, F_m, sent, cav_mask)``.
    """
    num_envs, num_cavs, channels, height, width = cav_features.shape
    where = "run_selection_episode"
    _check_shape("rsu_features", rsu_features, (num_envs, channels, height, width), where)
    _check_shape("cav_confidence", cav_confidence, (num_envs, num_cavs, height, width), where)
    budgets = torch.as_tensor(budgets, device=cav_features.device)
    if budgets.dim() != 3 or tuple(budgets.shape[1:]) != (num_envs, num_cavs):
        raise ValueError(
            f"{where}: budgets must have shape [T, {num_envs}, {num_cavs}], "
            f"got {list(budgets.shape)}"
        )

    state = SelectionState.initial(cav_confidence, cav_mask)
    rsu_confidence = confidence_fn(rsu_features)
    fused = rsu_features
    confidences = [rsu_confidence]
    cells_sent = []
    values = []
    for budget_cells in budgets:
        step = selection_step(state, budget_cells, rsu_confidence)
        state = step.next_state
        fused = fuse_fn(rsu_features, cav_features, state.sent, state.cav_mask)
        rsu_confidence = confidence_fn(fused)
        confidences.append(rsu_confidence)
        cells_sent.append(step.cells_sent)
        values.append(step.remaining_value)

    empty = torch.zeros(0, num_envs, num_cavs, device=cav_features.device)
    return EpisodeOutput(
        cells_sent=torch.stack(cells_sent) if cells_sent else empty.long(),
        remaining_value=torch.stack(values) if values else empty.to(cav_confidence.dtype),
        fused_features=fused,
        rsu_confidence=torch.stack(confidences),
        sent=state.sent,
    )
