"""Invariants of the glue between the layers, each recomputed independently of the code under
test: the observation layout, cells sent against the link's capacity, NMS in ``detect``, the
confidence's reduction over anchors, the wanted-cells count, and Table I/II defaults."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import torch
from link_by_hand import efficiency_by_hand

from racooper_sumo.config import SimConfig
from racooper_sumo.perception.model import ANCHOR_YAWS_RAD, REG_DIM, BevDetector, HeadOutput
from racooper_sumo.perception.postprocess import detect
from racooper_sumo.phy.units import dbm_to_w
from racooper_sumo.rl.allocators import AllocationContext
from racooper_sumo.rl.env import BatchedRACooperEnv, RACooperEnv
from racooper_sumo.rl.policies import context_observation


@pytest.fixture
def env(quick_config, tiny_recording, untrained_detector_path):
    environment = RACooperEnv(
        quick_config, source=tiny_recording, detector_path=untrained_detector_path
    )
    yield environment
    environment.close()


def test_observation_layout_by_hand_from_its_context():
    alpha_db = np.array([-60.0, -90.0, -75.0])
    fading = np.array([[2.0, 0.5], [1.0, 0.1], [3.0, 3.0]])
    gain_lin = 10 ** (alpha_db[:, None] / 10) * fading
    mask = np.array([True, True, False])
    context = AllocationContext(
        gain_lin=gain_lin,
        large_scale_gain_db=alpha_db,
        remaining_value=np.array([25.0, 100.0, 7.0]),
        link_mask=mask,
        power_levels_w=dbm_to_w(np.array([23.0, 10.5, -100.0])),
        noise_w=1e-14,
        rb_bandwidth_hz=1.5e6,
        step_index=10,
        num_steps=40,
    )
    expected = [
        (-60 + 75) / 15, (-90 + 75) / 15, -1.0,  # alpha_m; a padded link reads -1
        math.log10(2.0), math.log10(0.5),  # 10 log10 |h|^2 / 10, link-major
        math.log10(1.0), math.log10(0.1),
        0.0, 0.0,  # padded link: no fading
        25 / 50, 100 / 50, 0.0,  # v_m / 50
        1.0, 1.0, 0.0,  # mask
        10 / 40,  # t / T
    ]  # fmt: skip
    np.testing.assert_allclose(context_observation(context), expected, rtol=1e-6, atol=1e-6)


def test_batched_env_observations_are_each_envs_context_observation(
    quick_config, tiny_recording, untrained_detector_path
):
    """The env builds all its envs' observations at once: each row, number for number, is
    the observation of that env's own context (its step, CSI, value and links), at every
    step, across an autoreset."""
    env = BatchedRACooperEnv(
        3, quick_config, source=tiny_recording, detector_path=untrained_detector_path
    )
    obs, _ = env.reset(seed=4)
    rng = np.random.default_rng(2)
    nvec = env.single_action_space.nvec
    for step in range(quick_config.timing.steps_per_period + 3):
        by_context = np.stack([context_observation(c) for c in env.periods.contexts()])
        np.testing.assert_array_equal(obs, by_context, err_msg=f"step {step}")
        obs, *_ = env.step(rng.integers(0, nvec, size=(3, len(nvec))))
    env.close()


def _rates_by_hand(gain_lin, rbs, powers_w, noise_w, rb_hz):
    """Eq. (11)-(12) link by link under the default link abstraction; gain_lin [M, K]."""
    rates = np.zeros(len(rbs))
    for m, (k, p) in enumerate(zip(rbs, powers_w, strict=True)):
        interference = sum(
            powers_w[j] * gain_lin[j, k] for j in range(len(rbs)) if j != m and rbs[j] == k
        )
        rates[m] = rb_hz * efficiency_by_hand(p * gain_lin[m, k] / (interference + noise_w))
    return rates


def test_cells_sent_follow_the_links_capacity_over_an_episode(env, quick_config):
    """Cumulative cells sent = floor(cumulative bits / bits of a cell) (partial cells carry
    over), recomputed from the period's own gains with rates written out by hand."""
    features, channel = quick_config.features, quick_config.channel
    bits_per_cell = features.channels * features.positions_per_cell * features.bits_per_value
    assert bits_per_cell == 128 * 4 * 32  # 2 x 2 positions of the 1 m map, 128 float32 each
    substep_s = quick_config.timing.substep_ms / 1e3
    powers_w = dbm_to_w(np.array(channel.power_levels_dbm))
    noise_w = float(dbm_to_w(channel.noise_dbm))
    env.reset(seed=2)
    batched = env._batched
    period = batched.periods.channels[0]
    mask = period.link_mask
    rbs, power_index = np.array([0, 1, 0, 1]), np.array([0, 0, 1, 0])
    action = np.concatenate([rbs, power_index])
    bits = np.zeros(len(rbs))
    sent = np.zeros(len(rbs))
    num_cells = features.grid_cells_x * features.grid_cells_y
    for step in range(quick_config.timing.steps_per_period):
        result = batched.apply(action[None])
        active_rbs = np.where(mask, rbs, -1)
        for substep in range(quick_config.timing.substeps_per_step):
            gains = period.gain_lin[step, substep]
            rates = _rates_by_hand(
                gains, active_rbs, np.where(mask, powers_w[power_index], 0.0), noise_w,
                channel.bandwidth_hz / channel.num_rbs,
            )  # fmt: skip
            bits += np.where(mask, rates, 0.0) * substep_s
        sent += result.cells_sent[0]
        expected = np.minimum(np.floor(bits / bits_per_cell * (1 + 1e-12)), num_cells)
        np.testing.assert_array_equal(sent, np.where(mask, expected, 0.0), err_msg=f"step {step}")
        if result.terminated[0] or result.truncated[0]:
            break
    assert sent.sum() > 0


def _head(num_anchors: int, logits: dict[tuple[int, int, int], float], cells: int = 32):
    cls = torch.full((1, num_anchors, cells, cells), -20.0)
    for (anchor, x, y), value in logits.items():
        cls[0, anchor, x, y] = value
    reg = torch.zeros(1, num_anchors, REG_DIM, cells, cells)
    dir_logits = torch.zeros(1, num_anchors, 2, cells, cells)
    return HeadOutput(cls, reg, dir_logits)


def test_detect_suppresses_overlapping_boxes_and_keeps_separate_ones():
    perception = SimConfig().perception
    assert len(ANCHOR_YAWS_RAD) == 2  # the two anchors of a cell: 0 and 90 degrees
    # Both anchors of one cell: the same centre, 4.5 x 1.8 m crossing at right angles, IoU
    # 1.8^2 / (2 * 4.5 * 1.8 - 1.8^2) = 0.25 > the NMS threshold 0.1: only the higher stays.
    overlap = detect(_head(2, {(0, 16, 16): 3.0, (1, 16, 16): 2.0}), perception)[0]
    assert len(overlap) == 1
    assert overlap[0, 5] == pytest.approx(1 / (1 + math.exp(-3.0)))
    assert overlap[0, 4] == pytest.approx(ANCHOR_YAWS_RAD[0])
    # Far apart: both kept, highest score first.
    apart = detect(_head(2, {(0, 4, 4): 2.0, (0, 28, 28): 3.0}), perception)[0]
    assert len(apart) == 2 and apart[0, 5] > apart[1, 5]
    # Below the score threshold (sigmoid(-2) = 0.12 < 0.3): dropped.
    assert len(detect(_head(2, {(0, 4, 4): -2.0}), perception)[0]) == 0


def test_confidence_is_the_max_over_anchors_of_the_sigmoid():
    rng = np.random.default_rng(0)
    logits = rng.normal(size=(2, 2, 4, 4)) * 3
    head = HeadOutput(
        torch.tensor(logits, dtype=torch.float32),
        torch.zeros(2, 2, REG_DIM, 4, 4),
        torch.zeros(2, 2, 2, 4, 4),
    )
    expected = np.max(1 / (1 + np.exp(-logits)), axis=1)
    np.testing.assert_allclose(BevDetector.confidence_from(head).numpy(), expected, rtol=1e-6)


def test_wanted_and_delivered_cells_are_counted_by_hand(env):
    env.reset(seed=1)
    periods = env._batched.periods
    rng = np.random.default_rng(4)
    shape = periods.initial_gain.shape
    gain = rng.uniform(0, 0.2, size=shape)
    gain[0, 0, 0, :5] = 0.1  # exactly at the threshold: wanted
    sent = rng.uniform(size=shape) < 0.3
    periods.initial_gain = torch.tensor(gain, dtype=torch.float32)
    periods.selection = dataclasses.replace(periods.selection, sent=torch.tensor(sent))
    wanted, delivered = periods.wanted_delivered(0.1)
    gain32 = gain.astype(np.float32)
    wanted_by_hand = sum(
        1 for index in np.ndindex(shape[1:]) if gain32[(0, *index)] >= np.float32(0.1)
    )
    delivered_by_hand = sum(
        1
        for index in np.ndindex(shape[1:])
        if gain32[(0, *index)] >= np.float32(0.1) and sent[(0, *index)]
    )
    assert wanted[0] == wanted_by_hand and delivered[0] == delivered_by_hand
    assert 0 < delivered_by_hand < wanted_by_hand


def test_table_one_and_two_defaults_are_pinned():
    config = SimConfig()
    channel, traffic, timing = config.channel, config.traffic, config.timing
    assert channel.shadowing_std_db == 8.0
    assert channel.shadowing_decorrelation_m == 50.0
    assert channel.vehicle_height_m == 1.5
    assert channel.rsu_antenna_gain_dbi == 8.0 and channel.rsu_noise_figure_db == 5.0
    assert channel.vehicle_antenna_gain_dbi == 3.0 and channel.vehicle_noise_figure_db == 9.0
    assert channel.bandwidth_hz == 3e6 and channel.fading_mode == "doppler"
    assert channel.noise_power_dbm == -114.0 and not channel.noise_from_psd
    assert traffic.cav_range_m == 100.0
    assert traffic.max_speed_kmh == 25.0 and traffic.density_veh_per_h == 600.0
    assert (timing.period_ms, timing.step_ms, timing.substep_ms) == (200, 5, 1)
    assert (config.reward.lambda_rate, config.reward.lambda_det) == (0.025, 20.0)
    perception = config.perception
    # The regime map's choice (docs/results.md): +-64 m in 2 m cells, NR's CQI table.
    assert perception.grid_half_extent_m == 64.0 and perception.fusion == "max"
    assert channel.rate_model == "nr_cqi" and channel.cqi_table == "256qam"
    assert (perception.focal_alpha, perception.focal_gamma) == (0.25, 2.0)
    assert (perception.lidar_beams, perception.lidar_range_m) == (32, 70.0)
    assert (config.features.grid_cells_x, config.features.grid_cells_y) == (64, 64)
