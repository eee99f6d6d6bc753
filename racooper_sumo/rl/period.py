"""One perception period for a batch of E environments: the T decision steps of Section II-B
and III-A, with one fusion and head forward for the whole batch per step.

Per environment the period is fixed before the first step: the channel's gains for every
sub-step (drawn once, `PeriodChannel`), the frozen backbone's features F_0, F_m and the CAVs'
confidence maps C_m (Eq. 1-2), and the ground truth. Each step then maps an allocation (RB and
power per link) to rates (Eq. 10-12), budgets floor(B_m(t)) (Eq. 13-14), top-budget masks and
masked confidences (Eq. 4-7), fused features (Eq. 8-9), the refreshed RSU confidence (Eq. 3),
the detection loss (Eq. 16) and the reward (Eq. 21).

The RL environment, the batched environment and the `run` evaluation all step this one class.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import torch

from racooper_sumo.config import SimConfig
from racooper_sumo.perception.detector import EncodedBatch
from racooper_sumo.perception.loss import (
    DetectionLoss,
    cell_loss_sums,
    detection_loss,
    encode_targets,
)
from racooper_sumo.perception.model import BevDetector, HeadOutput, HeadsStart, IncrementalHeads
from racooper_sumo.perception.postprocess import detect
from racooper_sumo.perception.quantise import quantise
from racooper_sumo.perception.selection import (
    SelectionState,
    gain_map,
    request_map,
    scatter_max_cells,
    selection_step,
    sparse_confidence,
)
from racooper_sumo.phy.features import features_per_step
from racooper_sumo.phy.link import spectral_efficiency
from racooper_sumo.phy.period_channel import PeriodChannel
from racooper_sumo.phy.rates import link_rates_bps
from racooper_sumo.rl.allocators import NO_RB, AllocationContext

ALPHA_CENTRE_DB = -75.0
ALPHA_SCALE_DB = 15.0
FADING_SCALE_DB = 10.0
ORACLE_CHUNK = 64
"""Candidate fused maps the oracle's look-ahead runs through the heads at once."""
PADDED_ALPHA = -1.0
"""Observation normalisation: alpha_m as (alpha_dB + 75) / 15 (about -1..1 over 25-150 m),
|h|^2 as 10 log10 |h|^2 / 10; a padded link's alpha reads PADDED_ALPHA and its fading 0."""


class StepResult(NamedTuple):
    """What one step did, per environment."""

    reward: np.ndarray
    """Eq. (21). Shape [E]."""
    rate_term: np.ndarray
    """sum_m R_m(t) [Mbit/s], mean over the step's sub-steps (Eq. 21's rate term). [E]."""
    det_loss_drop: np.ndarray
    """L_det before the step minus after it (so a positive value is an improvement). [E]."""
    det_loss: np.ndarray
    """L_det after the step. [E]."""
    rates_bps: np.ndarray
    """R_m per sub-step (Eq. 12). Shape [E, T_s, M]."""
    cells_sent: np.ndarray
    """Cells sent this step. Shape [E, M]."""
    terminated: np.ndarray
    """No CAV has anything left to send. [E], bool."""
    truncated: np.ndarray
    """The period is over (T steps done) and not terminated. [E], bool."""


class PrecomputedMaps(NamedTuple):
    """What a period's start computes from its frames' whole features (`precompute_maps`)."""

    rsu_reduced: torch.Tensor
    """The heads' 1x1 reduction of F_0. Shape [B, head_channels, X, Y]."""
    cav_confidence: torch.Tensor
    """C_m, sparse (`sparse_confidence`). Shape [B, M, X, Y]."""


@torch.no_grad()
def precompute_maps(
    detector: BevDetector, config: SimConfig, encoded: EncodedBatch
) -> PrecomputedMaps:
    """`PrecomputedMaps` of a batch of whole encoded frames."""
    batch, cavs = encoded.cav_mask.shape
    cav_conf = detector.confidence(encoded.cav_features.flatten(0, 1))
    cav_conf = cav_conf.view(batch, cavs, *cav_conf.shape[-2:])
    return PrecomputedMaps(
        rsu_reduced=detector.reduce(encoded.rsu_features),
        cav_confidence=sparse_confidence(cav_conf, config.perception.sparse_confidence_threshold),
    )


def _sendable_cells(
    cav_confidence: torch.Tensor,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """(cav, row, col) of every cell of positive sparse confidence ``cav_confidence`` [M, X,
    Y], and (row, col) of their union over the CAVs, row-major: where `SparseEncoding` keeps
    F_m and F_0."""
    sendable = cav_confidence > 0
    cav, row, col = sendable.nonzero(as_tuple=True)
    union_row, union_col = sendable.any(dim=0).nonzero(as_tuple=True)
    return cav, row, col, union_row, union_col


class SparseEncoding(NamedTuple):
    """A frame's frozen-backbone output under max fusion, kept where a period reads it.

    A period reads F_0 and F_m only at the cells a CAV can send (those of positive sparse
    confidence): fusion touches only the cells received, the heads change only within a few
    cells of them, and gains come from the sparse confidences. So a frame keeps F_m at each
    CAV's cells, F_0 at their union, the sparse confidences and the heads' start
    (`HeadsStart`: the trunk's inputs near those cells, the whole map's head rows), about
    2.3 MB at the defaults against 10 MB for the whole float32 features; and
    `CollaborativePeriods.start_sparse` plays the same period as `start` on the whole
    features, number for number, without building them or running the trunk."""

    cav_confidence: torch.Tensor
    """C_m, sparse (`sparse_confidence`). [1, M, X, Y]."""
    heads: HeadsStart
    cav_mask: torch.Tensor
    """[1, M], bool."""
    cav_values: torch.Tensor
    """F_m as the RSU receives it (`quantise` at ``config.features.bits_per_value``, each
    map's channel scaled by its whole map as `start` does) at ``cav_confidence[0].nonzero()``
    (CAV, row, column order). [N, C]."""
    rsu_values: torch.Tensor
    """F_0 at the cells where any CAV's sparse confidence is positive (row-major). [U, C]."""

    @classmethod
    def of(cls, detector, config: SimConfig, encoded: EncodedBatch) -> SparseEncoding:
        maps = precompute_maps(detector, config, encoded)
        confidence = maps.cav_confidence[0]
        cav, row, col, union_row, union_col = _sendable_cells(confidence)
        heads = IncrementalHeads(detector, 0, *confidence.shape[-2:])
        return cls(
            cav_confidence=maps.cav_confidence,
            heads=heads.start_of(maps.rsu_reduced, (confidence > 0).any(dim=0)),
            cav_mask=encoded.cav_mask.clone(),
            # Quantised here, over each whole map: Q = 8's scale is the map's channel maximum,
            # which the sendable cells alone do not hold.
            cav_values=quantise(encoded.cav_features, config.features.bits_per_value)[
                0, cav, :, row, col
            ].clone(),
            rsu_values=encoded.rsu_features[0, :, union_row, union_col].t().contiguous(),
        )

    def cells(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """(cav, row, col) of ``cav_values`` and (row, col) of ``rsu_values``."""
        return _sendable_cells(self.cav_confidence[0])


def _fuse_received(
    detector: BevDetector,
    fused_cells: torch.Tensor,
    cav_features: torch.Tensor,
    new_cells: torch.Tensor,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Max-fuse the cells received (``new_cells``: bool [B, M, H, W] or their flat indices,
    as `scatter_max_cells` takes them) from ``cav_features`` [B, M, H, W, C'] into
    ``fused_cells`` [B, H, W, C'], in place. Returns the cells that received something (flat
    indices, `scatter_max_cells`) and their reduced values [N, head_channels] (the heads' 1x1
    reduction)."""
    changed = scatter_max_cells(fused_cells, cav_features, new_cells)
    values = detector.reduce_cells(fused_cells.view(-1, fused_cells.shape[-1])[changed])
    return changed, values


class CollaborativePeriods:
    """E environments, each inside one period; `start` loads a period into some of them."""

    def __init__(
        self,
        config: SimConfig,
        detector: BevDetector,
        num_envs: int,
        power_levels_w: np.ndarray,
        noise_w: float,
    ) -> None:
        self.config = config
        self.detector = detector
        self.num_envs = num_envs
        self.power_levels_w = np.asarray(power_levels_w, dtype=np.float64)
        self.noise_w = float(noise_w)
        timing, channel = config.timing, config.channel
        self.link = channel.link_model
        self.steps = timing.steps_per_period
        self.substeps = timing.substeps_per_step
        self.num_links = channel.num_links
        self.num_rbs = channel.num_rbs
        cells = (config.features.grid_cells_x, config.features.grid_cells_y)
        c = config.features.values_per_cell
        e, m = num_envs, self.num_links
        self.incremental = (
            IncrementalHeads(detector, e, *cells) if detector.attention is None else None
        )
        """Max fusion: the heads kept up to date cell by cell. None: a learned fusion, which
        recomputes the map from everything received at each step."""
        self.rsu_features = torch.zeros(e, c, *cells) if self.incremental is None else None
        """F_0 [E, C', X, Y], for a learned fusion only (max fusion starts ``fused_cells``
        from it)."""
        self.cav_features = torch.zeros(e, m, *cells, c)
        """F_m channel-last [E, M, X, Y, C'] (a cell's values side by side: fusion reads
        cells one by one)."""
        self._written: list[tuple[torch.Tensor, ...] | None] = [None] * e
        """Per env, the cells `start_sparse` wrote for its last frame (cav, row, col, union row,
        union col); None: possibly every cell (a fresh env, or `start`)."""
        self.cav_mask = torch.zeros(e, m, dtype=torch.bool)
        self.selection = SelectionState(
            cav_confidence=torch.zeros(e, m, *cells),
            sent=torch.zeros(e, m, *cells, dtype=torch.bool),
            cav_mask=self.cav_mask.clone(),
        )
        self.rsu_confidence = torch.zeros(e, *cells)
        self.fused_cells = torch.zeros(e, *cells, c)
        """F_fused^t channel-last [E, H, W, C'], updated cell by cell (max fusion)."""
        self.targets = encode_targets([np.zeros((0, 5))] * e, config.perception, config.features)
        self.gt_boxes: list[np.ndarray] = [np.zeros((0, 5))] * e
        self.channels: list[PeriodChannel | None] = [None] * e
        self.step_index = np.zeros(e, dtype=np.int64)
        self.det_loss = np.zeros(e)
        self.initial_det_loss = np.zeros(e)
        """L_det of each env's period before its first step (the ``normalised`` reward)."""
        self.initial_value = np.zeros(e)
        """sum_m v_m^1 of each env's period (the ``value_rate`` reward)."""
        self.cls_loss = np.zeros(e)
        self.carry = np.zeros((e, self.num_links))
        """Part of a cell already sent per link, carried to the next step (carry_partial_cells)."""
        self.initial_gain = torch.zeros(e, m, *cells)
        self.last_head: HeadOutput | None = None
        self._value: np.ndarray | None = None  # v_m^t cache, cleared whenever the state moves
        self._looked: list[dict[bytes, float]] = [{} for _ in range(e)]
        """Per env, the L_det `det_loss_after` found for each budget vector at the current
        step, cleared whenever the state moves."""
        self._sendable_now: list[np.ndarray | None] = [None] * e
        """Per env, `_sendable` at the current step, cleared with ``_looked``."""
        self._gain: tuple[torch.Tensor, torch.Tensor] | None = None
        """G_m^t [E, M, H, W] and v_m^t [E, M] as tensors, computed with ``_value``."""

    # -- loading periods ---------------------------------------------------------------
    @torch.no_grad()
    def start(
        self,
        env_ids: Sequence[int],
        channels: Sequence[PeriodChannel],
        encoded: EncodedBatch,
        gt_boxes: Sequence[np.ndarray],
    ) -> None:
        """Load one period into each of ``env_ids`` (``encoded`` has one row per env id, the
        frames' whole features)."""
        self._set_links(env_ids, channels, encoded.cav_mask, gt_boxes)
        ids = torch.as_tensor(list(env_ids), dtype=torch.long)
        if self.rsu_features is not None:
            self.rsu_features[ids] = encoded.rsu_features
        cav_features = quantise(encoded.cav_features, self.config.features.bits_per_value)
        self.cav_features[ids] = cav_features.permute(0, 1, 3, 4, 2)
        self.fused_cells[ids] = encoded.rsu_features.permute(0, 2, 3, 1)
        for env in env_ids:
            self._written[env] = None
        precomputed = precompute_maps(self.detector, self.config, encoded)
        self._load_maps(env_ids, precomputed.cav_confidence, reduced=precomputed.rsu_reduced)

    @torch.no_grad()
    def start_sparse(
        self,
        env_ids: Sequence[int],
        channels: Sequence[PeriodChannel],
        frames: Sequence[SparseEncoding],
        gt_boxes: Sequence[np.ndarray],
    ) -> None:
        """`start` from frames kept only where a period reads them (`SparseEncoding`, max
        fusion): each env's features are written at the frame's sendable cells after the
        cells its last frame wrote are cleared, and its heads loaded from the frame's
        `HeadsStart`; the whole [M, C, X, Y] features are never built, the trunk never run.
        The same period as `start` on the frame's whole features, number for number (a test
        holds it)."""
        if self.incremental is None:
            raise ValueError(
                "start_sparse: sparse frames are for max fusion; a learned fusion reads every "
                "cell, start it with the whole features (start)"
            )
        cav_mask = torch.cat([frame.cav_mask for frame in frames])
        self._set_links(env_ids, channels, cav_mask, gt_boxes)
        for env, frame in zip(env_ids, frames, strict=True):
            written = self._written[env]
            if written is None:
                self.cav_features[env].zero_()
                self.fused_cells[env].zero_()
            else:
                cav, row, col, union_row, union_col = written
                self.cav_features[env, cav, row, col] = 0.0
                self.fused_cells[env, union_row, union_col] = 0.0
            cav, row, col, union_row, union_col = self._written[env] = frame.cells()
            self.cav_features[env, cav, row, col] = frame.cav_values  # quantised (`of`)
            self.fused_cells[env, union_row, union_col] = frame.rsu_values
        confidence = torch.cat([frame.cav_confidence for frame in frames])
        self._load_maps(env_ids, confidence, starts=[frame.heads for frame in frames])

    def _set_links(
        self,
        env_ids: Sequence[int],
        channels: Sequence[PeriodChannel],
        cav_mask: torch.Tensor,
        gt_boxes: Sequence[np.ndarray],
    ) -> None:
        """Each env's channel, ground truth and CAV slots, the channel's links checked
        against the slots first (nothing is written when one disagrees)."""
        for row, env in enumerate(env_ids):
            link_mask = channels[row].link_mask
            if not np.array_equal(link_mask, cav_mask[row].numpy()):
                raise ValueError(
                    f"env {env}: channel link mask {link_mask.tolist()} differs from the CAVs "
                    f"present {cav_mask[row].tolist()}; links and CAV slots must agree"
                )
        for row, env in enumerate(env_ids):
            self.channels[env] = channels[row]
            self.gt_boxes[env] = np.asarray(gt_boxes[row], dtype=np.float64).reshape(-1, 5)
        self.cav_mask[torch.as_tensor(list(env_ids), dtype=torch.long)] = cav_mask

    def _load_maps(
        self,
        env_ids: Sequence[int],
        cav_conf: torch.Tensor,
        reduced: torch.Tensor | None = None,
        starts: list[HeadsStart] | None = None,
    ) -> None:
        """The rest of a start, once the features are in place: selection state, heads,
        RSU confidence, targets, L_det and the initial gains of ``env_ids``, from the sparse
        CAV confidences ``cav_conf`` [B, M, X, Y] and either the RSU's reduced maps
        ``reduced`` [B, head_channels, X, Y] or (max fusion) ``starts``, each frame's
        `HeadsStart`."""
        ids = torch.as_tensor(list(env_ids), dtype=torch.long)
        cav_mask = self.cav_mask[ids]
        sent = self.selection.sent.clone()
        sent[ids] = False
        confidence = self.selection.cav_confidence.clone()
        confidence[ids] = cav_conf
        self.selection = SelectionState(
            cav_confidence=confidence, sent=sent, cav_mask=self.cav_mask.clone()
        )
        if self.incremental is None:
            head = self.detector.heads_on_reduced(reduced)
            self.last_head = None
        else:
            heads_now = self.incremental
            head = heads_now.reset(ids, reduced) if starts is None else heads_now.load(ids, starts)
            self.last_head = heads_now.head_output()
        rsu_confidence = self.detector.confidence_from(head)
        self.rsu_confidence[ids] = rsu_confidence
        targets = encode_targets(
            [self.gt_boxes[e] for e in env_ids], self.config.perception, self.config.features
        )
        for field, value in zip(self.targets, targets, strict=True):
            field[ids] = value
        parts = detection_loss(head, targets, self.config.perception)
        self.det_loss[list(env_ids)] = parts.total.numpy()
        self.initial_det_loss[list(env_ids)] = self.det_loss[list(env_ids)]
        self.cls_loss[list(env_ids)] = parts.cls.numpy()
        masked = SelectionState(cav_conf, torch.zeros_like(sent[ids]), cav_mask)
        self.initial_gain[ids] = gain_map(masked.cav_confidence_masked, request_map(rsu_confidence))
        self.initial_value[list(env_ids)] = self.initial_gain[ids].sum(dim=(-2, -1)).sum(1).numpy()
        self.step_index[list(env_ids)] = 0
        self.carry[list(env_ids)] = 0.0
        self._value = None
        for env in env_ids:
            self._looked[env], self._sendable_now[env] = {}, None

    # -- what the allocators see -------------------------------------------------------
    @torch.no_grad()
    def remaining_value(self) -> np.ndarray:
        """v_m^t (Eq. 19) of every environment at its current step. Shape [E, M]."""
        if self._value is None:
            gain = gain_map(self.selection.cav_confidence_masked, request_map(self.rsu_confidence))
            self._gain = gain, gain.sum(dim=(-2, -1))
            self._value = self._gain[1].numpy().astype(np.float64)
        return self._value

    def _channel(self, env: int) -> PeriodChannel:
        channel = self.channels[env]
        if channel is None:
            raise RuntimeError(f"env {env} has no period loaded; call start() first")
        return channel

    def own_untransmitted_cells(self) -> np.ndarray:
        """Cells of each CAV's own sparse confidence map it has not sent yet (Eq. 7's masked
        confidence above 0; 0 for a padded slot), whatever the RSU sees. Shape [E, M], int."""
        masked = self.selection.cav_confidence_masked
        return (masked > 0).flatten(2).sum(dim=2).numpy()

    def contexts(self) -> list[AllocationContext]:
        """What every env's allocator sees at its current step (`AllocationContext`)."""
        value = self.remaining_value()
        own_cells = self.own_untransmitted_cells()
        contexts = []
        for env in range(self.num_envs):
            channel = self._channel(env)
            step = int(self.step_index[env])
            contexts.append(
                AllocationContext(
                    gain_lin=channel.csi_gain_lin[min(step, self.steps - 1)],
                    large_scale_gain_db=channel.large_scale_gain_db,
                    remaining_value=value[env],
                    link_mask=channel.link_mask,
                    power_levels_w=self.power_levels_w,
                    noise_w=self.noise_w,
                    rb_bandwidth_hz=self.config.channel.rb_bandwidth_hz,
                    step_index=step,
                    num_steps=self.steps,
                    det_loss_after=functools.partial(self.det_loss_after, env),
                    link=self.link,
                    own_untransmitted_cells=own_cells[env],
                    budgets_after=functools.partial(self.budgets_after, env),
                    rollout_losses=functools.partial(self.rollout_losses, env),
                )
            )
        return contexts

    def observations(self, value_scale: float) -> np.ndarray:
        """Every env's `observation` of its current step, [E, 3M + MK + 1] (float32): what
        `contexts` would give one by one."""
        steps = np.minimum(self.step_index, self.steps - 1)
        channels = [self._channel(env) for env in range(self.num_envs)]
        return observations(
            np.stack([ch.csi_gain_lin[step] for ch, step in zip(channels, steps, strict=True)]),
            np.stack([channel.large_scale_gain_db for channel in channels]),
            self.remaining_value(),
            np.stack([channel.link_mask for channel in channels]),
            self.step_index,
            self.steps,
            value_scale,
        )

    @torch.no_grad()
    def budgets_after(self, env: int, rb_index: np.ndarray, power_index: np.ndarray) -> np.ndarray:
        """The cells each link of ``env`` would send in its current step, were each joint
        action (RB, power index [N, M]) taken: floor(B_m(t)) on the step's true sub-step
        gains (Eq. 12-14, with the carried partial cell), capped at the cells of positive
        gain the link has not sent yet. [N, M], float. The ground truth, for the oracle."""
        rb_index = np.asarray(rb_index, dtype=np.int64)
        power_index = np.asarray(power_index, dtype=np.int64)
        channel = self.channels[env]
        step = min(int(self.step_index[env]), self.steps - 1)
        rates = link_rates_bps(
            channel.gain_lin[step][None],
            rb_index[:, None],
            self.power_levels_w[power_index][:, None],
            self.noise_w,
            self.config.channel.rb_bandwidth_hz,
            link=self.link,
        )  # [N, Ts, M]
        budget = np.floor(self._capacity(rates, axis=1) + self.carry[env])
        return np.minimum(budget, self._sendable(env))

    def _sendable(self, env: int) -> np.ndarray:
        """Cells of positive gain G_m^t (Eq. 5) each link of ``env`` has not sent. [M]."""
        if self._sendable_now[env] is None:
            state = self.selection
            gain = gain_map(
                state.cav_confidence_masked[env : env + 1],
                request_map(self.rsu_confidence[env : env + 1]),
            )[0]
            sendable = ((gain > 0) & ~state.sent[env]).flatten(1).sum(dim=1).numpy()
            self._sendable_now[env] = sendable
        return self._sendable_now[env]

    @torch.no_grad()
    def det_loss_after(self, env: int, rb_index: np.ndarray, power_index: np.ndarray) -> np.ndarray:
        """L_det of ``env`` after its current step, were each joint action taken. [N].

        The ground-truth look-ahead of the oracle: each action's rates on the step's true
        sub-step gains give its budgets (Eq. 12-14, with the carried partial cell), capped at
        the cells each link still has to send; only the distinct budget vectors that no other
        sends at least as much on every link (the Pareto-maximal ones) are run through
        selection, fusion, heads and the loss (Eq. 4-9, 3, 16). Every other action gets
        ``inf``: it sends no more anywhere than some evaluated one. This is the oracle's
        objective (the least loss among the actions that send the most), tens of maps instead
        of (K P)^M; it is not the least L_det over every action: fewer cells often give a lower
        loss after the step (on the exhaustive oracle's trajectory at the defaults, 221 steps
        of 6 live periods, some covered budget vector was lower on 90% of steps, by a median
        6e-4 against a mean step drop of 3e-3, sending 3.2 cells where the oracle sends 6.2).
        A vector's loss is kept until the state moves, so asking again costs nothing and
        gives the same number.
        """
        budget = self.budgets_after(env, rb_index, power_index)
        vectors, inverse = np.unique(budget, axis=0, return_inverse=True)
        covers = (vectors[:, None, :] >= vectors[None, :, :]).all(axis=-1)
        dominated = covers.sum(axis=0) > 1  # another vector is >= it everywhere
        keep = np.flatnonzero(~dominated)
        losses = np.full(len(vectors), np.inf)
        # A budget vector's loss is kept until the env's state moves: a search that asks
        # for it again gets the same number without the heads run again (keyed by the
        # path too: the dense heads agree with the incremental ones to 1e-5, not the bit).
        memo = self._looked[env]
        path = b"dense" if self.incremental is None else b"incremental"
        keys = [path + vectors[i].tobytes() for i in keep]
        for i, key in zip(keep, keys, strict=True):
            losses[i] = memo.get(key, np.inf)
        fresh = [key not in memo for key in keys]
        todo = keep[fresh]
        self._evaluate_budgets(env, vectors, todo, losses)
        memo.update(
            (key, float(losses[i])) for i, key, new in zip(keep, keys, fresh, strict=True) if new
        )
        return losses[inverse.reshape(-1)]

    def _evaluate_budgets(
        self, env: int, vectors: np.ndarray, todo: np.ndarray, losses: np.ndarray
    ) -> None:
        """L_det of env ``env`` after a step of each budget vector ``vectors[todo]`` [N, M]
        (capped floor(B_m(t))), written into ``losses[todo]``; env's state untouched."""
        state = self.selection
        if len(todo) == 0:
            return
        for chunk in np.array_split(todo, max(1, -(-len(todo) // ORACLE_CHUNK))):
            n = len(chunk)
            candidates = SelectionState(
                cav_confidence=state.cav_confidence[env].expand(n, *state.cav_confidence.shape[1:]),
                sent=state.sent[env].expand(n, *state.sent.shape[1:]),
                cav_mask=state.cav_mask[env].expand(n, -1),
            )
            out = selection_step(
                candidates,
                torch.from_numpy(vectors[chunk]),
                self.rsu_confidence[env].expand(n, *self.rsu_confidence.shape[1:]),
            )
            if self.incremental is not None:
                losses[chunk] = self._loss_of_variants(env, out.mask)
                continue
            head = self._fuse_and_detect(
                self.rsu_features[env].expand(n, *self.rsu_features.shape[1:]),
                self.cav_features[env].expand(n, *self.cav_features.shape[1:]),
                self.cav_mask[env].expand(n, -1),
                out.sent,
            )
            targets = type(self.targets)(*(field[[env] * n] for field in self.targets))
            parts = detection_loss(head, targets, self.config.perception)
            losses[chunk] = parts.total.numpy()

    def _loss_of_variants(self, env: int, new_cells: torch.Tensor) -> np.ndarray:
        """L_det of env ``env`` were each of B variants' cells ``new_cells`` [B, M, H, W]
        received now, env's state untouched (max fusion). Only the cells a variant changes and
        what the trunk carries from them are computed (`IncrementalHeads.variants`); L_det is
        additive over cells (`cell_loss_sums`), so each variant's is env's plus the change of
        those cells' shares."""
        count, _, height, width = new_cells.shape
        channels = self.fused_cells.shape[-1]
        variant, cav, row, col = new_cells.nonzero(as_tuple=True)
        flat = (variant * height + row) * width + col
        if len(flat) == 0:
            return np.full(count, self.det_loss[env])
        cells, slot = torch.unique(flat, return_inverse=True)
        fused = self.fused_cells[env].view(-1, channels)[cells % (height * width)].clone()
        received = self.cav_features[env, cav, row, col]
        fused.scatter_reduce_(0, slot[:, None].expand(-1, channels), received, "amax")
        values = self.detector.reduce_cells(fused)
        heads = self.incremental
        which, x, y, rows = heads.variants(env, count, cells, values)
        at = torch.full_like(which, env)
        share = (
            self._shares(at, x, y, rows).total
            - self._shares(at, x, y, heads.outputs[env, x, y]).total
        )
        change = torch.zeros(count, dtype=torch.float64).index_add_(0, which, share)
        return self.det_loss[env] + (change / self._positives()[env]).numpy()

    def _fuse_and_detect(
        self,
        rsu_features: torch.Tensor,
        cav_features: torch.Tensor,
        cav_mask: torch.Tensor,
        sent: torch.Tensor,
    ) -> HeadOutput:
        """The detector's fusion (Eq. 8-9) of everything received (``sent`` [B, M, H, W]) on
        whole maps, and its heads, for a batch of B maps (F_m channel-last [B, M, H, W, C']):
        a learned fusion's step. Max fusion updates the heads cell by cell instead
        (`IncrementalHeads`); this is the dense path its tests compare with."""
        detector = self.detector
        features = cav_features.permute(0, 1, 4, 2, 3)
        return detector.heads(detector.fuse(rsu_features, features, sent, cav_mask))

    def _fuse_and_detect_incremental(self, new_cells: torch.Tensor) -> np.ndarray:
        """One step's fusion, heads, RSU confidence and L_det, recomputing only what the
        received cells ``new_cells`` (`StepOutput.mask_cells`) reach (`IncrementalHeads`). A
        map that received nothing keeps its heads, confidence and loss. Returns L_det after it
        [E]."""
        changed, values = _fuse_received(
            self.detector, self.fused_cells, self.cav_features, new_cells
        )
        loss = self.det_loss.copy()
        if len(changed):
            heads = self.incremental
            heads.update(changed, values)
            env, x, y, before = heads.last_rows
            after = heads.outputs[env, x, y]
            self.rsu_confidence[env, x, y] = torch.sigmoid(after[:, : heads.anchors]).amax(1)
            change_total, change_cls = self._change_of_shares(env, x, y, before, after)
            loss += change_total
            self.cls_loss = self.cls_loss + change_cls
        self.last_head = self.incremental.head_output()
        return loss

    def _shares(
        self, env: torch.Tensor, x: torch.Tensor, y: torch.Tensor, rows: torch.Tensor
    ) -> DetectionLoss:
        """Each head row's share of L_det's terms times its env's positives (`cell_loss_sums`):
        ``rows`` [N, O] at cells (env, x, y) against env's targets there; each term [N]."""
        labels, reg, direction = (field[env, ..., x, y] for field in self.targets)
        targets = type(self.targets)(labels[..., None, None], reg[..., None, None],
                                     direction[..., None, None])  # fmt: skip
        heads = self.incremental.rows_as_heads(rows)
        shares = cell_loss_sums(heads, targets, self.config.perception)
        return DetectionLoss(*(term[:, 0, 0].double() for term in shares))

    def _positives(self) -> torch.Tensor:
        """max(1, positives) of every env's targets [E], the divisor of its L_det."""
        return self.targets.labels.flatten(1).sum(dim=1).clamp(min=1.0).double()

    def _change_of_shares(
        self,
        env: torch.Tensor,
        x: torch.Tensor,
        y: torch.Tensor,
        before: torch.Tensor,
        after: torch.Tensor,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The change of L_det and of L_cls of every env [E] when its head rows at (env, x, y)
        go from ``before`` to ``after`` [N, O] (L_det is additive over cells)."""  # fmt: skip
        count = len(env)
        both = self._shares(env.repeat(2), x.repeat(2), y.repeat(2), torch.cat([after, before]))
        positives = self._positives()
        out = []
        for term in (both.total, both.cls):
            change = torch.zeros(self.num_envs, dtype=torch.float64)
            change.index_add_(0, env, term[:count] - term[count:])
            out.append((change / positives).numpy())
        return out[0], out[1]

    def _reward(
        self,
        rates_bps: np.ndarray,
        rate_mbps: np.ndarray,
        drop: np.ndarray,
        value_before: np.ndarray,
        gains: np.ndarray,
    ) -> np.ndarray:
        """The step's reward per env, of ``reward.kind`` (see `config.RewardConfig`).

        ``rates_bps`` [E, Ts, M], ``rate_mbps`` its sum over links averaged over sub-steps
        [E], ``drop`` L_det before minus after [E], ``value_before`` v_m^t [E, M], ``gains``
        the step's sub-step gains [E, Ts, M, K]."""
        cfg = self.config.reward
        if cfg.kind == "paper":
            return cfg.lambda_rate * rate_mbps + cfg.lambda_det * drop
        if cfg.kind == "det_drop":
            return cfg.lambda_det * drop
        if cfg.kind == "value_rate":
            total = self.initial_value[:, None]
            weight = np.divide(
                self.num_links * value_before, total, out=np.zeros_like(value_before),
                where=total > 0,
            )  # fmt: skip
            weighted = (rates_bps.mean(axis=1) * weight).sum(axis=-1) / 1e6
            return cfg.lambda_rate * weighted + cfg.lambda_det * drop
        # normalised: the rate against the step's best single-link rate on every RB.
        present = self.cav_mask.numpy()[:, None, :, None]
        snr = self.power_levels_w.max() * gains * present / self.noise_w  # [E, Ts, M, K]
        efficiency = spectral_efficiency(snr, self.link)
        best = self.config.channel.rb_bandwidth_hz * efficiency.max(axis=2).sum(-1)
        rate_max = best.mean(axis=-1)  # [E]
        rate_term = np.divide(rate_mbps * 1e6, rate_max, out=np.zeros_like(rate_max),
                              where=rate_max > 0)  # fmt: skip
        loss_term = np.divide(drop, self.initial_det_loss, out=np.zeros_like(drop),
                              where=self.initial_det_loss > 0)  # fmt: skip
        return rate_term / self.steps + loss_term

    def _capacity(self, rates_bps: np.ndarray, axis: int) -> np.ndarray:
        """B_m(t) [cells, not floored] of per-sub-step rates (Eq. 13-14)."""
        features = self.config.features
        return features_per_step(
            rates_bps,
            self.config.timing.substep_s,
            features.values_per_cell,
            features.bits_per_value,
            axis=axis,
        )

    # -- one decision step -----------------------------------------------------------
    @torch.no_grad()
    def step(
        self,
        rb_index: np.ndarray,
        power_index: np.ndarray,
        interference_w: np.ndarray | None = None,
    ) -> StepResult:
        """Apply one allocation per environment ([E, M] each) and advance every env one step.

        ``interference_w``: power [W] other RSUs' CAVs put on each RB at each env's RSU during
        the step's sub-steps, shape [E, T_s, K] (`phy.interference`); None: none (one RSU)."""
        rb_index = np.asarray(rb_index, dtype=np.int64)
        power_index = np.asarray(power_index, dtype=np.int64)
        value_before = self.remaining_value()
        gains = np.stack(
            [
                self.channels[e].gain_lin[min(int(self.step_index[e]), self.steps - 1)]
                for e in range(self.num_envs)
            ]
        )  # [E, Ts, M, K]
        rates = link_rates_bps(
            gains,
            rb_index[:, None],
            self.power_levels_w[power_index][:, None],
            self.noise_w,
            self.config.channel.rb_bandwidth_hz,
            link=self.link,
            external_interference_w=interference_w,
        )  # [E, Ts, M]
        features = self.config.features
        capacity = self._capacity(rates, axis=1)
        if features.carry_partial_cells:
            capacity = capacity + self.carry
            self.carry = capacity - np.floor(capacity)
        budget = torch.from_numpy(np.floor(capacity))
        gain, value = self._gain
        out = selection_step(self.selection, budget, self.rsu_confidence, gain=gain, value=value)
        self.selection = out.next_state
        if self.incremental is not None:
            loss = self._fuse_and_detect_incremental(out.mask_cells)
        else:
            head = self._fuse_and_detect(
                self.rsu_features, self.cav_features, self.cav_mask, out.sent
            )
            self.last_head = head
            self.rsu_confidence = self.detector.confidence_from(head)
            parts = detection_loss(head, self.targets, self.config.perception)
            loss = parts.total.numpy()
            self.cls_loss = parts.cls.numpy()
        drop = self.det_loss - loss
        self.det_loss = loss
        rate_mbps = rates.sum(axis=-1).mean(axis=-1) / 1e6
        reward = self._reward(rates, rate_mbps, drop, value_before, gains)
        self.step_index += 1
        self._value = None
        self._looked = [{} for _ in range(self.num_envs)]
        self._sendable_now = [None] * self.num_envs
        left = self.remaining_value().sum(axis=1)
        unsent = (~self.selection.sent & self.cav_mask[:, :, None, None]).flatten(1).any(dim=1)
        terminated = (left <= 1e-9) | ~unsent.numpy()
        truncated = (self.step_index >= self.steps) & ~terminated
        return StepResult(
            reward=reward,
            rate_term=rate_mbps,
            det_loss_drop=drop,
            det_loss=loss.copy(),
            rates_bps=rates,
            cells_sent=out.cells_sent.numpy(),
            terminated=terminated,
            truncated=truncated,
        )

    # -- continuations (the look-ahead oracle) -------------------------------------------
    @torch.no_grad()
    def branch(self, env: int, count: int) -> CollaborativePeriods:
        """``count`` copies of env ``env`` as it stands now, to be stepped apart from this
        batch (the look-ahead's continuations). What a step only reads (F_m, F_0, C_m, the
        targets, the initial gains) is shared with this batch; what it writes (the fused
        cells, the heads' caches, the RSU confidence, the selection's sent cells, the
        losses, the carried cells, the step) is copied. This batch is left untouched."""
        new = object.__new__(CollaborativePeriods)
        new.__dict__.update(self.__dict__)
        new.num_envs = count

        def shared(tensor: torch.Tensor) -> torch.Tensor:
            return tensor[env].expand(count, *tensor.shape[1:])

        def copied(tensor: torch.Tensor) -> torch.Tensor:
            return tensor[env : env + 1].repeat(count, *[1] * (tensor.dim() - 1))

        rows = [env] * count
        if self.incremental is not None:
            heads = object.__new__(IncrementalHeads)
            heads.__dict__.update(self.incremental.__dict__)
            heads.inputs = [copied(layer) for layer in self.incremental.inputs]
            heads.outputs = copied(self.incremental.outputs)
            heads.last_rows = None
            new.incremental = heads
            new.last_head = heads.head_output()
        else:
            new.rsu_features = shared(self.rsu_features)
            head = self.last_head
            new.last_head = None if head is None else HeadOutput(*(f[rows] for f in head))
        new.cav_features = shared(self.cav_features)
        new._written = [None] * count
        new.cav_mask = copied(self.cav_mask)
        state = self.selection
        new.selection = SelectionState(
            cav_confidence=shared(state.cav_confidence),
            sent=copied(state.sent),
            cav_mask=copied(state.cav_mask),
        )
        new.rsu_confidence = copied(self.rsu_confidence)
        new.fused_cells = copied(self.fused_cells)
        new.targets = type(self.targets)(*(copied(field) for field in self.targets))
        new.gt_boxes = [self.gt_boxes[env]] * count
        new.channels = [self.channels[env]] * count
        for name in ("step_index", "det_loss", "initial_det_loss", "initial_value", "cls_loss",
                     "carry"):  # fmt: skip
            setattr(new, name, getattr(self, name)[rows].copy())
        new.initial_gain = shared(self.initial_gain)
        new._value, new._gain = None, None
        new._looked = [{} for _ in range(count)]
        new._sendable_now = [None] * count
        return new

    @torch.no_grad()
    def rollout_losses(
        self, env: int, rb_index: np.ndarray, power_index: np.ndarray, policy
    ) -> np.ndarray:
        """L_det of env ``env`` at the end of its period, were each of C joint actions (RB,
        power index [C, M]) taken at this step and ``policy`` (an allocator, `allocate`
        only: it is not reset) deciding every later step, on the period's true channel. [C].

        The ground truth, for the look-ahead oracle: the C continuations run side by side
        in one `branch` (a continuation stops sending once it has nothing left, as in
        `run`); env ``env`` itself is not moved. Other RSUs' interference is not counted."""
        rb_index = np.array(rb_index, dtype=np.int64)  # copies: later steps overwrite them
        power_index = np.array(power_index, dtype=np.int64)
        runs = self.branch(env, len(rb_index))
        done = runs.step(rb_index, power_index).terminated.copy()
        while not (done.all() or (runs.step_index >= runs.steps).all()):
            for row, context in enumerate(runs.contexts()):
                allocation = policy.allocate(context)
                rb_index[row], power_index[row] = allocation.rb_index, allocation.power_index
            rb_index[done] = NO_RB
            done |= runs.step(rb_index, power_index).terminated
        return runs.det_loss.copy()

    # -- outcomes -----------------------------------------------------------------------
    def detections(self) -> list[np.ndarray]:
        """Detections of the current fused map per environment ([N, 6], RSU frame)."""
        if self.last_head is None:  # before the first start, or a learned fusion's first step
            with torch.no_grad():
                self.last_head = (
                    self.incremental.head_output()
                    if self.incremental is not None
                    else self.detector.heads(self.rsu_features)
                )
        return detect(self.last_head, self.config.perception)

    def wanted_delivered(self, threshold: float) -> tuple[np.ndarray, np.ndarray]:
        """(wanted, delivered) cell counts per env: wanted = G_m^1 >= ``threshold``."""
        wanted = self.initial_gain >= threshold
        delivered = wanted & self.selection.sent
        return (
            wanted.flatten(1).sum(dim=1).numpy(),
            delivered.flatten(1).sum(dim=1).numpy(),
        )


def observation(context: AllocationContext, value_scale: float) -> np.ndarray:
    """s_eta (Eq. 20) normalised, float32 [3M + MK + 1]; layout:
    [alpha_m (M), 10 log10 |h_m^k|^2 / 10 (M*K, link-major), v_m / value_scale (M),
    link mask (M), step / T (1)]."""
    return observations(
        context.gain_lin[None],
        context.large_scale_gain_db[None],
        context.remaining_value[None],
        context.link_mask[None],
        np.array([context.step_index]),
        context.num_steps,
        value_scale,
    )[0]


def observations(
    gain_lin: np.ndarray,
    large_scale_gain_db: np.ndarray,
    remaining_value: np.ndarray,
    link_mask: np.ndarray,
    step_index: np.ndarray,
    num_steps: int,
    value_scale: float,
) -> np.ndarray:
    """`observation` of E envs at once, float32 [E, 3M + MK + 1], from their CSI gains [E, M,
    K], alpha_m [E, M] (dB), v_m [E, M], link masks [E, M] and steps [E] (every value as one
    env's alone: the same operations, element by element)."""
    mask = link_mask
    alpha = np.where(mask, (large_scale_gain_db - ALPHA_CENTRE_DB) / ALPHA_SCALE_DB, PADDED_ALPHA)
    alpha_lin = 10 ** (np.where(mask, large_scale_gain_db, 0.0) / 10)
    fading = np.where(
        mask[..., None],
        10 * np.log10(np.maximum(gain_lin / alpha_lin[..., None], 1e-12)) / FADING_SCALE_DB,
        0.0,
    )
    value = np.where(mask, remaining_value / value_scale, 0.0)
    return np.concatenate(
        [
            alpha,
            fading.reshape(len(fading), -1),
            value,
            mask.astype(np.float64),
            (step_index / num_steps)[:, None],
        ],
        axis=1,
    ).astype(np.float32)
