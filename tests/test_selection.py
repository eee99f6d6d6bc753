"""Feature selection and fusion (Eq. 3-9, 19) against numpy references and limiting cases."""

import numpy as np
import pytest
import torch

from racooper_sumo.perception.selection import (
    SelectionState,
    accumulated_features,
    gain_map,
    masked_confidence,
    max_fusion,
    remaining_value,
    request_map,
    run_selection_episode,
    selection_step,
    top_budget_masks,
)

E, M, C, H, W = 3, 4, 5, 6, 7
CELLS = H * W
ATOL = 1e-6
#: EpisodeOutput fields with a leading step axis before the environment axis.
PER_STEP_FIELDS = ("cells_sent", "remaining_value", "rsu_confidence")


def _generator(seed: int) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def _period(seed: int, num_envs: int = E, num_cavs: int = M):
    """Random features of both signs and confidences in [0, 1] for one period."""
    gen = _generator(seed)
    rsu_features = torch.randn(num_envs, C, H, W, generator=gen)
    cav_features = torch.randn(num_envs, num_cavs, C, H, W, generator=gen)
    cav_confidence = torch.rand(num_envs, num_cavs, H, W, generator=gen)
    return rsu_features, cav_features, cav_confidence


def _confidence_fn(features: torch.Tensor) -> torch.Tensor:
    """A stand-in head, non-decreasing in every feature (so max fusion never lowers it)."""
    return torch.sigmoid(features.amax(dim=1))


def _full_budgets(steps: int, num_envs: int = E, num_cavs: int = M) -> torch.Tensor:
    return torch.full((steps, num_envs, num_cavs), 1e9)


def test_request_and_gain_match_formulas():
    gen = _generator(1)
    rsu_confidence = torch.rand(E, H, W, generator=gen)
    cav_confidence = torch.rand(E, M, H, W, generator=gen)
    request = request_map(rsu_confidence)
    gain = gain_map(cav_confidence, request)

    request_ref = 1.0 - rsu_confidence.numpy()
    gain_ref = cav_confidence.numpy() * request_ref[:, None]
    np.testing.assert_allclose(request.numpy(), request_ref, atol=ATOL)
    np.testing.assert_allclose(gain.numpy(), gain_ref, atol=ATOL)
    np.testing.assert_allclose(
        remaining_value(gain).numpy(), gain_ref.sum(axis=(-2, -1)), rtol=1e-5
    )


@pytest.mark.parametrize("case", ["distinct", "ties", "sparse"])
def test_step_sends_top_gain_unsent_cells(case):
    """Against a stable descending sort of each map; with ``ties``, gains on 4 levels (most
    equal to another), a third of them 0, and budgets from 0 up; ``sparse`` as a training
    step: a few positive gains a map, some equal, budgets of 0-3 cells, most maps taking none."""
    gen = _generator({"distinct": 2, "ties": 3, "sparse": 15}[case])
    gain = torch.rand(E, M, H, W, generator=gen)
    if case == "ties":
        gain = torch.floor(gain * 6).clamp(max=4) / 4  # 0, 0.25, ..., 1
    if case == "sparse":
        gain = torch.where(gain > 0.8, torch.floor(gain * 40) / 40, 0.0)
    sent = torch.rand(E, M, H, W, generator=gen) < 0.3
    budget = torch.randint(0, CELLS, (E, M), generator=gen).double() + 0.7
    if case == "ties":
        budget[0, 0] = 0.0
    if case == "sparse":
        budget = torch.randint(0, 4, (E, M), generator=gen).double() * (budget > CELLS / 2)
        assert (budget == 0).any() and (budget > 1).any()

    mask = top_budget_masks(gain, budget, sent).numpy()

    gain_np, sent_np, budget_np = gain.numpy(), sent.numpy(), budget.numpy()
    for e in range(E):
        for m in range(M):
            flat_gain = gain_np[e, m].ravel()
            unsent = np.flatnonzero(~sent_np[e, m].ravel() & (flat_gain > 0))
            order = unsent[np.argsort(-flat_gain[unsent], kind="stable")]
            expected = np.zeros(CELLS, bool)
            expected[order[: int(np.floor(budget_np[e, m]))]] = True
            np.testing.assert_array_equal(mask[e, m].ravel(), expected, err_msg=f"e={e} m={m}")


def test_state_after_a_step_masks_exactly_what_its_sent_cells_give():
    """The next state's C_m^{t+1} is derived from this state's by zeroing the step's cells:
    it equals Eq. 7 computed afresh from its ``sent``, padded links included."""
    gen = _generator(16)
    cav_confidence = torch.rand(E, M, H, W, generator=gen)
    live = torch.rand(E, M, generator=gen) < 0.7
    state = SelectionState.initial(cav_confidence, live)
    rsu_confidence = torch.rand(E, H, W, generator=gen)
    for _ in range(3):
        budget = torch.randint(0, 9, (E, M), generator=gen).double()
        out = selection_step(state, budget, rsu_confidence)
        fresh = SelectionState(cav_confidence, out.sent, live)
        assert torch.equal(out.next_state.cav_confidence_masked, fresh.cav_confidence_masked)
        assert out.mask_cells.tolist() == out.mask.flatten().nonzero().flatten().tolist()
        assert torch.equal(out.cells_sent, out.mask.sum(dim=(-2, -1)))
        state = out.next_state


def test_fractional_budget_is_floored():
    gain = torch.rand(E, M, H, W, generator=_generator(3))
    budget = torch.full((E, M), 3.7)
    mask = top_budget_masks(gain, budget, torch.zeros_like(gain, dtype=torch.bool))
    assert (mask.sum(dim=(-2, -1)) == 3).all()


def test_ties_go_to_the_lower_cell_index():
    gain = torch.full((1, 1, H, W), 0.5)
    mask = top_budget_masks(gain, torch.tensor([[5]]), torch.zeros_like(gain, dtype=torch.bool))
    expected = np.zeros(CELLS, bool)
    expected[:5] = True
    np.testing.assert_array_equal(mask.numpy().ravel(), expected)


def test_zero_gain_cells_are_never_sent_whatever_the_budget():
    gain = torch.rand(E, M, H, W, generator=_generator(14))
    gain[gain < 0.6] = 0.0
    mask = top_budget_masks(gain, torch.full((E, M), float("inf")), torch.zeros_like(gain) > 0)
    np.testing.assert_array_equal(mask.numpy(), (gain > 0).numpy())


def test_budget_is_clamped_at_unsent_cells():
    gain = torch.rand(E, M, H, W, generator=_generator(4))
    sent = torch.rand(E, M, H, W, generator=_generator(5)) < 0.5
    for budget in (torch.full((E, M), float("inf")), torch.full((E, M), 10 * CELLS)):
        mask = top_budget_masks(gain, budget, sent)
        np.testing.assert_array_equal(mask.numpy(), ~sent.numpy())


def test_negative_or_nan_budget_is_rejected():
    gain = torch.rand(1, 1, H, W, generator=_generator(6))
    sent = torch.zeros_like(gain, dtype=torch.bool)
    for bad in (-1.0, float("nan")):
        with pytest.raises(ValueError, match="budget_cells"):
            top_budget_masks(gain, torch.tensor([[bad]]), sent)
    with pytest.raises(ValueError, match="shape"):
        top_budget_masks(gain, torch.tensor([1.0, 2.0]), sent)


def test_no_cell_is_sent_twice_and_per_step_count_is_floored():
    rsu_features, cav_features, cav_confidence = _period(7)
    gen = _generator(8)
    steps = 6
    # At least 6 x 8 = 48 > H * W cells of budget: every CAV runs out of cells mid-episode.
    budgets = 8.0 + torch.rand(steps, E, M, generator=gen) * 20.0
    state = SelectionState.initial(cav_confidence)
    rsu_confidence = _confidence_fn(rsu_features)
    times_sent = torch.zeros(E, M, H, W, dtype=torch.long)
    for budget in budgets:
        step = selection_step(state, budget, rsu_confidence)
        assert not (step.mask & state.sent).any()
        assert (step.cells_sent <= torch.floor(budget).long()).all()
        times_sent += step.mask.long()
        state = step.next_state
        fused = max_fusion(rsu_features, cav_features, state.sent)
        rsu_confidence = _confidence_fn(fused)
    assert times_sent.max() <= 1
    assert state.sent.all()
    np.testing.assert_array_equal(state.sent.numpy(), times_sent.numpy() == 1)

    episode = run_selection_episode(
        rsu_features, cav_features, cav_confidence, None, _full_budgets(4), _confidence_fn
    )
    assert episode.sent.all()
    assert (episode.cells_sent.sum(dim=0) == CELLS).all()
    assert (episode.cells_sent[0] == CELLS).all() and (episode.cells_sent[1:] == 0).all()


def test_masked_confidence_is_zero_exactly_on_sent_cells():
    gen = _generator(9)
    cav_confidence = torch.rand(E, M, H, W, generator=gen) + 0.01  # strictly positive
    sent = torch.rand(E, M, H, W, generator=gen) < 0.4
    masked = masked_confidence(cav_confidence, sent)
    np.testing.assert_array_equal((masked == 0).numpy(), sent.numpy())
    np.testing.assert_array_equal(masked[~sent].numpy(), cav_confidence[~sent].numpy())


def test_step_updates_sent_and_masked_confidence():
    rsu_features, _, cav_confidence = _period(10)
    state = SelectionState.initial(cav_confidence)
    step = selection_step(state, torch.full((E, M), 9.0), _confidence_fn(rsu_features))
    np.testing.assert_array_equal(step.sent.numpy(), step.mask.numpy())
    np.testing.assert_allclose(
        step.cav_confidence_masked.numpy(), cav_confidence.numpy() * (1 - step.mask.numpy())
    )
    assert not state.sent.any()  # the step returns a new state, the old one is untouched


def test_full_budget_reproduces_full_fusion():
    rsu_features, cav_features, cav_confidence = _period(11)
    episode = run_selection_episode(
        rsu_features, cav_features, cav_confidence, None, _full_budgets(1), _confidence_fn
    )
    full = np.maximum(rsu_features.numpy(), cav_features.numpy().max(axis=1))
    np.testing.assert_array_equal(episode.fused_features.numpy(), full)


def test_zero_budget_reproduces_rsu_alone():
    rsu_features, cav_features, cav_confidence = _period(12)
    episode = run_selection_episode(
        rsu_features,
        cav_features,
        cav_confidence,
        None,
        torch.zeros(3, E, M),
        _confidence_fn,
    )
    np.testing.assert_array_equal(episode.fused_features.numpy(), rsu_features.numpy())
    assert (episode.cells_sent == 0).all()
    rsu_alone = _confidence_fn(rsu_features).numpy()
    for confidence in episode.rsu_confidence:
        np.testing.assert_array_equal(confidence.numpy(), rsu_alone)


def test_padded_cav_never_contributes():
    rsu_features, cav_features, cav_confidence = _period(13)
    padded = 2
    cav_features[:, padded] = 100.0  # would win every max if it took part
    cav_mask = torch.ones(E, M, dtype=torch.bool)
    cav_mask[:, padded] = False
    episode = run_selection_episode(
        rsu_features, cav_features, cav_confidence, cav_mask, _full_budgets(2), _confidence_fn
    )
    assert (episode.cells_sent[:, :, padded] == 0).all()
    assert not episode.sent[:, padded].any()
    assert (episode.remaining_value[:, :, padded] == 0).all()
    live = np.delete(cav_features.numpy(), padded, axis=1)
    expected = np.maximum(rsu_features.numpy(), live.max(axis=1))
    np.testing.assert_array_equal(episode.fused_features.numpy(), expected)

    # Even a sent mask that (wrongly) covers the padded CAV does not let it into the fusion.
    all_sent = torch.ones(E, M, H, W, dtype=torch.bool)
    fused = max_fusion(rsu_features, cav_features, all_sent, cav_mask)
    np.testing.assert_array_equal(fused.numpy(), expected)


def test_max_fusion_ignores_unsent_negative_features():
    # All features negative: a zero-filled unsent cell would wrongly win the max.
    gen = _generator(14)
    rsu_features = -1.0 - torch.rand(E, C, H, W, generator=gen)
    cav_features = -1.0 - torch.rand(E, M, C, H, W, generator=gen)
    sent = torch.rand(E, M, H, W, generator=gen) < 0.5

    fused = max_fusion(rsu_features, cav_features, sent).numpy()

    received = np.where(sent.numpy()[:, :, None], cav_features.numpy(), -np.inf)
    expected = np.maximum(rsu_features.numpy(), received.max(axis=1))
    np.testing.assert_array_equal(fused, expected)
    assert (fused < 0).all()
    zero_filled = np.maximum(
        rsu_features.numpy(), accumulated_features(cav_features, sent).numpy().max(axis=1)
    )
    assert not np.array_equal(fused, zero_filled)


def test_accumulated_features_keep_only_sent_cells():
    _, cav_features, _ = _period(15)
    sent = torch.rand(E, M, H, W, generator=_generator(16)) < 0.5
    accumulated = accumulated_features(cav_features, sent).numpy()
    np.testing.assert_array_equal(accumulated, sent.numpy()[:, :, None] * cav_features.numpy())


def test_remaining_value_decreases_across_steps():
    # Holds because max fusion never lowers a feature and the head is non-decreasing in them,
    # so R^t can only shrink, and C_m^t only loses cells.
    rsu_features, cav_features, cav_confidence = _period(17)
    budgets = torch.rand(8, E, M, generator=_generator(18)) * 8.0
    episode = run_selection_episode(
        rsu_features, cav_features, cav_confidence, None, budgets, _confidence_fn
    )
    value_drop = episode.remaining_value[:-1] - episode.remaining_value[1:]
    assert (value_drop >= 0).all()
    assert (value_drop.sum(dim=0) > 0).all()


def test_batched_environments_equal_each_alone():
    rsu_features, cav_features, cav_confidence = _period(19)
    cav_mask = torch.rand(E, M, generator=_generator(20)) < 0.7
    budgets = torch.rand(5, E, M, generator=_generator(21)) * 12.0
    together = run_selection_episode(
        rsu_features, cav_features, cav_confidence, cav_mask, budgets, _confidence_fn
    )
    for e in range(E):
        alone = run_selection_episode(
            rsu_features[e : e + 1],
            cav_features[e : e + 1],
            cav_confidence[e : e + 1],
            cav_mask[e : e + 1],
            budgets[:, e : e + 1],
            _confidence_fn,
        )
        for name in together._fields:
            env_axis = 1 if name in PER_STEP_FIELDS else 0
            np.testing.assert_allclose(
                getattr(together, name).narrow(env_axis, e, 1).numpy(),
                getattr(alone, name).numpy(),
                rtol=1e-6,
                err_msg=name,
            )


def test_episode_history_follows_eq3():
    rsu_features, cav_features, cav_confidence = _period(22)
    budgets = torch.rand(3, E, M, generator=_generator(23)) * 10.0
    episode = run_selection_episode(
        rsu_features, cav_features, cav_confidence, None, budgets, _confidence_fn
    )
    assert episode.rsu_confidence.shape == (4, E, H, W)
    np.testing.assert_array_equal(
        episode.rsu_confidence[0].numpy(), _confidence_fn(rsu_features).numpy()
    )
    fused = max_fusion(rsu_features, cav_features, episode.sent)
    np.testing.assert_array_equal(episode.fused_features.numpy(), fused.numpy())
    np.testing.assert_array_equal(episode.rsu_confidence[-1].numpy(), _confidence_fn(fused).numpy())
