"""RL environment: API, reward terms, delivery invariants, determinism, batched autoreset."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

from racooper_sumo.rl.env import ENV_ID, BatchedRACooperEnv, RACooperEnv


@pytest.fixture
def env(quick_config, tiny_recording, untrained_detector_path):
    environment = RACooperEnv(
        quick_config, source=tiny_recording, detector_path=untrained_detector_path
    )
    yield environment
    environment.close()


def test_passes_gymnasium_check_env(env):
    check_env(env, skip_render_check=True)


def test_rgb_array_render_passes_check_env_and_shows_the_rsu_confidence(
    quick_config, tiny_recording, untrained_detector_path
):
    env = gym.make(
        ENV_ID,
        config=quick_config,
        source=tiny_recording,
        detector_path=untrained_detector_path,
        render_mode="rgb_array",
    ).unwrapped
    try:
        check_env(env)
        env.reset(seed=1)
        image = env.render()
        confidence = env.unwrapped._batched.periods.rsu_confidence[0].numpy()
        assert image.dtype == np.uint8 and image.shape == (*confidence.shape, 3)
        assert (image == image[:, :, :1]).all()  # grey
        np.testing.assert_allclose(image[:, :, 0] / 255.0, confidence, atol=0.5 / 255 + 1e-6)
        # A map spanning [0, 1]: 0 black, 1 white, the steps between rounded to nearest.
        ramp = np.linspace(0.0, 1.0, confidence.size).reshape(confidence.shape)
        env._batched.periods.rsu_confidence[0] = torch.from_numpy(ramp)
        grey = env.render()[:, :, 0].astype(np.int64)
        assert grey.min() == 0 and grey.max() == 255
        assert np.abs(grey - ramp * 255).max() <= 0.5 + 1e-4
    finally:
        env.close()
    with pytest.raises(ValueError, match="render_mode='human': unknown; known: rgb_array"):
        RACooperEnv(quick_config, source=tiny_recording, render_mode="human")


@pytest.mark.parametrize("maker", ["gymnasium", "stable_baselines3"])
def test_vector_env_makers_give_no_render_mode_warning(
    maker, quick_config, tiny_recording, untrained_detector_path
):
    """Both pass ``render_mode`` ("rgb_array" from stable-baselines3's ``make_vec_env``); the
    env declares and accepts it, so gymnasium has nothing to warn about."""
    kwargs = {
        "config": quick_config,
        "source": tiny_recording,
        "detector_path": untrained_detector_path,
    }
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if maker == "gymnasium":
            vec = gym.make_vec(
                ENV_ID, num_envs=4, vectorization_mode="sync", render_mode="rgb_array", **kwargs
            )
        else:
            from stable_baselines3.common.env_util import make_vec_env

            vec = make_vec_env(ENV_ID, n_envs=4, seed=0, env_kwargs=kwargs)
    try:
        messages = [str(w.message) for w in caught]
        assert not [m for m in messages if "render_mode" in m or "render mode" in m], messages
        assert vec.render_mode == "rgb_array"
    finally:
        vec.close()


def test_registered_id_builds_the_env(quick_config, tiny_recording, untrained_detector_path):
    made = gym.make(
        ENV_ID, config=quick_config, source=tiny_recording, detector_path=untrained_detector_path
    )
    assert made.action_space == gym.spaces.MultiDiscrete([2] * 4 + [3] * 4)
    made.close()


def test_spaces_follow_the_documented_layout(env, quick_config):
    m, k = quick_config.channel.num_links, quick_config.channel.num_rbs
    assert env.observation_space.shape == (3 * m + m * k + 1,)
    obs, _ = env.reset(seed=1)
    assert obs[-1] == 0.0  # t / T at the first step
    mask = obs[m + m * k + m : m + m * k + 2 * m]
    assert set(np.unique(mask)) <= {0.0, 1.0}


def test_episode_truncates_after_t_steps_and_reward_terms_add_up(env, quick_config):
    env.reset(seed=2)
    reward_cfg = quick_config.reward
    steps, cells_seen = 0, []
    while True:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        steps += 1
        terms = info["reward_terms"]
        assert reward == pytest.approx(
            reward_cfg.lambda_rate * terms["rate"] + reward_cfg.lambda_det * terms["det_loss_drop"]
        )
        cells_seen.append(info["cells_sent"])
        if terminated or truncated:
            break
    assert truncated and not terminated
    assert steps == quick_config.timing.steps_per_period
    assert obs[-1] == pytest.approx(1.0)


def test_no_cell_twice_and_budget_respected_through_an_episode(env, quick_config):
    env.reset(seed=3)
    periods = env._batched.periods
    previous = periods.selection.sent.clone()
    for _ in range(quick_config.timing.steps_per_period):
        _, _, terminated, truncated, info = env.step(np.array([0, 1, 0, 0, 0, 0, 2, 2]))
        sent = periods.selection.sent
        assert not (previous & ~sent).any()  # sent cells stay sent
        new = (sent & ~previous).flatten(2).sum(-1)[0].numpy()
        np.testing.assert_array_equal(new, info["cells_sent"])
        previous = sent.clone()
        if terminated or truncated:
            break
    assert previous.sum() > 0


def test_silent_allocation_sends_nothing_and_keeps_the_loss(env):
    env.reset(seed=4)
    silent = np.array([0, 0, 0, 0, 2, 2, 2, 2])  # every link at -100 dBm
    _, _, _, _, info = env.step(silent)
    assert info["cells_sent"].sum() == 0
    assert info["reward_terms"]["det_loss_drop"] == pytest.approx(0.0, abs=1e-6)


def test_same_seed_gives_identical_episodes(env):
    def play(seed):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(0)
        trace = [obs]
        for _ in range(10):
            obs, reward, *_ = env.step(rng.integers(0, [2] * 4 + [3] * 4))
            trace.append(np.append(obs, reward))
        return np.concatenate(trace)

    np.testing.assert_array_equal(play(7), play(7))
    assert not np.array_equal(play(7), play(8))


def test_batched_env_autoresets_in_the_same_step(
    quick_config, tiny_recording, untrained_detector_path
):
    batched = BatchedRACooperEnv(
        3, quick_config, source=tiny_recording, detector_path=untrained_detector_path
    )
    obs, _ = batched.reset(seed=0)
    truncated = np.zeros(3, dtype=bool)
    assert obs.shape == (3, batched.single_observation_space.shape[0])
    rng = np.random.default_rng(1)
    for _ in range(quick_config.timing.steps_per_period):
        assert not truncated.any()  # no episode ends before T steps
        actions = rng.integers(0, [2] * 4 + [3] * 4, size=(3, 8))
        obs, rewards, terminated, truncated, infos = batched.step(actions)
    assert truncated.all()
    assert np.allclose(infos["final_obs"][:, -1], 1.0)  # the last obs of the ended episodes
    assert np.allclose(obs[:, -1], 0.0)  # already the next episodes' first obs
    assert np.isfinite(infos["episode_return"]).all()
    batched.close()


def test_import_registers_the_env_without_loading_torch():
    import subprocess
    import sys

    code = (
        "import sys, gymnasium, racooper_sumo; "
        "print('racooper_sumo/RACooper-v0' in gymnasium.registry, 'torch' in sys.modules)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.stdout.split() == ["True", "False"], result.stderr


def test_live_env_passes_check_env_with_a_second_live_env_in_the_process(
    quick_config, untrained_detector_path
):
    """check_env makes a second env from the spec while the first is open: libsumo holds one
    simulation per process, so the second runs its SUMO in a worker process."""
    made = gym.make(ENV_ID, config=quick_config, detector_path=untrained_detector_path)
    try:
        check_env(made.unwrapped, skip_render_check=True)
        second = gym.make(ENV_ID, config=quick_config, detector_path=untrained_detector_path)
        first_obs, _ = made.reset(seed=3)
        second_obs, _ = second.reset(seed=3)
        np.testing.assert_allclose(first_obs, second_obs, rtol=1e-4, atol=1e-4)
        second.close()
    finally:
        made.close()


def test_sb3_make_vec_env_with_four_live_envs_steps(quick_config, untrained_detector_path):
    from stable_baselines3.common.env_util import make_vec_env

    kwargs = {"config": quick_config, "detector_path": untrained_detector_path}
    vec = make_vec_env(ENV_ID, n_envs=4, seed=0, env_kwargs=kwargs)
    try:
        obs = vec.reset()
        assert obs.shape == (4, vec.observation_space.shape[0])
        for _ in range(3):
            actions = np.stack([vec.action_space.sample() for _ in range(4)])
            obs, rewards, dones, _ = vec.step(actions)
            assert np.isfinite(obs).all() and np.isfinite(rewards).all()
        # Each env runs its own SUMO from its own seed: their first scenes differ.
        assert len({tuple(np.round(o, 4)) for o in vec.reset()}) > 1
    finally:
        vec.close()


def test_cached_sparse_encoding_plays_the_same_period_as_the_whole_features(
    quick_config, tiny_recording
):
    """A recorded frame is cached only where a period reads it (`SparseEncoding`); the
    period it plays in place (`start_sparse`) equals step by step, to the bit, the one played
    from the frame's whole features (`start`), in an env row that played another sparse frame
    (whose cells it clears) and in one left with other values everywhere."""
    import dataclasses

    import torch
    from grid32 import config_32m

    from racooper_sumo.perception.detector import encode_batch
    from racooper_sumo.recorded import slot_sample
    from racooper_sumo.rl.period import SparseEncoding

    # The shipped detector and the default sparse map: some cells sendable, most not.
    config = dataclasses.replace(quick_config, perception=config_32m().perception)
    envs = [BatchedRACooperEnv(1, config, source=tiny_recording) for _ in range(3)]
    envs[0].reset(seed=0)  # caches the first frame
    periods = [env.periods for env in envs]
    frames = envs[0]._recorded
    index = frames.indices[0]
    channel, gt = periods[0].channels[0], [periods[0].gt_boxes[0]]
    sample = slot_sample(frames.dataset[index], frames.cache[index].mask, config.perception)
    with torch.no_grad():
        whole = encode_batch(frames.detector, [sample])
    sparse = frames.cache[index].encoded
    assert isinstance(sparse, SparseEncoding)
    assert 0 < len(sparse.cav_values) < whole.cav_features[0].shape[-1] ** 2 * 4
    done = False
    while not done:  # env 0 moves on to the next frame, written at its own cells
        _, _, terminated, truncated, _ = envs[0].step(np.zeros((1, 8), dtype=np.int64))
        done = bool(terminated[0] or truncated[0])
    assert frames.indices[1] in frames.cache and periods[0]._written[0] is not None
    assert not torch.equal(periods[0]._written[0][0], sparse.cells()[0]) or not torch.equal(
        periods[0]._written[0][1], sparse.cells()[1]
    )
    for name in ("cav_features", "fused_cells"):  # a row left by another period
        getattr(periods[2], name).fill_(7.0)
    periods[2].selection.sent.fill_(True)
    periods[1].start([0], [channel], whole, gt)
    periods[0].start_sparse([0], [channel], [sparse], gt)
    periods[2].start_sparse([0], [channel], [sparse], gt)
    rng = np.random.default_rng(0)
    for _ in range(config.timing.steps_per_period):
        rb = rng.integers(0, 2, size=(1, 4))
        power = rng.integers(0, 3, size=(1, 4))
        reference, *others = (p.step(rb, power) for p in periods[1:] + periods[:1])
        for other in others:
            for field in ("reward", "cells_sent", "det_loss", "terminated"):
                np.testing.assert_array_equal(getattr(other, field), getattr(reference, field))
    assert periods[0].selection.sent.any()
    cav, row, col, union_row, union_col = sparse.cells()
    for p in (periods[0], periods[2]):
        assert torch.equal(p.incremental.outputs, periods[1].incremental.outputs)
        expected = torch.zeros_like(p.cav_features)
        expected[0, cav, row, col] = periods[1].cav_features[0, cav, row, col]
        assert torch.equal(p.cav_features, expected)  # zero where this frame sends nothing
        fused = torch.zeros_like(p.fused_cells)
        fused[0, union_row, union_col] = periods[1].fused_cells[0, union_row, union_col]
        assert torch.equal(p.fused_cells, fused)
    for env in envs:
        env.close()
