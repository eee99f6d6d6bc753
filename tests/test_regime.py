"""The delivery regime: what a cell costs is what is fused, the CAV rule, sparse value, the
incremental fusion, quantisation and the oracle's choice, each against an independent
computation."""

import copy
import dataclasses

import numpy as np
import pytest
import torch
from grid32 import config_32m
from test_mobility import make_snapshot  # the snapshot builder of the mobility tests

from racooper_sumo.config import ConfigError, TrafficConfig, with_overrides
from racooper_sumo.mobility import CavSlots, connected_share_draw
from racooper_sumo.perception.detector import EncodedBatch, load_detector
from racooper_sumo.perception.loss import detection_loss
from racooper_sumo.perception.model import BevDetector
from racooper_sumo.perception.quantise import quantise
from racooper_sumo.perception.selection import (
    max_fusion,
    scatter_max_cells,
    sparse_confidence,
    top_budget_masks,
)
from racooper_sumo.phy.features import features_per_step
from racooper_sumo.rl.allocators import AllocationContext, OracleAllocator, joint_actions
from racooper_sumo.rl.period import CollaborativePeriods, PeriodChannel

ATOL = 1e-5


# --- what a cell costs ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def detector():
    torch.manual_seed(0)
    config = config_32m()
    return BevDetector(config.perception, config.features).eval()


def test_bits_charged_for_a_cell_are_the_bits_of_the_block_fused_for_it(detector):
    config = config_32m()
    features = config.features
    voxels = torch.rand(1, config.perception.voxels_z, 128, 128) > 0.9
    with torch.no_grad():
        fine = detector.encoder(voxels.float())[0]  # [C, 64, 64], the fused resolution
        cells = detector.encode(voxels)[0]  # [C s^2, 32, 32], what selection sends
    side = fine.shape[-1] // features.grid_cells_x
    h, w = 5, 17
    block = fine[:, side * h : side * (h + 1), side * w : side * (w + 1)]
    # The cell's values are exactly its block of the fine map, nothing more, nothing less.
    assert torch.equal(torch.sort(cells[:, h, w]).values, torch.sort(block.flatten()).values)
    fused_bits = block.numel() * features.bits_per_value
    assert features.bits_per_cell == fused_bits == cells[:, h, w].numel() * 32
    # Eq. (13) charges that many bits: a rate of bits_per_cell per second for 1 s is one cell.
    one_cell = features_per_step(
        np.array([fused_bits * 1e3]), 1e-3, features.values_per_cell, features.bits_per_value
    )
    assert one_cell == pytest.approx(1.0)


def test_fusion_reads_every_value_of_a_received_cell(detector):
    config = config_32m()
    c = config.features.values_per_cell
    rsu = torch.zeros(1, c, 32, 32)
    cav = torch.zeros(1, 1, c, 32, 32)
    sent = torch.zeros(1, 1, 32, 32, dtype=torch.bool)
    sent[0, 0, 3, 4] = True
    for value_index in (0, c // 2, c - 1):  # any of the cell's values reaches the fused map
        probe = cav.clone()
        probe[0, 0, value_index, 3, 4] = 1.0
        fused = max_fusion(rsu, probe, sent)
        assert fused[0, value_index, 3, 4] == 1.0


def test_reduce_cells_equals_the_map_reduction(detector):
    gen = torch.Generator().manual_seed(1)
    features = torch.rand(2, config_32m().features.values_per_cell, 32, 32, generator=gen)
    with torch.no_grad():
        full = detector.reduce(features)
        cells = detector.reduce_cells(features.permute(0, 2, 3, 1).reshape(-1, features.shape[1]))
    assert torch.allclose(full.permute(0, 2, 3, 1).reshape(-1, full.shape[1]), cells, atol=ATOL)


def test_scatter_max_cells_equals_max_fusion_step_by_step():
    gen = torch.Generator().manual_seed(2)
    e, m, c, h, w = 3, 4, 6, 5, 7
    rsu = torch.randn(e, c, h, w, generator=gen)
    cav = torch.randn(e, m, c, h, w, generator=gen)
    fused = rsu.permute(0, 2, 3, 1).contiguous()
    sent = torch.zeros(e, m, h, w, dtype=torch.bool)
    for _ in range(4):
        new = (torch.rand(e, m, h, w, generator=gen) < 0.2) & ~sent
        new[0, :, 1, 1] = True  # two CAVs sending one cell in the same step
        new &= ~sent
        changed = scatter_max_cells(fused, cav.permute(0, 1, 3, 4, 2).contiguous(), new)
        sent |= new
        reference = max_fusion(rsu, cav, sent)
        assert torch.allclose(fused.permute(0, 3, 1, 2), reference)
        touched = new.any(dim=1).flatten().nonzero().flatten()
        assert torch.equal(changed, touched)


# --- quantisation ------------------------------------------------------------------------------


def test_quantise_16_and_8_bits_within_half_a_level():
    gen = torch.Generator().manual_seed(3)
    x = torch.rand(2, 3, 8, 8, generator=gen) * 5.0
    assert torch.equal(quantise(x, 32), x)
    half = quantise(x, 16)
    assert torch.allclose(half, x, rtol=2**-11)  # float16: 11 significant bits
    q8 = quantise(x, 8)
    scale = x.amax(dim=(-2, -1), keepdim=True) / 255
    assert (q8 - x).abs().le(scale / 2 + 1e-6).all()
    assert torch.unique(torch.round(q8 / scale)).numel() <= 256
    # 8 bits: 256 levels k * max / 255, k = 0..255, the map's max itself among them.
    steps = (q8 / scale).double()
    assert torch.allclose(steps, torch.round(steps), atol=1e-4)
    assert torch.equal(q8.amax(dim=(-2, -1)), x.amax(dim=(-2, -1)))
    ramp = torch.linspace(0.0, 1.0, 1021).reshape(1, 1, 1, -1)
    assert torch.unique(quantise(ramp, 8)).numel() == 256
    with pytest.raises(ValueError, match="bits_per_value"):
        quantise(x, 12)
    with pytest.raises(ConfigError, match="features.bits_per_value"):
        with_overrides(config_32m(), {"features": {"bits_per_value": 12}})


# --- sparse confidence and what is sent ---------------------------------------------------------


def test_sparse_confidence_and_zero_gain_cells_are_never_sent():
    conf = torch.tensor([[[[0.02, 0.5], [0.09, 0.1]]]])
    sparse = sparse_confidence(conf, 0.1)
    assert torch.equal(sparse, torch.tensor([[[[0.0, 0.5], [0.0, 0.1]]]]))
    sent = torch.zeros_like(sparse, dtype=torch.bool)
    mask = top_budget_masks(sparse, torch.tensor([[10.0]]), sent)
    assert mask.sum() == 2  # budget for 10, but only the two marked cells go
    assert mask[0, 0, 0, 1] and mask[0, 0, 1, 1]


# --- the CAV rule ------------------------------------------------------------------------------


def test_connected_draw_is_fixed_per_vehicle_and_near_the_penetration():
    ids = np.array([f"veh{i}" for i in range(4000)])
    draws = connected_share_draw(ids, seed=7)
    assert np.array_equal(draws, connected_share_draw(ids[::-1], seed=7)[::-1])
    assert not np.array_equal(draws, connected_share_draw(ids, seed=8))
    # A uniform draw: the share below 0.15 is 0.15 within 4 binomial standard deviations.
    share = np.mean(draws < 0.15)
    assert abs(share - 0.15) < 4 * np.sqrt(0.15 * 0.85 / len(ids))


def test_cav_slots_keep_their_vehicle_while_in_range_and_refill_by_draw():
    seed = 3
    ids = [f"v{i}" for i in range(12)]
    draws = dict(zip(ids, connected_share_draw(np.array(ids), seed), strict=True))
    penetration = sorted(draws.values())[6]  # exactly 6 vehicles connected
    connected = sorted((v for v in ids if draws[v] < penetration), key=lambda v: draws[v])
    slots = CavSlots(num_slots=4, range_m=100.0, penetration=penetration, seed=seed)
    xy = {v: (10.0 * (i + 1), 0.0) for i, v in enumerate(ids)}  # all within 100 m but v9+
    xy.update({"v9": (150.0, 0.0), "v10": (0.0, 160.0), "v11": (0.0, -170.0)})

    def update():
        return slots.update(make_snapshot(list(xy), list(xy.values())), (0.0, 0.0))

    first = update()
    in_range = [v for v in connected if np.hypot(*xy[v]) <= 100.0]
    expected = (in_range + [""] * 4)[:4]  # filled in the order of the draw, not of distance
    assert first.ids.tolist() == expected
    assert first.mask.tolist() == [v != "" for v in expected]
    assert all(first.indices[k] == list(xy).index(v) for k, v in enumerate(expected) if v)
    # The vehicle in slot 1 drives out of range; the others stay in their slots.
    leaver = expected[1]
    xy[leaver] = (0.0, 300.0)
    second = update()
    for k, v in enumerate(expected):
        if v and v != leaver:
            assert second.ids[k] == v
    waiting = [v for v in in_range if v not in expected]
    assert second.ids[1] == (waiting[0] if waiting else "")
    # Order of the snapshot's vehicles does not matter.
    shuffled = slots.update(make_snapshot(list(xy)[::-1], list(xy.values())[::-1]), (0.0, 0.0))
    assert shuffled.ids.tolist() == second.ids.tolist()


def test_cav_slots_pad_when_nobody_is_connected_and_refuse_bad_values():
    slots = CavSlots(num_slots=3, range_m=50.0, penetration=1e-9, seed=0)
    selection = slots.update(make_snapshot(["a", "b"], [(1.0, 1.0), (2.0, 2.0)]), (0.0, 0.0))
    assert selection.mask.tolist() == [False] * 3 and selection.indices.tolist() == [-1] * 3
    with pytest.raises(ValueError, match="penetration"):
        CavSlots(num_slots=3, range_m=50.0, penetration=0.0, seed=0)
    with pytest.raises(ConfigError, match="traffic.cav_penetration"):
        TrafficConfig(cav_penetration=1.5)
    with pytest.raises(ConfigError, match="traffic.cav_rule"):
        TrafficConfig(cav_rule="closest")
    with pytest.raises(ConfigError, match="perception.head_channels"):
        with_overrides(config_32m(), {"perception": {"head_channels": 0}})
    with pytest.raises(ConfigError, match="perception.sparse_confidence_threshold"):
        with_overrides(config_32m(), {"perception": {"sparse_confidence_threshold": 1.0}})


def test_warmup_lengthens_below_the_reference_speed():
    assert TrafficConfig().effective_warmup_s == TrafficConfig().warmup_s == 450.0
    assert TrafficConfig(max_speed_kmh=40.0).effective_warmup_s == 450.0
    assert TrafficConfig(max_speed_kmh=6.25).effective_warmup_s == pytest.approx(900.0)


# --- the incremental period and the oracle ----------------------------------------------------


def _tiny_periods(detector, num_envs: int, seed: int = 0, overrides: dict | None = None):
    config = config_32m()
    # Expensive cells (a few per step) so that choices matter within the test.
    config = with_overrides(config, {"features": {"bits_per_value": 32}, **(overrides or {})})
    rng = np.random.default_rng(seed)
    m, k, t, ts = 4, 2, config.timing.steps_per_period, config.timing.substeps_per_step
    gain = 10 ** (rng.uniform(-9, -6, size=(t, ts, m, k)))
    channel = PeriodChannel(
        csi_gain_lin=gain[:, 0].copy(), gain_lin=gain, large_scale_gain_db=np.full(m, -80.0),
        fading_power=np.ones((t, m, k)), link_mask=np.ones(m, dtype=bool),
    )  # fmt: skip
    power_w = 10 ** ((np.array(config.channel.power_levels_dbm) - 30) / 10)
    noise_w = 10 ** ((config.channel.noise_dbm - 30) / 10)
    periods = CollaborativePeriods(config, detector, num_envs, power_w, noise_w)
    gen = torch.Generator().manual_seed(seed)
    c = config.features.values_per_cell
    encoded = EncodedBatch(
        torch.rand(1, c, 32, 32, generator=gen).expand(num_envs, -1, -1, -1).clone(),
        torch.rand(1, m, c, 32, 32, generator=gen).expand(num_envs, -1, -1, -1, -1).clone(),
        torch.ones(num_envs, m, dtype=torch.bool),
    )
    boxes = np.array([[3.0, 4.0, 4.5, 1.8, 0.1], [-10.0, 7.0, 4.5, 1.8, 1.5]])
    periods.start(range(num_envs), [channel] * num_envs, encoded, [boxes] * num_envs)
    return periods, encoded


def test_incremental_period_equals_dense_fusion_and_heads():
    """The shipped detector: a fresh one marks no cell worth sending, so nothing would move."""
    config = config_32m()
    detector = load_detector(None, config.perception, config.features)
    periods, encoded = _tiny_periods(detector, num_envs=2)
    start = periods.det_loss.copy()
    rng = np.random.default_rng(4)
    for _ in range(3):
        rb = rng.integers(0, 2, size=(2, 4))
        power = rng.integers(0, 3, size=(2, 4))
        periods.step(rb, power)
        with torch.no_grad():
            dense = detector.heads(
                max_fusion(
                    encoded.rsu_features, encoded.cav_features, periods.selection.sent,
                    periods.cav_mask,
                )
            )  # fmt: skip
        head = periods.last_head
        assert torch.allclose(head.cls_logits, dense.cls_logits, atol=1e-4)
        assert torch.allclose(head.reg, dense.reg, atol=1e-4)
        assert torch.allclose(head.dir_logits, dense.dir_logits, atol=1e-4)
        assert torch.allclose(periods.rsu_confidence, detector.confidence_from(dense), atol=1e-5)
        parts = detection_loss(dense, periods.targets, periods.config.perception)
        np.testing.assert_allclose(periods.det_loss, parts.total.numpy(), rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(periods.cls_loss, parts.cls.numpy(), rtol=1e-5, atol=1e-6)
    assert np.abs(periods.det_loss - start).min() > 1e-4  # every env's steps moved its loss


def _with_trained_norms(detector):
    """A copy of ``detector`` whose trunk batch norms carry statistics and affine parameters
    far from a fresh one's (mean 0, variance 1, gamma 1, beta 0), as training leaves them."""
    trained = copy.deepcopy(detector)
    gen = torch.Generator().manual_seed(11)
    with torch.no_grad():
        for block in trained.trunk:
            norm = block[1]
            n = norm.num_features
            norm.running_mean.copy_(torch.randn(n, generator=gen))
            norm.running_var.copy_(0.2 + 3 * torch.rand(n, generator=gen))
            norm.weight.copy_(0.2 + 2 * torch.rand(n, generator=gen))
            norm.bias.copy_(torch.randn(n, generator=gen))
    return trained.eval()


@pytest.mark.parametrize("norms", ["fresh", "trained"])
def test_incremental_heads_equal_the_dense_heads_cell_by_cell(detector, norms):
    """IncrementalHeads after scattered cell updates (edges and corners included) equals the
    detector's heads on the whole updated map; maps not updated keep their outputs. With
    trained batch-norm statistics too, so the folding must use all four of them."""
    from racooper_sumo.perception.model import IncrementalHeads

    if norms == "trained":
        detector = _with_trained_norms(detector)

    gen = torch.Generator().manual_seed(3)
    channels = detector.perception.head_channels
    reduced = torch.rand(3, channels, 32, 32, generator=gen)
    heads = IncrementalHeads(detector, 3, 32, 32)
    heads.reset(torch.arange(3), reduced)
    before = heads.outputs[1].clone()
    for rows, cols in (([0, 31, 5], [0, 31, 6]), ([15, 16, 0], [1, 30, 31])):
        maps = torch.tensor([0, 2, 2])
        row, col = torch.tensor(rows), torch.tensor(cols)
        values = torch.rand(3, channels, generator=gen)
        reduced[maps, :, row, col] = values
        changed = heads.update((maps * 32 + row) * 32 + col, values)
        assert changed.tolist() == [0, 2]
        with torch.no_grad():
            dense = detector.heads_on_reduced(reduced)
        got = heads.head_output()
        for name in ("cls_logits", "reg", "dir_logits"):
            assert torch.allclose(getattr(got, name), getattr(dense, name), atol=1e-4), name
    assert torch.equal(heads.outputs[1], before)


def test_det_loss_after_predicts_the_step_it_looks_ahead_to(detector):
    periods, _ = _tiny_periods(detector, num_envs=1)
    periods.step(np.zeros((1, 4), dtype=np.int64), np.zeros((1, 4), dtype=np.int64))
    rb_all, power_all = joint_actions(4, 2, 3)
    predicted = periods.det_loss_after(0, rb_all, power_all)
    assert np.isfinite(predicted).sum() >= 1
    evaluated = np.flatnonzero(np.isfinite(predicted))
    for action in evaluated[:: max(1, len(evaluated) // 4)][:4]:
        trial = copy.deepcopy(periods)
        result = trial.step(rb_all[action][None], power_all[action][None])
        assert result.det_loss[0] == pytest.approx(predicted[action], rel=1e-4, abs=1e-5)


def test_det_loss_after_on_the_changed_cells_equals_the_dense_heads():
    """The look-ahead recomputes only what each candidate's cells reach; the dense path
    (every candidate's whole map through the heads) must give the same loss to every action.
    The shipped detector: its confidences make cells worth sending, so the actions differ."""
    config = config_32m()
    periods, encoded = _tiny_periods(load_detector(None, config.perception, config.features), 2)
    rb_all, power_all = joint_actions(4, 2, 3)
    for _ in range(3):
        periods.step(np.zeros((2, 4), dtype=np.int64), np.zeros((2, 4), dtype=np.int64))
        sparse = periods.det_loss_after(1, rb_all, power_all)
        dense_periods = copy.deepcopy(periods)
        dense_periods.incremental = None  # the whole maps through the dense heads, from F_0
        dense_periods.rsu_features = encoded.rsu_features
        dense = dense_periods.det_loss_after(1, rb_all, power_all)
        assert np.array_equal(np.isfinite(sparse), np.isfinite(dense))
        finite = np.isfinite(dense)
        assert finite.sum() >= 2
        np.testing.assert_allclose(sparse[finite], dense[finite], rtol=1e-5, atol=1e-6)
        assert len(np.unique(np.round(dense[finite], 6))) >= 2  # the actions differ


def test_oracle_takes_the_lowest_loss_and_breaks_ties_by_rate():
    gain = np.array([[1e-7, 1e-9], [1e-8, 1e-7]])
    rb, power = joint_actions(2, 2, 3)

    def context(loss_of):
        return AllocationContext(
            gain_lin=gain, large_scale_gain_db=np.array([-70.0, -80.0]),
            remaining_value=np.ones(2), link_mask=np.ones(2, dtype=bool),
            power_levels_w=np.array([0.2, 0.011, 1e-13]), noise_w=4e-15,
            rb_bandwidth_hz=1.5e6, det_loss_after=loss_of,
        )  # fmt: skip

    target = 17
    loss = np.full(len(rb), 2.0)
    loss[target] = 1.0
    choice = OracleAllocator().allocate(context(lambda r, p: loss))
    assert choice.rb_index.tolist() == rb[target].tolist()
    assert choice.power_index.tolist() == power[target].tolist()
    # Every loss equal: the highest sum rate, i.e. Max Rate's choice.
    flat = OracleAllocator().allocate(context(lambda r, p: np.ones(len(r))))
    from racooper_sumo.rl.allocators import MaxRateAllocator

    best = MaxRateAllocator().allocate(context(None))
    assert flat.rb_index.tolist() == best.rb_index.tolist()
    assert flat.power_index.tolist() == best.power_index.tolist()
    with pytest.raises(ValueError, match="look-ahead"):
        OracleAllocator().allocate(context(None))


def test_configured_cell_size_must_fit_the_encoder():
    with pytest.raises(ValueError, match="positions_per_cell"):
        config = config_32m()
        BevDetector(config.perception, dataclasses.replace(config.features, positions_per_cell=8))


def _quantise_8_by_hand(features: np.ndarray) -> np.ndarray:
    """8 bits a value: 256 levels k * max / 255 over each map channel's [0, max]."""
    scale = np.maximum(features.max(axis=(-2, -1), keepdims=True), 1e-12) / np.float32(255)
    return np.clip(np.round(features / scale), 0, 255).astype(np.float32) * scale


def test_the_period_fuses_the_features_as_quantised_for_their_bits(detector):
    """At Q = 8 bits the RSU fuses the CAVs' features as 8-bit values arrive, not the float32
    it encoded: its heads after a step equal the dense heads on the hand-quantised stack."""
    overrides = {
        "features": {"bits_per_value": 8},
        "perception": {"sparse_confidence_threshold": 0.0},  # the random detector: cells to send
    }
    periods, encoded = _tiny_periods(detector, 1, overrides=overrides)
    want = _quantise_8_by_hand(encoded.cav_features.numpy())
    assert not np.allclose(want, encoded.cav_features.numpy(), atol=1e-4)
    np.testing.assert_allclose(periods.cav_features.permute(0, 1, 4, 2, 3).numpy(), want, atol=1e-5)
    periods.step(np.array([[0, 1, 0, 1]]), np.zeros((1, 4), dtype=np.int64))
    assert periods.selection.sent.any()
    with torch.no_grad():
        dense = detector.heads(
            max_fusion(
                encoded.rsu_features, torch.from_numpy(want).float(), periods.selection.sent,
                periods.cav_mask,
            )
        )  # fmt: skip
    assert torch.allclose(periods.last_head.cls_logits, dense.cls_logits, atol=1e-4)
    assert torch.allclose(periods.last_head.reg, dense.reg, atol=1e-4)


def test_cav_slots_for_traffic_follow_its_rule():
    """``nearest`` fills the slots with the nearest vehicles in range whoever is connected;
    ``connected`` with connected ones only (none at a penetration of 1e-9)."""
    ids, xy = ["far", "near", "mid", "out"], [(40.0, 0.0), (5.0, 0.0), (0.0, 20.0), (300.0, 0.0)]
    snapshot = make_snapshot(ids, xy)
    traffic = TrafficConfig(cav_penetration=1e-9, cav_range_m=100.0)
    nearest = CavSlots.for_traffic(dataclasses.replace(traffic, cav_rule="nearest"), 3, 0)
    connected = CavSlots.for_traffic(traffic, 3, 0)
    picked = nearest.update(snapshot, (0.0, 0.0))
    assert sorted(picked.ids.tolist()) == ["far", "mid", "near"]
    assert connected.update(snapshot, (0.0, 0.0)).mask.tolist() == [False] * 3


def test_regime_paired_differences_are_a_minus_b_over_common_seeds():
    import pandas as pd
    from scipy import stats

    from racooper_sumo.regime import paired_differences

    methods = pd.DataFrame(
        {
            "method": ["max_rate"] * 3 + ["random"] * 4,
            "seed": [0, 1, 2, 0, 1, 2, 3],
            "ap50": [0.8, 0.6, 0.7, 0.5, 0.5, 0.6, 0.9],
            "ap70": [0.6, 0.4, 0.5, 0.4, 0.4, 0.4, 0.9],
            "det_loss": [1.0, 1.2, 1.1, 1.5, 1.4, 1.6, 0.1],
        }
    )
    row = paired_differences(methods, pairs=(("max_rate", "random"),)).iloc[0]
    diffs = np.array([0.3, 0.1, 0.1])  # seeds 0-2 only; seed 3 ran one method
    half = stats.t.ppf(0.975, 2) * diffs.std(ddof=1) / np.sqrt(3)
    assert (row["a"], row["b"], row["seeds"]) == ("max_rate", "random", 3)
    assert row["ap50"] == pytest.approx(diffs.mean())
    assert row["ap50_ci95"] == pytest.approx(half)
    assert row["ap70"] == pytest.approx(np.mean([0.2, 0.0, 0.1]))
    assert row["det_loss"] == pytest.approx(np.mean([-0.5, -0.2, -0.5]))
