"""The recorded frames' encodings kept on disk between runs (`rl.encoding_store`): a file read is
the encoding computed, to the bit; anything the encoding is made from is in its key; training
gives the same weights with or without the store."""

from __future__ import annotations

import dataclasses

import pytest
import torch

import racooper_sumo.rl.env as env_module
from racooper_sumo.perception.datasets import V2XSimDataset
from racooper_sumo.perception.detector import load_detector, save_detector, split_by_scene
from racooper_sumo.perception.model import BevDetector
from racooper_sumo.recorded import cav_links, slot_sample
from racooper_sumo.rl.encoding_store import EncodingStore
from racooper_sumo.rl.env import RecordedFrames
from racooper_sumo.rl.hppo import HPPOConfig
from racooper_sumo.rl.train import train_racooper


def _tensors(encoding) -> list[torch.Tensor]:
    heads = encoding.heads
    return [
        encoding.cav_confidence,
        encoding.cav_mask,
        encoding.cav_values,
        encoding.rsu_values,
        *heads.cells,
        *heads.inputs,
        heads.outputs,
    ]


def _assert_same(a, b) -> None:
    pairs = list(zip(_tensors(a), _tensors(b), strict=True))
    assert len(pairs) > 5
    for x, y in pairs:
        assert x.dtype == y.dtype and x.shape == y.shape
        assert torch.equal(x, y)


def _no_encoding(*args, **kwargs):
    raise AssertionError("a stored frame was encoded again")


def test_a_stored_encoding_is_read_not_computed_and_is_the_encoding_to_the_bit(
    quick_config, tiny_recording, untrained_detector_path, tmp_path, monkeypatch
):
    detector = load_detector(untrained_detector_path, quick_config.perception)
    indices = list(range(len(V2XSimDataset(tiny_recording))))
    plain = RecordedFrames(quick_config, tiny_recording, detector, indices)
    store = EncodingStore(tmp_path / "enc", detector, quick_config)
    first = RecordedFrames(quick_config, tiny_recording, detector, indices, store)
    computed = [plain.get(i).encoded for i in range(len(indices))]
    written = [first.get(i).encoded for i in range(len(indices))]
    assert len(list((tmp_path / "enc").glob("*.pt"))) == len(indices)
    assert not list((tmp_path / "enc").glob("*.tmp"))

    monkeypatch.setattr(env_module, "encode_batch", _no_encoding)
    second = RecordedFrames(quick_config, tiny_recording, detector, indices, store)
    read = [second.get(i).encoded for i in range(len(indices))]
    for a, b, c in zip(computed, written, read, strict=True):
        _assert_same(a, b)
        _assert_same(a, c)


def test_the_key_holds_the_weights_the_threshold_and_the_frames_input(
    quick_config, tiny_recording, untrained_detector_path, tmp_path
):
    detector = load_detector(untrained_detector_path, quick_config.perception)
    dataset = V2XSimDataset(tiny_recording)
    links = cav_links(dataset, 0, quick_config.channel.num_links, 30.0)
    sample = slot_sample(dataset[0], links.mask, quick_config.perception)
    store = EncodingStore(tmp_path, detector, quick_config)
    assert store.path_of(sample) == EncodingStore(tmp_path, detector, quick_config).path_of(sample)

    torch.manual_seed(1)
    other_weights = tmp_path / "other.pt"
    save_detector(BevDetector(quick_config.perception, quick_config.features), other_weights, {})
    other = load_detector(other_weights, quick_config.perception)
    stricter = dataclasses.replace(
        quick_config,
        perception=dataclasses.replace(quick_config.perception, sparse_confidence_threshold=0.2),
    )
    fewer = links.mask.copy()
    fewer[fewer.nonzero()[0][0]] = False
    keys = {
        store.path_of(sample),
        EncodingStore(tmp_path, other, quick_config).path_of(sample),
        EncodingStore(tmp_path, detector, stricter).path_of(sample),
        store.path_of(slot_sample(dataset[0], fewer, quick_config.perception)),
        store.path_of(slot_sample(dataset[1], links.mask, quick_config.perception)),
    }
    assert len(keys) == 5


def test_a_damaged_file_is_encoded_again_and_replaced(
    quick_config, tiny_recording, untrained_detector_path, tmp_path
):
    detector = load_detector(untrained_detector_path, quick_config.perception)
    store = EncodingStore(tmp_path / "enc", detector, quick_config)
    expected = RecordedFrames(quick_config, tiny_recording, detector, [0]).get(0).encoded
    RecordedFrames(quick_config, tiny_recording, detector, [0], store).get(0)
    (path,) = (tmp_path / "enc").glob("*.pt")
    path.write_bytes(path.read_bytes()[:100])  # a truncated file
    again = RecordedFrames(quick_config, tiny_recording, detector, [0], store).get(0).encoded
    _assert_same(expected, again)
    _assert_same(expected, store.read(path))


def test_a_store_that_cannot_be_written_warns_once_and_the_frames_still_play(
    quick_config, tiny_recording, untrained_detector_path, tmp_path
):
    detector = load_detector(untrained_detector_path, quick_config.perception)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    store = EncodingStore(blocker / "enc", detector, quick_config)  # under a file: no folder
    plain = RecordedFrames(quick_config, tiny_recording, detector, [0, 1])
    frames = RecordedFrames(quick_config, tiny_recording, detector, [0, 1], store)
    with pytest.warns(UserWarning, match="cannot write") as caught:
        played = [frames.get(i).encoded for i in range(2)]
    assert len(caught) == 1
    for i, encoding in enumerate(played):
        _assert_same(plain.get(i).encoded, encoding)


def test_training_gives_the_same_weights_with_and_without_the_store(
    quick_config, tiny_recording, untrained_detector_path, tmp_path
):
    split = split_by_scene(V2XSimDataset(tiny_recording), val_frames=2, test_frames=3)
    kwargs = dict(
        num_envs=2,
        val_every=4,
        hppo=HPPOConfig(hidden_sizes=(16,), update_every_episodes=2, seed=3),
        detector_path=untrained_detector_path,
        log=lambda _: None,
    )
    data, train, val = tiny_recording, split.train, split.val
    runs = []
    store = tmp_path / "enc"
    for name, encodings in (("plain", None), ("writes", store), ("reads", store)):
        out, log_dir = tmp_path / f"{name}.pt", tmp_path / name
        runs.append(
            train_racooper(
                quick_config, data, train, val, 6, out, log_dir, encodings=encodings, **kwargs
            )
        )
    assert len(list((tmp_path / "enc").glob("*.pt"))) == len(train) + len(val)
    for run in runs[1:]:
        for name, tensor in runs[0].state_dict().items():
            assert torch.equal(tensor, run.state_dict()[name]), name


@pytest.mark.parametrize("option", [None, "off", "elsewhere", "unwritable", "empty"])
def test_train_keeps_encodings_in_the_recording_unless_told(
    tiny_recording, tmp_path, monkeypatch, capsys, option
):
    import racooper_sumo.rl.train as train_module
    from racooper_sumo.cli import main

    seen = {}

    class Trained:
        episodes_done = 2

    def fake_train(config, *args, encodings=None, **kwargs):
        seen["encodings"] = encodings
        return Trained()

    monkeypatch.setattr(train_module, "train_racooper", fake_train)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    extra = {
        None: [],
        "off": ["--encodings", "off"],
        "elsewhere": ["--encodings", str(tmp_path / "cache")],
        "unwritable": ["--encodings", str(blocker / "cache")],
        "empty": ["--encodings", ""],
    }[option]
    code = main(
        ["train", "--data", str(tiny_recording), "--episodes", "2", "--envs", "1",
         "--val-frames", "2", "--test-frames", "3", "--out", str(tmp_path / "p.pt"),
         "--log-dir", str(tmp_path / "log"), *extra]
    )  # fmt: skip
    err = capsys.readouterr().err
    if option == "empty":
        assert code == 2 and not seen
        assert err.strip().splitlines() == [
            "racooper-sumo: error: --encodings '': empty; pass a folder, or --encodings off"
        ], err
        return
    if option == "unwritable":
        assert code == 2
        lines = [line for line in err.splitlines() if line.strip()]
        assert len(lines) == 1 and f"--encodings {blocker / 'cache'}" in lines[0], err
        assert "--encodings off" in lines[0]
        assert not seen
        return
    assert code == 0, err
    expected = {
        None: tiny_recording / "encodings",
        "off": None,
        "elsewhere": tmp_path / "cache",
    }[option]
    assert seen == {"encodings": expected}
    if expected is not None:
        assert expected.is_dir()
