"""The stateful V2I channel: link budget, per-vehicle memory, padding, determinism."""

import numpy as np
import pytest
from scipy import special

from racooper_sumo.config import ChannelConfig
from racooper_sumo.phy.channel import V2IChannel

SUBSTEP_S = 1e-3
RSU_XY_M = np.array([10.0, -5.0])
EXACT_DB = 1e-9
# Table I link budget beyond path loss and shadowing: G_vehicle + G_rsu - NF_rsu [dB].
ANTENNA_BUDGET_DB = 3.0 + 8.0 - 5.0


def reference_pathloss_db(d_2d_m):
    return 128.1 + 37.6 * np.log10(np.sqrt(np.asarray(d_2d_m) ** 2 + 23.5**2) / 1000.0)


def snapshot(ids=("a", "b", "c", ""), x_m=(30.0, -40.0, 10.0, np.nan), speed_kmh=(10, 25, 0, 0)):
    """A period's CAV snapshot for M = 4 slots, the last padded by default."""
    mask = np.array([vehicle_id != "" for vehicle_id in ids])
    return dict(
        vehicle_ids=list(ids),
        x_m=np.array(x_m, dtype=float),
        y_m=np.where(mask, np.array([-5.0, 0.0, 60.0, np.nan]), np.nan),
        speed_mps=np.array(speed_kmh, dtype=float) / 3.6,
        rsu_xy_m=RSU_XY_M,
        link_mask=mask,
    )


def shadowing_db(channel, snap):
    """S recovered from alpha = -PL - S + budget (the test's own link budget)."""
    d_2d_m = np.hypot(snap["x_m"] - RSU_XY_M[0], snap["y_m"] - RSU_XY_M[1])
    return -(channel.large_scale_gain_db + reference_pathloss_db(d_2d_m) - ANTENNA_BUDGET_DB)


def make_channel(seed=0, **overrides):
    return V2IChannel(ChannelConfig(**overrides), SUBSTEP_S, np.random.default_rng(seed))


def test_large_scale_gain_is_the_link_budget_without_shadowing():
    channel = make_channel(shadowing_std_db=0.0)
    snap = snapshot()
    channel.begin_period(**snap)
    d_2d_m = np.hypot(snap["x_m"][:3] - RSU_XY_M[0], snap["y_m"][:3] - RSU_XY_M[1])
    expected_db = -reference_pathloss_db(d_2d_m) - 0.0 + 3.0 + 8.0 - 5.0
    np.testing.assert_allclose(channel.large_scale_gain_db[:3], expected_db, atol=EXACT_DB)
    np.testing.assert_allclose(
        channel.gain_lin[:3],
        10 ** (expected_db[:, None] / 10) * np.abs(channel.fading[:3]) ** 2,
        rtol=1e-12,
    )


def test_padded_links_have_exactly_zero_gain():
    channel = make_channel()
    channel.begin_period(**snapshot(ids=("a", "", "c", "")))
    assert channel.large_scale_gain_db[1] == -np.inf and channel.large_scale_gain_db[3] == -np.inf
    assert np.all(channel.gain_lin[[1, 3]] == 0.0)
    assert np.all(channel.fading[[1, 3]] == 0.0)
    gains = channel.advance(5)
    assert np.all(gains[:, [1, 3]] == 0.0)
    assert np.all(gains[:, [0, 2]] > 0.0)


def test_advance_shape_and_timing_convention():
    channel = make_channel(num_links=4, num_rbs=3)
    channel.begin_period(**snapshot())
    csi = channel.gain_lin
    gains = channel.advance(5)
    assert gains.shape == (5, 4, 3)
    # The allocator's CSI is the channel of the step's first sub-step.
    np.testing.assert_array_equal(gains[0], csi)
    assert not np.array_equal(channel.gain_lin[:2], gains[-1][:2])


def test_same_seed_gives_identical_sequences():
    runs = []
    for _ in range(2):
        channel = make_channel(seed=42)
        channel.begin_period(**snapshot())
        first = channel.advance(5)
        channel.begin_period(**snapshot(ids=("b", "d", "a", ""), x_m=(-38.0, 0.0, 33.0, np.nan)))
        runs.append((first, channel.large_scale_gain_db, channel.advance(5), channel.fading))
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)
    other = make_channel(seed=43)
    other.begin_period(**snapshot())
    assert not np.array_equal(other.advance(5), runs[0][0])


def test_shadowing_persists_per_vehicle_when_it_does_not_move():
    channel = make_channel()
    channel.begin_period(**snapshot())
    alpha_db = channel.large_scale_gain_db
    channel.advance(5)
    channel.begin_period(**snapshot())
    np.testing.assert_array_equal(channel.large_scale_gain_db, alpha_db)


def test_shadowing_follows_the_vehicle_id_across_slots():
    channel = make_channel()
    channel.begin_period(**snapshot())
    alpha_db = channel.large_scale_gain_db
    channel.advance(5)
    fading_end = channel.fading
    # Same vehicles, same positions, different slots.
    channel.begin_period(
        **snapshot(ids=("c", "", "a", "b"), x_m=(10.0, np.nan, 30.0, -40.0))
        | {"y_m": np.array([60.0, np.nan, -5.0, 0.0])}
    )
    np.testing.assert_array_equal(channel.large_scale_gain_db[[2, 3, 0]], alpha_db[:3])
    np.testing.assert_array_equal(channel.fading[[2, 3, 0]], fading_end[:3])


def test_shadowing_changes_when_the_vehicle_moves():
    channel = make_channel()
    snap = snapshot()
    channel.begin_period(**snap)
    s_before = shadowing_db(channel, snap)
    moved = dict(snap, x_m=snap["x_m"] + np.array([20.0, 0.0, 0.0, 0.0]))
    channel.begin_period(**moved)
    s_after = shadowing_db(channel, moved)
    assert s_after[0] != pytest.approx(s_before[0], abs=1e-6)
    np.testing.assert_allclose(s_after[1:3], s_before[1:3], atol=EXACT_DB)


def test_new_and_forgotten_vehicles_draw_fresh_state():
    channel = make_channel()
    snap = snapshot()
    channel.begin_period(**snap)
    s_first = shadowing_db(channel, snap)
    fading_first = channel.fading
    channel.begin_period(**snapshot(ids=("", "b", "c", "")))  # "a" leaves: forgotten
    channel.begin_period(**snap)  # "a" returns at the same place: redrawn, not remembered
    s_again = shadowing_db(channel, snap)
    assert s_again[0] != pytest.approx(s_first[0], abs=1e-6)
    assert not np.any(channel.fading[0] == fading_first[0])
    np.testing.assert_allclose(s_again[1:3], s_first[1:3], atol=EXACT_DB)


def test_fading_correlation_follows_speed_and_mode():
    channel = make_channel()
    channel.begin_period(**snapshot())
    doppler_hz = np.array([10, 25, 0]) / 3.6 * 5.9e9 / 299_792_458.0
    np.testing.assert_allclose(
        channel.rho[:3], special.j0(2 * np.pi * doppler_hz * SUBSTEP_S), rtol=1e-12
    )
    fading_before = channel.fading
    channel.advance(5)
    np.testing.assert_array_equal(channel.fading[2], fading_before[2])  # standing vehicle
    iid = make_channel(fading_mode="iid")
    iid.begin_period(**snapshot())
    np.testing.assert_array_equal(iid.rho[:3], 0.0)


def test_derived_quantities():
    channel = make_channel(bandwidth_hz=3e6, num_rbs=2)
    assert channel.noise_w == pytest.approx(10 ** ((-114 - 30) / 10), rel=1e-12)
    np.testing.assert_allclose(
        channel.power_levels_w, 10 ** ((np.array([23.0, 10.5, -100.0]) - 30) / 10), rtol=1e-12
    )
    assert channel.rb_bandwidth_hz == 1.5e6


def test_bad_input_raises():
    channel = make_channel()
    with pytest.raises(RuntimeError, match="call begin_period"):
        channel.advance(5)
    with pytest.raises(ValueError, match="expected 4 vehicle ids"):
        channel.begin_period(**snapshot() | {"vehicle_ids": ["a", "b"]})
    with pytest.raises(ValueError, match="non-empty vehicle id"):
        channel.begin_period(**snapshot() | {"link_mask": np.ones(4, dtype=bool)})
    with pytest.raises(ValueError, match="distinct vehicle ids"):
        channel.begin_period(**snapshot(ids=("a", "a", "c", "")))
    with pytest.raises(ValueError, match="bool link_mask"):
        channel.begin_period(**snapshot() | {"link_mask": np.array([1, 1, 1, 0])})
    with pytest.raises(ValueError, match="substep_s > 0"):
        V2IChannel(ChannelConfig(), 0.0, np.random.default_rng(0))
    channel.begin_period(**snapshot())
    with pytest.raises(ValueError, match="num_substeps >= 1"):
        channel.advance(0)
