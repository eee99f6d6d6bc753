"""V2X-Sim 2.0 layout: recordings round-trip through the reader, the hand-made fixture reads right,
compact recordings (voxels, no clouds) give the clouds' voxels bit for bit, and broken or occupied
folders fail with one clear error."""

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from grid32 import config_32m

from racooper_sumo.config import SimConfig
from racooper_sumo.mobility import CavSlots, SumoMobility
from racooper_sumo.perception.bev import voxelize
from racooper_sumo.perception.datasets import (
    FORMAT_VERSION,
    RECORDING_FILE,
    DatasetError,
    RecordingWriter,
    V2XSimDataset,
    loaded_frame,
    record,
    write_recording,
)
from racooper_sumo.perception.detector import load_samples
from racooper_sumo.perception.synthetic import (
    AgentScan,
    SceneSensors,
    empty_points,
    frame_points_in_rsu_frame,
)

FIXTURE = Path(__file__).resolve().parent / "fixtures" / "v2xsim_mini"
NET = Path(__file__).resolve().parents[1] / "sumo_scenarios/intersection/intersection.net.xml"
SCENES, SCENE_FRAMES = 2, 3
# 120 s of warm-up: connected vehicles are in the CAVs' range in most runs.
CONFIG = dataclasses.replace(
    config_32m(SimConfig(seed=3)), traffic=dataclasses.replace(SimConfig().traffic, warmup_s=120.0)
)
POINT_TOL_M = 1e-5  # float32 rounding of coordinates up to ~100 m
HALF_EXTENT_M = CONFIG.perception.grid_half_extent_m
PERCEPTION = CONFIG.perception
AGENTS = CONFIG.channel.num_links + 1
MAX_BYTES_A_FRAME = 0.3e6  # a compact recording at the default configuration


def record_small(out_dir, seed_config=CONFIG, **kwargs):
    kwargs = {"scene_frames": SCENE_FRAMES, **kwargs}
    return record(seed_config, NET, SCENES * SCENE_FRAMES, out_dir, **kwargs)


def live_frames(config):
    """The recording's frames, made again the way record() documents: scene k's SUMO run seeded
    from child k of child 0 of SeedSequence(seed), its CAVs the connected vehicles holding the
    link slots, LiDAR noise from child 1."""
    sumo_seq, lidar_seq = np.random.SeedSequence(config.seed).spawn(2)
    rng = np.random.default_rng(lidar_seq)
    frames = []
    for scene_seq in sumo_seq.spawn(SCENES):
        with SumoMobility(NET, config.traffic, config.timing.period_s, seed=scene_seq) as mobility:
            sensors = SceneSensors(mobility.scenario, config.perception)
            slots = CavSlots.for_traffic(
                config.traffic, config.channel.num_links, mobility.sumo_seed
            )
            for _ in range(SCENE_FRAMES):
                snapshot = mobility.step_period()
                selection = slots.update(snapshot, mobility.rsu_xy_m)
                frames.append(sensors.perceive(snapshot, selection, rng))
    return frames


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A recording with its clouds (``record --points``) and the live frames it was made of."""
    out = tmp_path_factory.mktemp("rec") / "recording"
    seen = []
    assert record_small(out, progress=seen.append, points=True) == out
    assert [p.frames_done for p in seen] == list(range(1, SCENES * SCENE_FRAMES + 1))
    return out, live_frames(CONFIG)


@pytest.fixture(scope="module")
def compact(tmp_path_factory):
    """The same recording as ``recording`` made the default way: voxels, no clouds."""
    return record_small(tmp_path_factory.mktemp("compact") / "recording")


def voxelised(points_rsu, perception=PERCEPTION):
    """Occupancy [A, Z, X, Y] of each agent's points, as the detector has always voxelised."""
    return np.stack([voxelize(points, perception) for points in points_rsu])


def without_format(full, target):
    """A copy of recording ``full`` as recordings were before format 2: clouds, no voxels."""
    shutil.copytree(full, target, ignore=shutil.ignore_patterns("voxels"))
    provenance = json.loads((target / RECORDING_FILE).read_text())
    del provenance["format"]
    (target / RECORDING_FILE).write_text(json.dumps(provenance))
    return target


def read_table(root, name, meta="v2.0"):
    return json.loads((Path(root) / meta / f"{name}.json").read_text())


def all_files(root):
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def copy_fixture(tmp_path):
    target = tmp_path / "mini"
    shutil.copytree(FIXTURE, target)
    return target


def test_recording_reads_back_as_the_live_frames(recording):
    out, live = recording
    dataset = V2XSimDataset(out, grid_half_extent_m=HALF_EXTENT_M)
    assert dataset.metadata_dir == out / "v2.0"
    assert [(s.name, s.num_frames) for s in dataset.scenes] == [
        ("scene_0000", SCENE_FRAMES),
        ("scene_0001", SCENE_FRAMES),
    ]
    assert len(dataset) == len(live) == SCENES * SCENE_FRAMES
    assert dataset.num_agents == CONFIG.channel.num_links + 1 and dataset.num_cavs == 4
    present_cavs = 0
    for i, frame in enumerate(live):
        got = dataset[i]
        assert (got.scene, got.frame_index) == (f"scene_{i // SCENE_FRAMES:04d}", i % SCENE_FRAMES)
        assert got.frame.time_s == pytest.approx(frame.time_s, abs=1e-9)
        np.testing.assert_array_equal(got.present, frame.present)
        present_cavs += int(frame.present[1:].sum())
        np.testing.assert_allclose(got.sensor_poses, frame.sensor_poses, atol=1e-9)
        for a, b in zip(got.points_rsu, frame_points_in_rsu_frame(frame), strict=True):
            assert a.dtype == np.float32 and a.shape == b.shape
            np.testing.assert_allclose(a, b, rtol=0, atol=POINT_TOL_M)
        for a, b in zip(got.frame.scans, frame.scans, strict=True):
            np.testing.assert_array_equal(a.points_sensor, b.points_sensor)  # stored as is
        want = loaded_frame(got.scene, got.frame_index, frame, HALF_EXTENT_M)
        np.testing.assert_array_equal(got.gt_ids, want.gt_ids)  # SUMO ids, not tokens
        np.testing.assert_array_equal(got.gt_types, want.gt_types)
        np.testing.assert_array_equal(got.gt_num_lidar_pts, want.gt_num_lidar_pts)
        np.testing.assert_allclose(got.gt_boxes[:, :4], want.gt_boxes[:, :4], atol=1e-9)
        yaw_error = np.angle(np.exp(1j * (got.gt_boxes[:, 4] - want.gt_boxes[:, 4])))
        np.testing.assert_allclose(yaw_error, 0.0, atol=1e-9)
        assert np.all(np.abs(got.gt_boxes[:, :2]) < HALF_EXTENT_M)
        assert len(got.gt_boxes) > 0
    assert present_cavs > 0
    last = dataset.frame_for_period("scene_0001", SCENE_FRAMES - 1)
    assert (last.scene, last.frame_index) == ("scene_0001", SCENE_FRAMES - 1)
    np.testing.assert_array_equal(last.points_rsu[0], dataset[-1].points_rsu[0])
    assert dataset.frame_for_period(0, 1).frame_index == 1
    with pytest.raises(IndexError, match="frames 0..2"):
        dataset.frame_for_period("scene_0000", SCENE_FRAMES)
    with pytest.raises(DatasetError, match="scene_0000"):
        dataset.frame_for_period("no_such_scene", 0)


def test_recording_tables_follow_the_nuscenes_schema(recording):
    out, live = recording
    scenes = read_table(out, "scene")
    samples = {r["token"]: r for r in read_table(out, "sample")}
    assert [s["nbr_samples"] for s in scenes] == [SCENE_FRAMES] * SCENES
    for scene in scenes:
        chain, token = [], scene["first_sample_token"]
        while token:
            chain.append(token)
            assert samples[token]["scene_token"] == scene["token"]
            token = samples[token]["next"]
        assert len(chain) == SCENE_FRAMES and chain[-1] == scene["last_sample_token"]
        assert samples[chain[0]]["prev"] == ""
    timestamps = [r["timestamp"] for r in read_table(out, "sample")]
    assert timestamps == [round(f.time_s * 1e6) for f in live]
    assert all(isinstance(t, int) for t in timestamps)
    sensors = read_table(out, "sensor")
    assert [s["channel"] for s in sensors] == [f"LIDAR_TOP_id_{k}" for k in range(5)]
    calibrated = {r["token"]: r for r in read_table(out, "calibrated_sensor")}
    ego = {r["token"]: r for r in read_table(out, "ego_pose")}
    sample_data = read_table(out, "sample_data")
    assert len(sample_data) == sum(int(f.present.sum()) for f in live)
    for record_ in sample_data:
        assert record_["fileformat"] == "pcd" and record_["is_key_frame"] is True
        assert (out / record_["filename"]).is_file()
        pose = ego[record_["ego_pose_token"]]
        mount = calibrated[record_["calibrated_sensor_token"]]
        assert pose["translation"][2] == 0.0 and mount["translation"][:2] == [0.0, 0.0]
        assert mount["rotation"] == [1.0, 0.0, 0.0, 0.0]
    rsu_pose = ego[sample_data[0]["ego_pose_token"]]
    assert rsu_pose["translation"] == [*live[0].rsu_xy_m, 0.0]
    assert rsu_pose["rotation"] == [1.0, 0.0, 0.0, 0.0]
    names = {c["token"]: c["name"] for c in read_table(out, "category")}
    instances = {i["token"]: i for i in read_table(out, "instance")}
    annotations = read_table(out, "sample_annotation")
    assert len(annotations) == sum(len(f.gt_ids) for f in live)
    first = live[0]
    rows = [a for a in annotations if a["sample_token"] == scenes[0]["first_sample_token"]]
    for row, box, vehicle, category in zip(
        rows, first.gt_boxes_world, first.gt_ids, first.gt_types, strict=True
    ):
        instance = instances[row["instance_token"]]
        assert instance["racooper_vehicle_id"] == vehicle
        assert names[instance["category_token"]] == category
        assert row["translation"] == list(box[:3])
        assert row["size"] == [box[4], box[3], box[5]]  # nuScenes order: width, length, height
    for instance in instances.values():
        chain, token = [], instance["first_annotation_token"]
        by_token = {a["token"]: a for a in annotations}
        while token:
            chain.append(token)
            token = by_token[token]["next"]
        assert len(chain) == instance["nbr_annotations"]
        assert chain[-1] == instance["last_annotation_token"]
        break  # one chain is enough; all are built the same way
    provenance = json.loads((out / RECORDING_FILE).read_text())
    assert provenance["seed"] == CONFIG.seed and provenance["frames"] == SCENES * SCENE_FRAMES
    assert provenance["format"]["version"] == FORMAT_VERSION == 2
    assert provenance["format"]["points"] is True
    assert provenance["format"]["voxels"]["grid"] == {
        "grid_half_extent_m": 32.0,
        "voxel_xy_m": 0.5,
        "voxel_z_m": 0.5,
        "z_min_m": -0.5,
        "z_max_m": 4.5,
        "voxels_xy": 128,
        "voxels_z": 10,
    }
    assert provenance["config"]["traffic"]["density_veh_per_h"] == CONFIG.traffic.density_veh_per_h
    assert provenance["config"]["timing"]["period_ms"] == CONFIG.timing.period_ms
    assert provenance["counts"]["scenes"] == SCENES
    assert provenance["counts"]["sweeps"] == len(sample_data)
    scene_seqs = np.random.SeedSequence(CONFIG.seed).spawn(2)[0].spawn(SCENES)
    assert [scene["sumo_seed"] for scene in provenance["scenes"]] == [
        int(seq.generate_state(1)[0] % (2**31 - 1)) for seq in scene_seqs
    ]


def test_same_seed_same_bytes(recording, tmp_path):
    out, _ = recording
    again = record_small(tmp_path / "again", points=True)
    assert all_files(again) == all_files(out)
    assert not list(tmp_path.glob(".again.*")), "the staging folder is renamed, not left"


def test_occupied_out_dir_is_refused(tmp_path):
    out = tmp_path / "busy"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(DatasetError, match="busy.*not empty"):
        record_small(out)
    assert [p.name for p in out.iterdir()] == ["keep.txt"]
    with pytest.raises(DatasetError, match="not an empty folder"):
        RecordingWriter(out)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="frames=0"):
        record(CONFIG, NET, 0, empty)


def test_interrupted_recording_leaves_nothing(tmp_path):
    def stop(progress):
        if progress.frames_done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        record_small(tmp_path / "cut", progress=stop)
    assert list(tmp_path.iterdir()) == []


def test_fixture_agents_and_transforms():
    dataset = V2XSimDataset(FIXTURE)
    assert dataset.metadata_dir.name == "v2.0-mini"
    assert [(s.name, s.num_frames) for s in dataset.scenes] == [("scene_mini", 3)]
    assert dataset.num_agents == 3 and len(dataset) == 3
    first, second, third = dataset
    np.testing.assert_array_equal(first.present, [True, True, True])
    np.testing.assert_array_equal(second.present, [True, True, False])
    assert second.points_rsu[2].shape == (0, 5) and np.all(np.isnan(second.sensor_poses[2]))
    assert first.frame.time_s == pytest.approx(1.0) and third.frame.time_s == pytest.approx(1.4)
    # RSU: ego (100, 50, 0) turned +90 deg, LiDAR 4 m up. The RSU frame is origin (100, 50), yaw 90.
    np.testing.assert_allclose(first.sensor_poses[0], [100.0, 50.0, 4.0, np.pi / 2], atol=1e-12)
    assert first.frame.rsu_xy_m == pytest.approx((100.0, 50.0))
    rsu = first.points_rsu[0]
    np.testing.assert_allclose(rsu[:, :3], [[5, 0, 0], [0, 10, 2], [-3, -4, 3]], atol=POINT_TOL_M)
    np.testing.assert_array_equal(rsu[:, 3:], np.float32([[0.25, 3], [0.5, 7], [0.1, 9]]))
    # CAV 1: ego (110, 50, 0) yaw 0, LiDAR at [1, 0, 1.8] turned +90: sensor (111, 50, 1.8), yaw 90.
    # Its point (2, 0, -1.8) is at world (111, 52, 0): RSU frame (52 - 50, 100 - 111, 0).
    np.testing.assert_allclose(first.sensor_poses[1], [111.0, 50.0, 1.8, np.pi / 2], atol=1e-12)
    np.testing.assert_allclose(first.points_rsu[1][0, :3], [2.0, -11.0, 0.0], atol=POINT_TOL_M)
    np.testing.assert_allclose(third.points_rsu[1][0, :3], [2.0, -13.0, 0.0], atol=POINT_TOL_M)
    # CAV 2: ego (90, 40, 0) yaw 180, LiDAR at [0, 0, 2] rolled +90 deg about x. Its point
    # (3, 1, 2) -> rolled (3, -2, 1) -> turned (-3, 2, 1) -> world (87, 42, 3) -> RSU (-8, 13, 3).
    np.testing.assert_allclose(first.sensor_poses[2], [90.0, 40.0, 2.0, np.pi], atol=1e-12)
    np.testing.assert_allclose(first.points_rsu[2][0], [-8, 13, 3, 0.7, 12], atol=POINT_TOL_M)
    np.testing.assert_allclose(third.points_rsu[2][1, :3], [-5.0, 10.0, 2.0], atol=POINT_TOL_M)


def test_fixture_boxes_sizes_and_filters():
    dataset = V2XSimDataset(FIXTURE)
    frames = list(dataset)
    # Only the car: the truck is 70 m off (outside the 32 m grid), the pedestrian not a vehicle.
    for s, frame in enumerate(frames):
        np.testing.assert_array_equal(frame.gt_ids, ["inst_car"])
        np.testing.assert_array_equal(frame.gt_types, ["vehicle.car"])
        np.testing.assert_array_equal(frame.gt_num_lidar_pts, [12 + s])
        # World (106 + s, 58), yaw 0; size [w, l, h] = [1.8, 4.5, 1.5]; RSU frame turned 90 deg.
        np.testing.assert_allclose(
            frame.gt_boxes, [[8.0, -6.0 - s, 4.5, 1.8, -np.pi / 2]], atol=1e-12
        )
    world = frames[0].frame.gt_boxes_world
    assert world.shape == (2, 7)  # car and truck; the pedestrian is dropped on reading
    np.testing.assert_allclose(world[1], [100, 120, 1.75, 8.0, 2.5, 3.5, np.pi / 4], atol=1e-12)
    assert len(V2XSimDataset(FIXTURE, grid_half_extent_m=80.0)[0].gt_boxes) == 2


def test_missing_table_names_the_file(tmp_path):
    root = copy_fixture(tmp_path)
    (root / "v2.0-mini" / "sample_annotation.json").unlink()
    with pytest.raises(DatasetError, match=r"v2\.0-mini/sample_annotation\.json: missing"):
        V2XSimDataset(root)


def test_missing_sweep_names_the_file(tmp_path):
    root = copy_fixture(tmp_path)
    (root / "sweeps" / "LIDAR_TOP_id_1" / "scene_mini_000001.pcd.bin").unlink()
    dataset = V2XSimDataset(root)
    dataset[0]
    with pytest.raises(DatasetError, match=r"LIDAR_TOP_id_1/scene_mini_000001\.pcd\.bin: missing"):
        dataset[1]


def test_empty_sweep_file_is_refused_not_read_as_no_points(tmp_path):
    root = copy_fixture(tmp_path)
    (root / "sweeps" / "LIDAR_TOP_id_1" / "scene_mini_000001.pcd.bin").write_bytes(b"")
    dataset = V2XSimDataset(root)
    dataset[0]
    with pytest.raises(DatasetError, match=r"scene_mini_000001\.pcd\.bin: empty"):
        dataset[1]


def test_bad_folders_and_files_are_refused(tmp_path):
    with pytest.raises(DatasetError, match="v1.0-mini.*v2.0.*v2.0-mini"):
        V2XSimDataset(tmp_path)
    root = copy_fixture(tmp_path)
    (root / "sweeps" / "LIDAR_TOP_id_0" / "scene_mini_000000.pcd.bin").write_bytes(b"\0" * 12)
    with pytest.raises(DatasetError, match="not a multiple of 5"):
        V2XSimDataset(root)[0]
    (root / "v2.0-mini" / "scene.json").write_text("[{")
    with pytest.raises(DatasetError, match=r"scene\.json: not readable JSON"):
        V2XSimDataset(root)


def test_writer_keeps_scenes_and_agents_consistent(recording, tmp_path):
    _, live = recording
    writer = RecordingWriter(tmp_path / "w")
    writer.add_frame("a", live[0])
    writer.add_frame("b", live[1])
    with pytest.raises(DatasetError, match="already closed"):
        writer.add_frame("a", live[2])
    short = live[2]._replace(scans=live[2].scans[:3])
    with pytest.raises(DatasetError, match="has 3 scans"):
        writer.add_frame("b", short)
    with pytest.raises(DatasetError, match="scene name"):
        writer.add_frame("bad/name", live[2])
    path = write_recording(tmp_path / "pairs", [("one", live[:2]), ("two", live[2:3])], points=True)
    dataset = V2XSimDataset(path)
    assert [(s.name, s.num_frames) for s in dataset.scenes] == [("one", 2), ("two", 1)]
    np.testing.assert_array_equal(dataset[2].points_rsu[0], frame_points_in_rsu_frame(live[2])[0])


def test_compact_recording_is_the_full_one_without_the_clouds(recording, compact):
    full, _ = recording
    small, large = all_files(compact), all_files(full)
    clouds = {name for name in large if name.startswith("sweeps/")}
    assert len(clouds) == len(read_table(full, "sample_data")) > 0
    assert set(small) == set(large) - clouds
    assert sorted(n for n in small if n.startswith("voxels/")) == [
        "voxels/scene_0000.npy",
        "voxels/scene_0001.npy",
    ]
    for name in set(small) - {RECORDING_FILE}:
        assert small[name] == large[name], name  # the same tables (sample_data too) and voxels
    small_format = json.loads(small[RECORDING_FILE])
    large_format = json.loads(large[RECORDING_FILE])
    assert small_format["format"].pop("points") is False
    assert large_format["format"].pop("points") is True
    assert small_format == large_format


def test_compact_voxels_equal_the_clouds_voxelised_bit_for_bit(recording, compact, tmp_path):
    full, live = recording
    stored = V2XSimDataset(compact)
    from_clouds = V2XSimDataset(without_format(full, tmp_path / "old"))
    assert stored.voxel_grid is not None and not stored.has_points
    assert from_clouds.voxel_grid is None and from_clouds.has_points
    occupied = 0
    for i in range(len(stored)):
        got, old = stored[i], from_clouds[i]
        voxels = got.voxels(PERCEPTION)
        assert voxels.dtype == np.uint8 and voxels.shape == (AGENTS, 10, 128, 128)
        np.testing.assert_array_equal(voxels, voxelised(old.points_rsu))
        np.testing.assert_array_equal(voxels, old.voxels(PERCEPTION))
        np.testing.assert_array_equal(got.present, live[i].present)
        np.testing.assert_array_equal(got.gt_boxes, old.gt_boxes)
        occupied += int(voxels.sum())
    assert occupied > 0
    samples = load_samples(stored, range(len(stored)), PERCEPTION)
    want = load_samples(from_clouds, range(len(stored)), PERCEPTION)
    for a, b in zip(samples, want, strict=True):
        np.testing.assert_array_equal(a.voxels_packed, b.voxels_packed)


def test_stored_voxels_are_read_without_opening_a_cloud(recording, monkeypatch):
    full, _ = recording

    def no_cloud(*args):
        raise AssertionError("a cloud was read")

    monkeypatch.setattr(V2XSimDataset, "_read_sweep", no_cloud)
    frame = V2XSimDataset(full)[1]
    assert frame.voxels(PERCEPTION).sum() > 0
    with pytest.raises(AssertionError, match="a cloud was read"):
        _ = frame.points_rsu


def test_absent_agents_round_trip_as_empty_voxels(recording, tmp_path):
    _, live = recording
    scans = list(live[1].scans)
    scans[2] = AgentScan(2, "", empty_points(), (np.nan,) * 4, False)
    frames = [live[0], live[1]._replace(scans=tuple(scans))]
    compact = V2XSimDataset(
        write_recording(tmp_path / "compact", [("s", frames)], perception=PERCEPTION),
        PERCEPTION.grid_half_extent_m,
    )
    full = V2XSimDataset(
        write_recording(tmp_path / "full", [("s", frames)], perception=PERCEPTION, points=True),
        PERCEPTION.grid_half_extent_m,
    )
    np.testing.assert_array_equal(compact[1].present, [True, True, False, True, True])
    voxels = compact[1].voxels(PERCEPTION)
    assert not voxels[2].any() and voxels[[0, 1, 3, 4]].reshape(4, -1).any(axis=1).all()
    for i in range(2):
        np.testing.assert_array_equal(compact[i].voxels(PERCEPTION), voxelised(full[i].points_rsu))


def test_compact_recording_is_under_0_3_mb_a_frame(compact):
    frames = SCENES * SCENE_FRAMES
    files = [p for p in compact.rglob("*") if p.is_file()]
    per_frame = sum(p.stat().st_size for p in files) / frames
    assert per_frame < MAX_BYTES_A_FRAME
    # The voxels: 1 + M agents x 10 x 128 x 128 bits a frame, nothing more.
    voxel_bits = AGENTS * PERCEPTION.voxels_z * PERCEPTION.voxels_xy**2
    for path in sorted((compact / "voxels").iterdir()):
        stored = np.load(path)
        assert stored.dtype == np.uint8 and stored.shape == (SCENE_FRAMES, AGENTS, 20480)
        assert stored.nbytes == SCENE_FRAMES * voxel_bits // 8


def test_compact_recording_on_another_grid_is_refused_in_one_line(recording, compact):
    other = dataclasses.replace(PERCEPTION, voxel_z_m=0.25)
    with pytest.raises(DatasetError) as caught:
        V2XSimDataset(compact)[0].voxels(other)
    message = str(caught.value)
    assert "\n" not in message and "scene_0000.npy" in message
    assert "perception.voxel_z_m=0.5" in message and "perception.voxel_z_m=0.25" in message
    assert "set perception.voxel_z_m = 0.5" in message
    wider = dataclasses.replace(PERCEPTION, grid_half_extent_m=40.0)
    with pytest.raises(DatasetError, match=r"perception\.grid_half_extent_m=32\.0"):
        load_samples(V2XSimDataset(compact), [0], wider)
    # With its clouds, a recording is voxelised again on any grid.
    full = V2XSimDataset(recording[0])[0]
    np.testing.assert_array_equal(full.voxels(other), voxelised(full.points_rsu, other))


def test_compact_recording_has_no_points_and_says_how_to_get_them(compact):
    assert not (compact / "sweeps").exists()
    frame = V2XSimDataset(compact)[0]
    for read in (lambda: frame.points_rsu, lambda: frame.frame):
        with pytest.raises(DatasetError) as caught:
            read()
        message = str(caught.value)
        assert "\n" not in message and str(compact) in message
        assert "record --points" in message


def test_missing_voxel_file_names_it(compact, tmp_path):
    root = tmp_path / "copy"
    shutil.copytree(compact, root)
    (root / "voxels" / "scene_0001.npy").unlink()
    dataset = V2XSimDataset(root)
    dataset[0].voxels(PERCEPTION)
    with pytest.raises(DatasetError, match=r"voxels/scene_0001\.npy: missing"):
        dataset[SCENE_FRAMES]
    np.save(root / "voxels" / "scene_0001.npy", np.zeros((SCENE_FRAMES, AGENTS, 7), np.uint8))
    with pytest.raises(DatasetError, match=r"scene_0001\.npy: uint8 \[3, 5, 7\]; expected"):
        V2XSimDataset(root)[SCENE_FRAMES]


def test_newer_format_is_refused(compact, tmp_path):
    root = tmp_path / "copy"
    shutil.copytree(compact, root)
    provenance = json.loads((root / RECORDING_FILE).read_text())
    provenance["format"]["version"] = FORMAT_VERSION + 1
    (root / RECORDING_FILE).write_text(json.dumps(provenance))
    with pytest.raises(DatasetError, match=r"format version 3; .* reads versions up to 2"):
        V2XSimDataset(root)
