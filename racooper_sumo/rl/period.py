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

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import torch

from racooper_sumo.config import SimConfig
from racooper_sumo.perception.detector import EncodedBatch
from racooper_sumo.perception.loss import detection_loss, encode_targets
from racooper_sumo.perception.model import BevDetector, HeadOutput
from racooper_sumo.perception.postprocess import detect
from racooper_sumo.perception.selection import SelectionState, gain_map, request_map, selection_step
from racooper_sumo.phy.features import features_per_step
from racooper_sumo.phy.rates import link_rates_bps
from racooper_sumo.rl.allocators import AllocationContext

ALPHA_CENTRE_DB = -75.0
ALPHA_SCALE_DB = 15.0
FADING_SCALE_DB = 10.0
PADDED_ALPHA = -1.0
"""Observation normalisation: alpha_m as (alpha_dB + 75) / 15 (about -1..1 over 25-150 m),
|h|^2 as 10 log10 |h|^2 / 10; a padded link's alpha reads PADDED_ALPHA and its fading 0."""


class PeriodChannel(NamedTuple):
    """One period's channel, drawn once and shared by every method."""

    csi_gain_lin: np.ndarray
    """Decision-time gains per step. Shape [T, M, K]."""
    gain_lin: np.ndarray
    """Gains during each step's sub-steps. Shape [T, T_s, M, K]."""
    large_scale_gain_db: np.ndarray
    """alpha_m [dB]. Shape [M]."""
    fading_power: np.ndarray
    """|h_m^k|^2 at decision time per step. Shape [T, M, K]."""
    link_mask: np.ndarray
    """Shape [M], bool."""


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
        self.steps = timing.steps_per_period
        self.substeps = timing.substeps_per_step
        self.num_links = channel.num_links
        self.num_rbs = channel.num_rbs
        cells = (config.features.grid_cells_x, config.features.grid_cells_y)
        c = config.features.channels
        e, m = num_envs, self.num_links
        self.rsu_features = torch.zeros(e, c, *cells)
        self.cav_features = torch.zeros(e, m, c, *cells)
        self.cav_mask = torch.zeros(e, m, dtype=torch.bool)
        self.selection = SelectionState(
            cav_confidence=torch.zeros(e, m, *cells),
            sent=torch.zeros(e, m, *cells, dtype=torch.bool),
            cav_mask=self.cav_mask.clone(),
        )
        self.rsu_confidence = torch.zeros(e, *cells)
        self.targets = encode_targets([np.zeros((0, 5))] * e, config.perception, config.features)
        self.gt_boxes: list[np.ndarray] = [np.zeros((0, 5))] * e
        self.channels: list[PeriodChannel | None] = [None] * e
        self.step_index = np.zeros(e, dtype=np.int64)
        self.det_loss = np.zeros(e)
        self.cls_loss = np.zeros(e)
        self.carry = np.zeros((e, self.num_links))
        """Part of a cell already sent per link, carried to the next step (carry_partial_cells)."""
        self.initial_gain = torch.zeros(e, m, *cells)
        self.last_head: HeadOutput | None = None
        self._value: np.ndarray | None = None  # v_m^t cache, cleared whenever the state moves

    # -- loading periods ---------------------------------------------------------------
    @torch.no_grad()
    def start(
        self,
        env_ids: Sequence[int],
        channels: Sequence[PeriodChannel],
        encoded: EncodedBatch,
        gt_boxes: Sequence[np.ndarray],
    ) -> None:
        """Load one period into each of ``env_ids`` (``encoded`` has one row per env id)."""
        ids = torch.as_tensor(list(env_ids), dtype=torch.long)
        for row, env in enumerate(env_ids):
            link_mask = channels[row].link_mask
            if not np.array_equal(link_mask, encoded.cav_mask[row].numpy()):
                raise ValueError(
                    f"env {env}: channel link mask {link_mask.tolist()} differs from the CAVs "
                    f"present {encoded.cav_mask[row].tolist()}; links and CAV slots must agree"
                )
            self.channels[env] = channels[row]
            self.gt_boxes[env] = np.asarray(gt_boxes[row], dtype=np.float64).reshape(-1, 5)
        self.rsu_features[ids] = encoded.rsu_features
        self.cav_features[ids] = encoded.cav_features
        self.cav_mask[ids] = encoded.cav_mask
        batch, cavs = encoded.cav_mask.shape
        cav_conf = self.detector.confidence(encoded.cav_features.flatten(0, 1)).view(
            batch, cavs, *self.rsu_confidence.shape[-2:]
        )
        sent = self.selection.sent.clone()
        sent[ids] = False
        confidence = self.selection.cav_confidence.clone()
        confidence[ids] = cav_conf
        self.selection = SelectionState(
            cav_confidence=confidence, sent=sent, cav_mask=self.cav_mask.clone()
        )
        head = self.detector.heads(encoded.rsu_features)
        rsu_confidence = self.detector.confidence_from(head)
        self.rsu_confidence[ids] = rsu_confidence
        targets = encode_targets(
            [self.gt_boxes[e] for e in env_ids], self.config.perception, self.config.features
        )
        for field, value in zip(self.targets, targets, strict=True):
            field[ids] = value
        parts = detection_loss(head, targets, self.config.perception)
        self.det_loss[list(env_ids)] = parts.total.numpy()
        self.cls_loss[list(env_ids)] = parts.cls.numpy()
        masked = SelectionState(cav_conf, torch.zeros_like(sent[ids]), encoded.cav_mask)
        self.initial_gain[ids] = gain_map(masked.cav_confidence_masked, request_map(rsu_confidence))
        self.step_index[list(env_ids)] = 0
        self.carry[list(env_ids)] = 0.0
        self._value = None

    # -- what the allocators see -------------------------------------------------------
    @torch.no_grad()
    def remaining_value(self) -> np.ndarray:
        """v_m^t (Eq. 19) of every environment at its current step. Shape [E, M]."""
        if self._value is None:
            gain = gain_map(self.selection.cav_confidence_masked, request_map(self.rsu_confidence))
            self._value = gain.sum(dim=(-2, -1)).numpy().astype(np.float64)
        return self._value

    def contexts(self) -> list[AllocationContext]:
        value = self.remaining_value()
        contexts = []
        for env in range(self.num_envs):
            channel = self.channels[env]
            if channel is None:
                raise RuntimeError(f"env {env} has no period loaded; call start() first")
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
                )
            )
        return contexts

    # -- one decision step -----------------------------------------------------------
    @torch.no_grad()
    def step(self, rb_index: np.ndarray, power_index: np.ndarray) -> StepResult:
        """Apply one allocation per environment ([E, M] each) and advance every env one step."""
        rb_index = np.asarray(rb_index, dtype=np.int64)
        power_index = np.asarray(power_index, dtype=np.int64)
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
        )  # [E, Ts, M]
        features = self.config.features
        capacity = features_per_step(
            rates,
            self.config.timing.substep_s,
            features.values_per_cell,
            features.bits_per_value,
            axis=1,
        )
        if features.carry_partial_cells:
            capacity = capacity + self.carry
            self.carry = capacity - np.floor(capacity)
        budget = torch.from_numpy(np.floor(capacity))
        out = selection_step(self.selection, budget, self.rsu_confidence)
        self.selection = out.next_state
        fused = self.detector.fuse(
            self.rsu_features, self.cav_features, self.selection.sent, self.cav_mask
        )
        head = self.detector.heads(fused)
        self.last_head = head
        self.rsu_confidence = self.detector.confidence_from(head)
        parts = detection_loss(head, self.targets, self.config.perception)
        loss = parts.total.numpy()
        self.cls_loss = parts.cls.numpy()
        drop = self.det_loss - loss
        self.det_loss = loss
        rate_mbps = rates.sum(axis=-1).mean(axis=-1) / 1e6
        reward_cfg = self.config.reward
        reward = reward_cfg.lambda_rate * rate_mbps + reward_cfg.lambda_det * drop
        self.step_index += 1
        self._value = None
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

    # -- outcomes -----------------------------------------------------------------------
    def detections(self) -> list[np.ndarray]:
        """Detections of the current fused map per environment ([N, 6], RSU frame)."""
        if self.last_head is None:
            with torch.no_grad():
                self.last_head = self.detector.heads(self.rsu_features)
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
    mask = context.link_mask
    alpha = np.where(
        mask, (context.large_scale_gain_db - ALPHA_CENTRE_DB) / ALPHA_SCALE_DB, PADDED_ALPHA
    )
    alpha_lin = 10 ** (np.where(mask, context.large_scale_gain_db, 0.0) / 10)
    fading = np.where(
        mask[:, None],
        10 * np.log10(np.maximum(context.gain_lin / alpha_lin[:, None], 1e-12)) / FADING_SCALE_DB,
        0.0,
    )
    value = np.where(mask, context.remaining_value / value_scale, 0.0)
    return np.concatenate(
        [
            alpha,
            fading.ravel(),
            value,
            mask.astype(np.float64),
            [context.step_index / context.num_steps],
        ]
    ).astype(np.float32)
