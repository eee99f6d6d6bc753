"""Behaviours a user relies on that a mutation run once found untested, each checked against
an independent computation: the sparse start's quantisation, the set network's link count,
the boxes kept before NMS, the live ground truth's reach, the city's interference layout and
streams, the encoding store's key, the regime map's rule and city training's validation
seeds."""

import numpy as np
import pytest
import torch
from grid32 import config_32m

from racooper_sumo.config import with_overrides

# --- 1. a period started from sparse encodings fuses what the dense start fuses ---------------


def _start_both(bits: int):
    """The same frame (random features, the shipped detector) started dense (`start`) and
    sparse (`start_sparse` from `SparseEncoding.of`) at Q = ``bits``."""
    from racooper_sumo.perception.detector import EncodedBatch, load_detector
    from racooper_sumo.rl.period import CollaborativePeriods, PeriodChannel, SparseEncoding

    config = with_overrides(config_32m(), {"features": {"bits_per_value": bits}})
    detector = load_detector(None, config.perception, config.features)
    rng = np.random.default_rng(0)
    m, k, t, ts = 4, 2, config.timing.steps_per_period, config.timing.substeps_per_step
    gain = 10 ** (rng.uniform(-9, -6, size=(t, ts, m, k)))
    channel = PeriodChannel(
        csi_gain_lin=gain[:, 0].copy(), gain_lin=gain, large_scale_gain_db=np.full(m, -80.0),
        fading_power=np.ones((t, m, k)), link_mask=np.ones(m, dtype=bool),
    )  # fmt: skip
    power_w = 10 ** ((np.array(config.channel.power_levels_dbm) - 30) / 10)
    noise_w = 10 ** ((config.channel.noise_dbm - 30) / 10)
    gen = torch.Generator().manual_seed(0)
    c = config.features.values_per_cell
    # Values spread over decades so that Q = 16 and Q = 8 round them visibly.
    encoded = EncodedBatch(
        torch.rand(1, c, 32, 32, generator=gen),
        torch.rand(1, m, c, 32, 32, generator=gen) * 3.0 + 1e-3,
        torch.ones(1, m, dtype=torch.bool),
    )
    boxes = [np.array([[3.0, 4.0, 4.5, 1.8, 0.1], [-10.0, 7.0, 4.5, 1.8, 1.5]])]
    dense = CollaborativePeriods(config, detector, 1, power_w, noise_w)
    sparse = CollaborativePeriods(config, detector, 1, power_w, noise_w)
    dense.start([0], [channel], encoded, boxes)
    frame = SparseEncoding.of(detector, config, encoded)
    sparse.start_sparse([0], [channel], [frame], boxes)
    return config, encoded, frame, dense, sparse


@pytest.mark.parametrize("bits", [16, 8])
def test_sparse_start_fuses_the_quantised_features_the_dense_start_fuses(bits):
    """Q < 32 is charged for every cell sent, so what the RSU fuses is the quantised value
    (`perception.quantise`), whichever way the period was started: at each CAV's sendable
    cells the sparse start holds the features quantised as the dense start holds them, they
    differ from the raw float32 ones, and the two periods play the same rewards and losses."""
    from racooper_sumo.perception.quantise import quantise

    config, encoded, frame, dense, sparse = _start_both(bits)
    cav, row, col, _, _ = frame.cells()
    assert 0 < len(cav), "the shipped detector marks some cells sendable on these features"
    expected = quantise(encoded.cav_features, bits)[0].permute(0, 2, 3, 1)[cav, row, col]
    raw = encoded.cav_features[0].permute(0, 2, 3, 1)[cav, row, col]
    assert not torch.equal(expected, raw)  # Q < 32 changes the values
    assert torch.equal(dense.cav_features[0, cav, row, col], expected)
    torch.testing.assert_close(sparse.cav_features[0, cav, row, col], expected)
    rng = np.random.default_rng(4)
    for _ in range(4):
        rb = rng.integers(0, 2, size=(1, 4))
        power = rng.integers(0, 3, size=(1, 4))
        a, b = dense.step(rb, power), sparse.step(rb, power)
        np.testing.assert_array_equal(a.cells_sent, b.cells_sent)
        np.testing.assert_allclose(a.det_loss, b.det_loss, rtol=1e-5)
        np.testing.assert_allclose(a.reward, b.reward, rtol=1e-4, atol=1e-6)
    assert sparse.selection.sent.any()
    sent = sparse.selection.sent[0].any(dim=0)
    torch.testing.assert_close(sparse.fused_cells[0][sent], dense.fused_cells[0][sent])
