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


# --- 2. the set network counts only the present links on each RB -------------------------------


def test_set_networks_power_level_counts_only_present_links_on_each_rb():
    """The power level reads each link's RB and how many links share it: a padded slot (link
    mask 0) is no link, so whatever RB index its row carries (0, as a rollout pads it, or any
    other, or none) the present links' logits and the value are those of the state without
    it, and the per-RB count is the number of present links on that RB, counted by hand."""
    from racooper_sumo.rl.hppo import HPPOAgent, HPPOConfig, power_level_state
    from racooper_sumo.rl.networks import LinkFeatures

    m, k, p = 4, 2, 3
    agent = HPPOAgent(3 * m + m * k + 1, m, k, p, HPPOConfig(network="set", seed=2))
    rng = np.random.default_rng(3)
    n = 64
    s_eta = rng.normal(size=(n, agent.obs_dim)).astype(np.float32)
    s_eta[:, 2 * m + m * k : 3 * m + m * k] = [1.0, 1.0, 0.0, 0.0]  # links 2 and 3 padded
    s_eta = torch.from_numpy(s_eta)
    present_rb = torch.from_numpy(rng.integers(0, k, size=(n, 2)))
    states = {}
    for name, padded_rb in (("rb 0", 0), ("rb 1", 1)):
        rb = torch.cat([present_rb, torch.full((n, 2), padded_rb)], dim=1)
        states[name] = power_level_state(s_eta, rb, k)
    without = states["rb 0"].clone()
    without[:, agent.obs_dim :].view(n, m, k)[:, 2:] = 0.0  # no one-hot for the padded slots
    states["none"] = without
    with torch.no_grad():
        logits = {name: agent.power_level.logits(s)[:, :2] for name, s in states.items()}
        values = {name: agent.power_level.value(s) for name, s in states.items()}
        features, present = LinkFeatures(m, k, power_level=True)(states["rb 1"])
    for name in ("rb 0", "rb 1"):
        torch.testing.assert_close(logits[name], logits["none"])
        torch.testing.assert_close(values[name], values["none"])
    by_hand = torch.stack([(present_rb == rb).sum(1) for rb in range(k)], dim=1).float()
    assert present.tolist() == [[True, True, False, False]] * n
    for link in range(m):
        assert torch.equal(features[:, link, -k:], by_hand)


# --- 3. the boxes kept before NMS are the best by score ----------------------------------------


def test_the_boxes_kept_before_nms_are_the_200_best_by_score():
    """A frame with 484 confident anchors, 6 m apart (no two overlap, so NMS removes none),
    their scores in a shuffled order, and room for 300 detections: what comes out is the 200
    best by score (`PRE_NMS_CANDIDATES`), best first, at their cells' centres by hand."""
    import dataclasses

    from racooper_sumo.config import PerceptionConfig
    from racooper_sumo.perception.model import HeadOutput
    from racooper_sumo.perception.postprocess import PRE_NMS_CANDIDATES, detect

    perception = dataclasses.replace(PerceptionConfig(), max_detections=300)
    cells, anchors, half_m = 64, 2, perception.grid_half_extent_m
    cell_m = 2 * half_m / cells
    rows, cols = np.meshgrid(np.arange(0, cells, 3), np.arange(0, cells, 3), indexing="ij")
    rows, cols = rows.ravel(), cols.ravel()  # 22 x 22 = 484 cells, 6 m apart
    assert len(rows) > PRE_NMS_CANDIDATES == 200
    logit = np.random.default_rng(0).permutation(np.linspace(-0.5, 6.0, len(rows)))
    cls = torch.full((1, anchors, cells, cells), -20.0)
    cls[0, 0, rows, cols] = torch.as_tensor(logit, dtype=torch.float32)  # anchor 0: yaw 0
    head = HeadOutput(
        cls, torch.zeros(1, anchors, 5, cells, cells), torch.zeros(1, anchors, 2, cells, cells)
    )
    (found,) = detect(head, perception)
    best = np.argsort(-logit)[:200]
    expected_xy = np.column_stack(
        [-half_m + (rows[best] + 0.5) * cell_m, -half_m + (cols[best] + 0.5) * cell_m]
    )
    assert found.shape == (200, 6)
    np.testing.assert_allclose(found[:, :2], expected_xy, atol=1e-4)
    np.testing.assert_allclose(found[:, 5], 1 / (1 + np.exp(-logit[best])), rtol=1e-5)


# --- 4. live ground truth covers the whole perception grid -------------------------------------


def test_live_ground_truth_reaches_the_edge_of_the_64_m_grid(bundled_net, monkeypatch):
    """On the default +-64 m grid a live scene's ground truth holds every vehicle whose centre
    lies on the grid (|x|, |y| < 64 m from the RSU), 50 m out and beyond, and none off it:
    `LiveScenes.next` on a hand-made snapshot (SUMO's place taken by a stand-in that returns
    it), the bundled net's RSU at the origin."""
    import dataclasses

    from test_synthetic import hand_snapshot

    import racooper_sumo.live as live
    from racooper_sumo.config import SimConfig
    from racooper_sumo.perception.model import BevDetector
    from racooper_sumo.scenario import load_scenario

    config = SimConfig()
    assert config.perception.grid_half_extent_m == 64.0
    on_grid = [(20.0, 0.0), (50.0, 0.0), (0.0, -50.0), (-40.0, 55.0), (62.0, -62.0)]
    off_grid = [(70.0, 0.0), (10.0, -66.0)]
    snapshot = hand_snapshot(
        [(f"v{i}", x, y, 0.0, 5.0, 2.0, 1.6, "car") for i, (x, y) in enumerate(on_grid + off_grid)]
    )
    scenario = dataclasses.replace(load_scenario(bundled_net), buildings=())
    assert scenario.rsu_xy_m == (0.0, 0.0)

    class HandMobility:
        """SUMO's place: the scenario and the one hand-made snapshot."""

        def __init__(self, *args, **kwargs):
            self.scenario, self.rsu_xy_m = scenario, scenario.rsu_xy_m

        def start(self):
            return self

        def advance(self, advance_s):
            return snapshot

        def close(self):
            pass

    monkeypatch.setattr(live, "SumoMobility", HandMobility)
    torch.manual_seed(0)
    detector = BevDetector(config.perception, config.features).eval()
    with live.LiveScenes(config, bundled_net, detector, 0, np.random.default_rng(0)) as scenes:
        scene = scenes.next(0.0)
    found = sorted(map(tuple, np.round(scene.gt_boxes[:, :2], 6).tolist()))
    assert found == sorted(on_grid)


# --- 5. a city's interference is each RSU's own, from the same method's links elsewhere ------


@pytest.mark.parametrize("num_alloc", [1, 2])
def test_city_interference_is_laid_out_rsu_major_against_a_hand_sum(num_alloc):
    """The step callback of a city (`rl.city_evaluate._interference_of`) gives env r A + a
    (RSU r, method a: RSU-major) E_r^k = sum of P_l g_{l,r}^k over the links l of method a at
    the other RSUs of r's band on RB k, summed here link by link: 3 RSUs of 2 links, RSUs 0
    and 1 on one band, RSU 2 alone on another (it hears nothing)."""
    from racooper_sumo.phy.interference import interfering_links
    from racooper_sumo.rl.city_evaluate import _interference_of

    rsus, links, rbs, steps, substeps = 3, 2, 2, 2, 3
    bands = np.array([0, 0, 1])
    interferes = interfering_links(np.repeat(np.arange(rsus), links), bands)
    rng = np.random.default_rng(0)
    gain = rng.uniform(1e-12, 1e-9, size=(steps, substeps, rsus, rsus * links, rbs))
    power_w = np.array([0.2, 0.05, 0.01])
    callback = _interference_of(gain, interferes, power_w, num_alloc)
    for step in range(steps):
        rb = rng.integers(-1, rbs, size=(rsus * num_alloc, links))  # -1: silent
        rb[:, 0] = rng.integers(0, rbs, size=rsus * num_alloc)  # every RSU sends on some RB
        power = rng.integers(0, len(power_w), size=(rsus * num_alloc, links))
        got = callback(step, rb, power)
        assert got.shape == (rsus * num_alloc, substeps, rbs)
        for r in range(rsus):
            for a in range(num_alloc):
                expected = np.zeros((substeps, rbs))
                for other in range(rsus):
                    if other == r or bands[other] != bands[r]:
                        continue
                    for m in range(links):
                        k = rb[other * num_alloc + a, m]
                        if k < 0:
                            continue
                        p = power_w[power[other * num_alloc + a, m]]
                        expected[:, k] += p * gain[step, :, r, other * links + m, k]
                np.testing.assert_allclose(got[r * num_alloc + a], expected, rtol=1e-12)
        assert np.all(got[2 * num_alloc : 3 * num_alloc] == 0.0)  # RSU 2: alone on its band
        assert np.all(got[: 2 * num_alloc].sum(axis=(1, 2)) > 0.0)


class _StreamSpy:
    """An allocator that keeps what its RSU gave it: the first draws of its method stream at
    each reset and each step's small-scale fading (CSI gain over alpha_m) of its links; it
    sends every link on RB 0 at the top power (so the other RSU hears it)."""

    name = "spy"

    def __init__(self, made: list) -> None:
        self.draws: list[np.ndarray] = []
        self.fading: list[np.ndarray] = []
        made.append(self)

    def reset(self, rng: np.random.Generator) -> None:
        self.draws.append(rng.random(4))

    def allocate(self, context):
        from racooper_sumo.rl.allocators import NO_RB, Allocation

        alpha_lin = 10 ** (context.large_scale_gain_db / 10)
        fading = np.where(context.link_mask[:, None], context.gain_lin, 0.0)
        self.fading.append(fading / np.where(alpha_lin > 0, alpha_lin, 1.0)[:, None])
        rb = np.where(context.link_mask, 0, NO_RB)
        return Allocation(rb_index=rb.astype(np.int64), power_index=np.zeros_like(rb))


@pytest.mark.slow
def test_city_rows_ignore_the_method_order_and_each_rsu_draws_its_own_streams():
    """A city of two co-band neighbours (interference on) and three methods: each (RSU,
    method)'s rows are the same whichever order the methods are given in, so the interference
    an RSU hears under a method comes from that method's links at the other RSU; and the two
    RSUs draw from streams of their own: their method streams' first numbers differ, and so
    do the small-scale fading of their serving channels."""
    from pathlib import Path

    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.rl.city_evaluate import run_city_episodes

    net = Path(__file__).resolve().parents[1] / "sumo_scenarios" / "grid" / "grid.net.xml"
    config = config_32m(
        None, {"traffic": {"warmup_s": 60.0}, "timing": {"period_ms": 20}, "seed": 3}
    )
    assert config.channel.inter_cell_interference and config.channel.reuse_factor == 1
    detector = load_detector(None, config.perception, config.features)
    runs, spies = [], []
    for methods in (["max_rate", "random", "spy"], ["spy", "random", "max_rate"]):
        made: list[_StreamSpy] = []
        result = run_city_episodes(
            config, net, ("N", "NE"), methods, 1, detector,
            extra_allocators={"spy": lambda made=made: _StreamSpy(made)},
        )  # fmt: skip
        runs.append(result.episodes.set_index(["rsu", "method"]).sort_index())
        spies.append([spy for spy in made if spy.draws])
    assert runs[0]["num_cavs"].min() > 0  # both RSUs have CAVs: they interfere
    import pandas as pd

    pd.testing.assert_frame_equal(runs[0], runs[1], check_exact=True)
    for used in spies:
        assert len(used) == 2  # one spy per RSU
        first, second = used
        assert not np.array_equal(first.draws[0], second.draws[0])
        assert not np.allclose(first.fading[0], second.fading[0])


# --- 6. the encoding store never reuses an encoding made by other code or another Q ------------


def test_the_encoding_store_reads_no_encoding_made_by_other_code_or_another_q(
    tmp_path, monkeypatch
):
    """An encoding stored by one version of the code is not read by another: editing the
    configuration module, a perception module or the period's module (in a copy of the
    package the store is pointed at) gives the frame another file, and the one written before
    is not found; a Q that changes the stored values (features.bits_per_value) does too."""
    import shutil
    from pathlib import Path

    import racooper_sumo
    from racooper_sumo.perception.detector import encode_batch, voxels_sample
    from racooper_sumo.perception.model import BevDetector
    from racooper_sumo.rl.encoding_store import EncodingStore, code_digest
    from racooper_sumo.rl.period import SparseEncoding

    config = config_32m()
    torch.manual_seed(0)
    detector = BevDetector(config.perception, config.features).eval()
    perception = config.perception
    voxels = np.zeros((5, perception.voxels_z, perception.voxels_xy, perception.voxels_xy))
    voxels[:3, 1, 10:20, 12:15] = 1.0
    sample = voxels_sample(voxels, np.array([1, 1, 1, 0, 0], bool), np.zeros((0, 5)))
    with torch.no_grad():
        encoding = SparseEncoding.of(detector, config, encode_batch(detector, [sample]))

    package = Path(racooper_sumo.__file__).parent
    copy = tmp_path / "racooper_sumo"
    shutil.copytree(package / "perception", copy / "perception")
    (copy / "rl").mkdir()
    for name in ("__init__.py", "config.py", "rl/period.py"):
        shutil.copy(package / name, copy / name)
    folder = tmp_path / "encodings"
    try:
        monkeypatch.setattr(racooper_sumo, "__file__", str(copy / "__init__.py"))
        code_digest.cache_clear()
        store = EncodingStore(folder, detector, config)
        written = store.path_of(sample)
        store.write(written, encoding)
        assert written.exists() and store.read(store.path_of(sample)) is not None
        for name in ("config.py", "perception/quantise.py", "rl/period.py"):
            source = (copy / name).read_text()
            (copy / name).write_text(source + "\n# an edit\n")
            code_digest.cache_clear()
            edited = EncodingStore(folder, detector, config)
            assert edited.path_of(sample) != written, name
            assert edited.read(edited.path_of(sample)) is None, name
            (copy / name).write_text(source)
        code_digest.cache_clear()
        assert EncodingStore(folder, detector, config).path_of(sample) == written
        for bits in (16, 8):
            other_q = with_overrides(config, {"features": {"bits_per_value": bits}})
            assert EncodingStore(folder, detector, other_q).path_of(sample) != written, bits
    finally:
        monkeypatch.undo()
        code_digest.cache_clear()


# --- 7. the regime map's rule asks for an interval above 0 -------------------------------------


def test_the_regime_rule_takes_the_bound_whose_interval_lies_above_zero():
    """Criterion 2 wants the CAVs' AP@0.5 gain >= 12 points with its 95% interval above 0: of
    two scenes that meet everything else with the same 20-point gain, the first in the rule's
    order has an interval of +-25 (it straddles 0: fails), the second +-5 (15 to 25: passes),
    so the rule passes over the first and chooses the second."""
    import pandas as pd

    from racooper_sumo import regime_map as rm

    straddles, above = [name for name, _ in rm.scenes()][:2]
    bounds, conditions, rise = [], [], []
    for scene, half in ((straddles, 25.0), (above, 5.0)):
        bounds.append({
            "scene": scene,
            "all_features_minus_rsu_ap50": 20.0, "all_features_minus_rsu_ap50_ci95": half,
            "sparse_all_minus_rsu_ap50": 20.0, "sparse_all_minus_rsu_ap50_ci95": half,
        })  # fmt: skip
        for model in rm.REALISABLE:
            conditions.append({"scene": scene, "rate_model": model, "bandwidth_mhz": 3.0,
                               "period_ms": 200, "oracle_wanted_delivered": 0.5})  # fmt: skip
            rise += [{"scene": scene, "rate_model": model, "method": method, "ap50": 1.0}
                     for method in rm.BASELINES]  # fmt: skip
    rule = rm.evaluate_rule(pd.DataFrame(bounds), pd.DataFrame(conditions), pd.DataFrame(rise))
    by = rule.set_index(["scene", "rate_model"])
    for model in rm.REALISABLE:
        assert not by.loc[(straddles, model), "c2_bounds"]
        assert by.loc[(straddles, model), "criteria_met"] == 3
        assert by.loc[(above, model), "c2_bounds"]
        assert by.loc[(above, model), "criteria_met"] == 4
    chosen = rule[rule["chosen"]]
    assert chosen[["scene", "rate_model"]].values.tolist() == [[above, "nr_cqi"]]


# --- 8. city training validates on the validation seeds ----------------------------------------


def test_city_training_validates_on_the_validation_seeds_not_a_test_seed(tmp_path, monkeypatch):
    """`train_city` validates (Random's reference, then the greedy policy after each block) on
    cities reset with the protocol's validation seed, never a test seed: the city (a hand-made
    two-RSU stand-in for SUMO's) records the seed of every reset made while a validation runs."""
    from test_city_train import TwoRSUs

    import racooper_sumo.city_training as city_training
    import racooper_sumo.rl.train as train_module
    from racooper_sumo.config import SimConfig
    from racooper_sumo.protocol import TEST_SEEDS, VALIDATION_SEEDS
    from racooper_sumo.rl.hppo import hppo_preset

    validating = []
    seeds: list[tuple[bool, int | None]] = []

    class SeedRecordingCity(TwoRSUs):
        def __init__(self, *args, **kwargs):
            super().__init__(short_steps=2, long_steps=3)

        def reset(self, seed=None, options=None):
            seeds.append((bool(validating), seed))
            return super().reset(seed=seed, options=options)

    real_validation = train_module.validation_return

    def validation_return(*args, **kwargs):
        validating.append(True)
        try:
            return real_validation(*args, **kwargs)
        finally:
            validating.pop()

    monkeypatch.setattr(city_training, "CityParallelEnv", SeedRecordingCity)
    monkeypatch.setattr(train_module, "validation_return", validation_return)
    city_training.train_city(
        SimConfig(seed=3), tmp_path / "net.xml", "N,NE", 4, tmp_path / "city.pt",
        tmp_path / "logs", val_periods=1, val_every=2,
        hppo=hppo_preset("paper", seed=0, update_every_episodes=2), log=lambda _: None,
    )  # fmt: skip
    validation_seeds = [seed for during, seed in seeds if during and seed is not None]
    assert len(validation_seeds) == 3  # Random's reference, then after episodes 2 and 4
    assert set(validation_seeds) == {VALIDATION_SEEDS[0]}
    assert not set(validation_seeds) & set(TEST_SEEDS)
    assert any(not during for during, _ in seeds)  # the training city was reset too
