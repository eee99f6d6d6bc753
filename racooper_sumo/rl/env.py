"""The RACooper environment: one perception period is one episode of T allocation decisions.

Observation: s_eta (Eq. 20), normalised, float32 [3M + MK + 1], layout (`rl.period.observation`):
``[alpha_m (M), 10 log10 |h_m^k|^2 / 10 (M*K, link-major), v_m^t / VALUE_SCALE (M), link mask
(M), t / T (1)]``, alpha_m as (alpha_dB + 75) / 15. The power level's s_p is s_eta plus the
one-hot of the chosen RBs, built by the agent.

Action: MultiDiscrete([K] * M + [P] * M): the RB of each link, then the power level of each link
(index into ``channel.power_levels_dbm``), so flat agents work on the same space. A padded link's
action is ignored (it stays silent).

Reward (Eq. 21): lambda_rate sum_m R_m(t) [Mbit/s] + lambda_det (L_det before - L_det after),
with both terms, unweighted, in ``info["reward_terms"]`` as ``rate`` and ``det_loss_drop``.
``terminated``: no CAV has anything left to send; ``truncated``: T steps done.

A mix of M (``link_mix``, `train --links`): the env has M = ``channel.num_links`` slots and
each episode opens only its first m of them, m drawn from the mix by the env's own stream (the
seed's third child, apart from the frames' and the channel's, so an env without a mix draws
what it always drew); the other slots are padded for that episode: no link, no CAV, no value,
silent whatever the action (a recording's slots fill in order, so m open slots are the
episode a recording of m slots would give, the channel's draws apart).

Frame source: ``"live"`` runs SUMO (libsumo, one simulation per process) and the synthetic
LiDARs, one SUMO period per episode; or a path to a recording / V2X-Sim copy, whose frames are
played in order (frame i of a scene is SUMO period i), the voxelised frames cached and encoded
by the frozen backbone when an episode starts (Algorithm 1 line 3). A recorded frame's links
(CAV positions, speeds from the displacement between consecutive frames of a scene, RSU
position) are `recorded.cav_links`, as in the evaluation on recorded frames (`run --data`).
"""

from __future__ import annotations

import functools
import pickle
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from gymnasium.vector import AutoresetMode

from racooper_sumo.config import SimConfig
from racooper_sumo.mobility import sumo_running_here
from racooper_sumo.perception.detector import EncodedBatch, encode_batch, load_detector
from racooper_sumo.phy.channel import V2IChannel
from racooper_sumo.phy.period_channel import draw_period_channel
from racooper_sumo.rl.allocators import NO_RB
from racooper_sumo.rl.encoding_store import EncodingStore
from racooper_sumo.rl.period import CollaborativePeriods, SparseEncoding
from racooper_sumo.scenario import BUNDLED_NET

VALUE_SCALE = 50.0
"""v_m^t is divided by this in the observation (a typical CAV's initial value is of this order)."""

OBSERVATION_LAYOUT = "s_eta-v1"
"""Name of the observation layout above; stored with every policy saved, checked at loading.
Change it whenever the layout or a normalisation changes."""

ENV_ID = "racooper_sumo/RACooper-v0"

OBS_BOUND = 50.0
"""Observations are clipped to [-OBS_BOUND, OBS_BOUND] (far beyond the normalised ranges)."""


class _PeriodFrame:
    """What one episode needs from its frame: CAV ids, positions, speeds, encoding, truth."""

    __slots__ = ("ids", "x_m", "y_m", "speed_mps", "mask", "encoded", "gt_boxes", "rsu_xy_m")

    def __init__(self, ids, x_m, y_m, speed_mps, mask, encoded, gt_boxes, rsu_xy_m) -> None:
        self.ids, self.x_m, self.y_m, self.speed_mps = ids, x_m, y_m, speed_mps
        self.mask, self.encoded, self.gt_boxes, self.rsu_xy_m = mask, encoded, gt_boxes, rsu_xy_m


class LiveFrames:
    """Frames from a live SUMO run perceived by the synthetic LiDARs (one SUMO per process):
    one period after another."""

    def __init__(self, config: SimConfig, net_path: Path, detector, seed_seq) -> None:
        from racooper_sumo.live import LiveScenes
        from racooper_sumo.mobility import sumo_seed_of

        sumo_seq, lidar_seq = seed_seq.spawn(2)
        self.config = config
        self.scenes = LiveScenes(
            config,
            net_path,
            detector,
            sumo_seed_of(sumo_seq),
            np.random.default_rng(lidar_seq),
        )

    def next(self) -> _PeriodFrame:
        scene = self.scenes.next(self.config.timing.period_s)
        return _PeriodFrame(
            scene.ids,
            scene.x_m,
            scene.y_m,
            scene.speed_mps,
            scene.mask,
            scene.encoded,
            scene.gt_boxes,
            self.scenes.mobility.rsu_xy_m,
        )

    def close(self) -> None:
        self.scenes.close()


def _send(conn, message) -> None:
    # Plain pickle, not multiprocessing's: torch's reductions for it pass tensors as shared
    # memory handles that only a multiprocessing child may open.
    conn.send_bytes(pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL))


def _recv(conn):
    return pickle.loads(conn.recv_bytes())


def detector_message(detector) -> tuple:
    """What a worker process needs to rebuild ``detector``: (perception, features, weights)."""
    weights = {k: v.detach().cpu() for k, v in detector.state_dict().items()}
    return detector.perception, detector.features, weights


def detector_from_message(message: tuple):
    """The frozen detector of a `detector_message`, in eval mode."""
    from racooper_sumo.perception.model import BevDetector

    perception, features, weights = message
    detector = BevDetector(perception, features)
    detector.load_state_dict(weights)
    return detector.eval()


def spawn_worker(module: str, entry: str):
    """A fresh interpreter (``python -c``, not a multiprocessing child: the caller's script
    needs no ``__main__`` guard) running ``module.entry(fd)`` on one end of a socket pair.
    It imports this very package: its directory goes first on the worker's path (``-c`` puts
    the working directory first, where another checkout may lie). Returns (its process, the
    pickling connection to it)."""
    import socket
    import subprocess
    import sys
    from multiprocessing.connection import Connection

    import racooper_sumo

    root = str(Path(racooper_sumo.__file__).resolve().parent.parent)
    parent, child = socket.socketpair()
    code = (
        f"import sys; sys.path.insert(0, {root!r}); "
        f"from {module} import {entry}; {entry}({child.fileno()})"
    )
    process = subprocess.Popen(
        [sys.executable, "-c", code], pass_fds=(child.fileno(),), close_fds=True
    )
    child.close()
    return process, Connection(parent.detach())


def close_worker(conn, process) -> None:
    """Ask a worker process to close, wait for it (killing it after 10 s), drop ``conn``."""
    try:
        _send(conn, ("close", None))
    except OSError:
        pass
    try:
        process.wait(timeout=10)
    except Exception:  # noqa: BLE001 (a stuck worker is killed)
        process.kill()
        process.wait()
    conn.close()


def serve(conn, handle) -> None:
    """A worker process's loop: answer each ``(command, argument)`` on ``conn`` with
    ``("ok", handle(command, argument))`` until ``"close"``; an exception in ``handle`` is
    answered ``("error", (its type's name, its message))`` for the parent to raise."""
    while True:
        command, argument = _recv(conn)
        if command == "close":
            return
        try:
            answer = ("ok", handle(command, argument))
        except Exception as exc:  # reported in the parent, which raises it
            answer = ("error", (type(exc).__name__, str(exc)))
        _send(conn, answer)


def live_worker_main(fd: int) -> None:
    """Entry of a worker process hosting one `LiveFrames` over the connection on ``fd``:
    libsumo runs one simulation per process, so a second live environment in a process gets
    its SUMO (and its perception) here. First message: what to build; then commands."""
    import signal
    from multiprocessing.connection import Connection

    def _stop(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)  # through the finally below: SUMO closed, temp removed

    signal.signal(signal.SIGTERM, _stop)
    torch.set_num_threads(1)
    conn = Connection(fd)
    config, net_path, *message = _recv(conn)
    detector = detector_from_message(message)
    frames: LiveFrames | None = None

    def handle(command: str, argument):
        nonlocal frames
        if command == "restart":
            if frames is not None:
                frames.close()
            frames = LiveFrames(config, net_path, detector, argument)
            return None
        frame = frames.next()
        encoded = tuple(t.numpy() for t in frame.encoded)
        return [getattr(frame, name) for name in _PeriodFrame.__slots__], encoded

    try:
        serve(conn, handle)
    except (EOFError, KeyboardInterrupt):
        pass
    finally:
        if frames is not None:
            frames.close()


class WorkerClient:
    """The parent's side of a worker process (`spawn_worker`, answered by `serve`): ``_call``
    sends one command and returns its answer, ``close`` ends the worker. ``what`` names the
    worker in errors; ``reraised``: the exception types (by name) that a worker's error is
    raised as here, so that, say, a bad net reads as it would in this process; any other error
    is a RuntimeError."""

    what = "worker"
    reraised: dict[str, type[Exception]] = {}

    def __init__(self, module: str, entry: str) -> None:
        self._process, self._conn = spawn_worker(module, entry)

    def _call(self, command: str, argument=None):
        if self._process is None:
            raise RuntimeError(f"this {self.what} is closed")
        try:
            _send(self._conn, (command, argument))
            status, payload = _recv(self._conn)
        except (EOFError, OSError):
            raise RuntimeError(
                f"{self.what} (pid {self._process.pid}) ended unexpectedly"
            ) from None
        if status == "error":
            kind, message = payload
            if kind in self.reraised:
                raise self.reraised[kind](message)
            raise RuntimeError(f"{self.what}: {kind}: {message}")
        return payload

    def close(self) -> None:
        if self._process is None:
            return
        close_worker(self._conn, self._process)
        self._process = None

    def __del__(self) -> None:
        self.close()


class LiveFramesWorker(WorkerClient):
    """`LiveFrames` in a worker process, with the same ``next`` / ``close``;
    ``restart(seed_seq)`` starts its SUMO over from a seed.

    The worker is a fresh interpreter (``python -c``), not a multiprocessing child, so the
    caller's script needs no ``if __name__ == "__main__"`` guard; the two talk over a socket
    pair with multiprocessing's pickling connection.
    """

    what = "live frame worker"

    def __init__(self, config: SimConfig, net_path: Path, detector) -> None:
        super().__init__("racooper_sumo.rl.env", "live_worker_main")
        _send(self._conn, (config, Path(net_path), *detector_message(detector)))

    def restart(self, seed_seq: np.random.SeedSequence) -> None:
        self._call("restart", seed_seq)

    def next(self) -> _PeriodFrame:
        fields, encoded = self._call("next")
        values = dict(zip(_PeriodFrame.__slots__, fields, strict=True))
        values["encoded"] = EncodedBatch(*(torch.from_numpy(a) for a in encoded))
        return _PeriodFrame(**values)


class RecordedFrames:
    """Frames of a recording / V2X-Sim copy over ``indices``.

    With max fusion, a frame is encoded once, the first time it is played, and its encoding is
    cached only where a period reads it (`rl.period.SparseEncoding`, about 2.3 MB a frame; the whole
    encoder output is 512 values a cell for each of the 1 + M agents, 10 MB a frame). With
    attention fusion, which reads every cell, the voxelised frame (packed occupancy, about
    100 kB) is cached instead and encoded whenever an episode starts.

    With ``store`` (`rl.encoding_store.EncodingStore`), a sparse encoding met in an earlier run
    is read from disk instead of encoded, and one encoded here is written there.
    """

    def __init__(
        self,
        config: SimConfig,
        root: Path,
        detector,
        indices: Sequence[int] | None,
        store: EncodingStore | None = None,
    ) -> None:
        from racooper_sumo.perception.datasets import V2XSimDataset, read_provenance
        from racooper_sumo.recorded import max_speed_of

        self.config = config
        self.detector = detector
        self.dataset = V2XSimDataset(root, grid_half_extent_m=config.perception.grid_half_extent_m)
        self.indices = list(indices) if indices is not None else list(range(len(self.dataset)))
        if not self.indices:
            raise ValueError(f"frame source {root}: no frames to play")
        outside = [i for i in self.indices if not 0 <= i < len(self.dataset)]
        if outside:
            raise ValueError(
                f"frame source {root}: frame {outside[0]} out of range, the dataset has "
                f"{len(self.dataset)} frames; pass indices in [0, {len(self.dataset)})"
            )
        self.cache: dict[int, _PeriodFrame] = {}
        self.max_speed_mps = max_speed_of(read_provenance(root))
        self.store = store

    def get(self, position: int) -> _PeriodFrame:
        index = self.indices[position % len(self.indices)]
        if index not in self.cache:
            self.cache[index] = self._load(index)
            trim_heap()
        frame = self.cache[index]
        if isinstance(frame.encoded, SparseEncoding):  # loaded as it is (`start_sparse`)
            encoded = frame.encoded
        else:
            with torch.no_grad():
                encoded = encode_batch(self.detector, [frame.encoded])
        return _PeriodFrame(
            frame.ids,
            frame.x_m,
            frame.y_m,
            frame.speed_mps,
            frame.mask,
            encoded,
            frame.gt_boxes,
            frame.rsu_xy_m,
        )

    def _load(self, index: int) -> _PeriodFrame:
        from racooper_sumo.recorded import cav_links, slot_sample

        config = self.config
        frame = self.dataset[index]
        links = cav_links(self.dataset, index, config.channel.num_links, self.max_speed_mps)
        sample = slot_sample(frame, links.mask, config.perception)
        if self.detector.attention is None:
            sample = self._sparse_encoding(sample)
        return _PeriodFrame(
            links.ids,
            links.x_m,
            links.y_m,
            links.speed_mps,
            links.mask,
            sample,
            frame.gt_boxes,
            links.rsu_xy_m,
        )

    def _sparse_encoding(self, sample) -> SparseEncoding:
        path = self.store.path_of(sample) if self.store is not None else None
        if path is not None:
            stored = self.store.read(path)
            if stored is not None:
                return stored
        with torch.no_grad():
            encoded = encode_batch(self.detector, [sample])
        sparse = SparseEncoding.of(self.detector, self.config, encoded)
        if path is not None:
            self.store.write(path, sparse)
        return sparse

    def close(self) -> None:
        self.cache.clear()


class _Cursor:
    """One environment's place in a shared `RecordedFrames`: it plays the frames at positions
    ``start, start + 1, .., start + size - 1`` in order, round and round, its ``played``-th
    period first."""

    def __init__(self, frames: RecordedFrames, start: int, size: int, played: int = 0) -> None:
        self.frames, self.start, self.size, self.played = frames, start, size, played

    def next(self) -> _PeriodFrame:
        frame = self.frames.get(self.start + self.played % self.size)
        self.played += 1
        return frame

    def close(self) -> None:
        self.frames.cache.clear()


def trim_heap() -> None:
    """Hand the C heap's free pages back to the system (glibc's ``malloc_trim``; nothing where
    the C library has none). A frame's encoding frees about 100 MB of temporaries around the
    few MB its cache entry keeps, and the holes they leave stay resident: without this a
    worker's memory grew about twice as fast as its frame cache (measured on `data/rec64`, 50
    frames: +302 MB resident for 115 MB of cached tensors, +158 MB with it). The numbers do
    not change: only where freed memory sits."""
    library = _c_library()
    if library is not None:
        library.malloc_trim(0)


@functools.cache
def _c_library() -> Any:
    """The C library, if it has ``malloc_trim`` (glibc), else None; looked up once."""
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("c")
    library = ctypes.CDLL(name) if name else None
    return library if library is not None and hasattr(library, "malloc_trim") else None


def frame_shares(length: int, total: int) -> list[tuple[int, int]]:
    """(start, size) of each of ``total`` environments' shares of a recording's ``length``
    frames: contiguous, in order, sizes within one of each other. Environment i plays only its
    share, so each frame is played by one environment and, over many periods, about equally
    often (to within one part in the share's size), and a worker process caches only its
    environments' frames (`rl.sharded`). With more environments than frames, each plays one
    frame, the frames dealt as evenly."""
    if length >= total:
        edges = [(i * length) // total for i in range(total + 1)]
        return [(a, b - a) for a, b in zip(edges[:-1], edges[1:], strict=True)]
    return [((i * length) // total, 1) for i in range(total)]


MIX_STREAM = 2
"""Spawn key of the link mix's stream under an env's seed (0: frames, 1: channels)."""


def check_link_mix(link_mix: Sequence[int] | None, num_links: int) -> tuple[int, ...] | None:
    """``link_mix`` as sorted distinct whole numbers from 1 to ``num_links`` (None: none);
    ValueError naming the bad value otherwise."""
    if link_mix is None:
        return None
    values = list(link_mix)
    bad = [
        v for v in values
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or not 1 <= v <= num_links
    ]  # fmt: skip
    if not values or bad:
        raise ValueError(
            f"link mix {values}: pass whole numbers of open link slots from 1 to the env's "
            f"M = channel.num_links = {num_links}"
        )
    return tuple(sorted({int(v) for v in values}))


def periods_played_option(options: dict | None) -> int:
    """``options["periods_played"]`` of a reset: a whole number >= 0, 0 when absent."""
    played = (options or {}).get("periods_played", 0)
    if not (isinstance(played, int | np.integer) and not isinstance(played, bool) and played >= 0):
        raise ValueError(
            f"reset options periods_played={played!r}: pass a whole number >= 0 (the periods "
            "each environment played before this reset)"
        )
    return int(played)


def _is_live(source: str | Path) -> bool:
    return str(source) == "live" or Path(source).suffix == ".xml"


class BatchedRACooperEnv:
    """N environments stepped together in one process, one fusion/head forward per step.

    Vector-env API with same-step autoreset (gymnasium's AutoresetMode.SAME_STEP): when an
    episode ends in `step`, the returned observation is already the next episode's first one
    and ``infos["final_obs"][i]`` holds the last one. Environment i plays its own frames: with
    a recording, its share ``indices[i * len / N : (i + 1) * len / N]`` in order, round and
    round (`frame_shares`), going on across resets from ``options["periods_played"]``; live,
    the N environments share one SUMO run, its periods dealt round-robin. libsumo runs one
    simulation per process: the first live environment of a process runs SUMO in it, every
    later one (while the first is open) in a worker process of its own (`LiveFramesWorker`),
    so several live environments, gymnasium's ``check_env`` and stable-baselines3's
    ``make_vec_env`` work in one process.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}
    render_mode = None

    def __init__(
        self,
        num_envs: int = 1,
        config: SimConfig | None = None,
        source: str | Path = "live",
        detector_path: str | Path | None = None,
        indices: Sequence[int] | None = None,
        seed: int | None = None,
        detector=None,
        shard_of: tuple[int, int] | None = None,
        encodings: str | Path | None = None,
        link_mix: Sequence[int] | None = None,
    ) -> None:
        self.config = config or SimConfig()
        config = self.config
        self.num_envs = num_envs
        self.link_mix = check_link_mix(link_mix, config.channel.num_links)
        """The numbers of open slots an episode draws from (`check_link_mix`), or None: every
        slot open."""
        first, total = shard_of if shard_of is not None else (0, num_envs)
        if not 0 <= first <= total - num_envs:
            raise ValueError(
                f"shard_of={shard_of!r}: environments {first}..{first + num_envs - 1} do not "
                f"lie among {total}; pass (first, total) with first + num_envs <= total"
            )
        if shard_of is not None and _is_live(source):
            raise ValueError(
                f"shard_of with source {source!r}: live environments share one SUMO run and "
                "cannot be split; shard a recording's environments"
            )
        self.shard_of = (first, total)
        """(first, total): these are environments first.. of a vector of total, each with the
        frames and random streams it has there (`rl.sharded`)."""
        self.detector = detector or load_detector(detector_path, config.perception, config.features)
        m, k = config.channel.num_links, config.channel.num_rbs
        p = len(config.channel.power_levels_dbm)
        self.single_observation_space = spaces.Box(
            -OBS_BOUND, OBS_BOUND, (3 * m + m * k + 1,), np.float32
        )
        self.single_action_space = spaces.MultiDiscrete([k] * m + [p] * m)
        self.num_links = m
        self.source, self.indices = source, indices
        self.encodings = encodings
        """Folder of a recording's stored sparse encodings (`rl.encoding_store`), or None."""
        self.sources: list = []
        self._recorded: RecordedFrames | None = None
        self._live: LiveFrames | LiveFramesWorker | None = None
        self.reseed(config.seed if seed is None else seed)
        self.periods = CollaborativePeriods(
            config,
            self.detector,
            num_envs,
            self.channels[0].power_levels_w,
            self.channels[0].noise_w,
        )
        self.episode_return = np.zeros(num_envs)
        self.episode_length = np.zeros(num_envs, dtype=np.int64)
        self.open_links = np.full(num_envs, m, dtype=np.int64)
        """Slots each env's episode opened (M without a mix). Shape [N]."""

    def reseed(self, seed: int, periods_played: int = 0) -> None:
        """Restart every random stream from ``seed`` (one SeedSequence). A recording's frame
        sequences go on from ``periods_played``: each environment plays its share of the
        frames (`frame_shares`) as if it had played that many periods since its first one,
        so a run that resets between blocks of training (`rl.ppo`) still walks the whole
        recording. A live source's frames follow the SUMO run of ``seed``."""
        config = self.config
        first, total = self.shard_of
        frame_seq, channel_seq = np.random.SeedSequence(seed).spawn(2)
        if _is_live(self.source):
            net = BUNDLED_NET if str(self.source) == "live" else Path(self.source)
            if isinstance(self._live, LiveFramesWorker):
                self._live.restart(frame_seq)
            else:
                self.close()
                if sumo_running_here():  # another live env holds this process's libsumo
                    self._live = LiveFramesWorker(config, net, self.detector)
                    self._live.restart(frame_seq)
                else:
                    self._live = LiveFrames(config, net, self.detector, frame_seq)
            self.sources = [self._live] * self.num_envs
        else:
            # The frames and their cached encodings stay: only the cursors restart.
            if self._recorded is None:
                store = None
                if self.encodings is not None:
                    store = EncodingStore(Path(self.encodings), self.detector, config)
                self._recorded = RecordedFrames(
                    config, Path(self.source), self.detector, self.indices, store
                )
            frames = self._recorded
            self.sources = [
                _Cursor(frames, start, size, periods_played)
                for start, size in frame_shares(len(frames.indices), total)[first:][: self.num_envs]
            ]
        self.channels = [
            V2IChannel(config.channel, config.timing.substep_s, np.random.default_rng(seq))
            for seq in channel_seq.spawn(total)[first : first + self.num_envs]
        ]
        # The seed's third child: spawn(2) above is its first two, so nothing else moves.
        mix_seq = np.random.SeedSequence(seed, spawn_key=(MIX_STREAM,))
        self._mix_rngs = [
            np.random.default_rng(seq)
            for seq in mix_seq.spawn(total)[first : first + self.num_envs]
        ]

    def _start(self, env_ids: Sequence[int]) -> None:
        config = self.config
        channels, encoded, gts = [], [], []
        for env in env_ids:
            frame = self.sources[env].next()
            mask, frame_encoded = frame.mask, frame.encoded
            if self.link_mix is not None:
                opened = int(self._mix_rngs[env].choice(self.link_mix))
                self.open_links[env] = opened
                mask = np.asarray(mask, dtype=bool) & (np.arange(len(mask)) < opened)
                # The closed slots' features stay in the frame, never sent: a CAV's cells are
                # read only once sent, and a padded slot never sends (`apply`).
                frame_encoded = frame_encoded._replace(
                    cav_mask=frame_encoded.cav_mask & torch.from_numpy(mask)
                )
            channel = self.channels[env]
            channel.begin_period(
                frame.ids, frame.x_m, frame.y_m, frame.speed_mps, frame.rsu_xy_m, mask
            )
            channels.append(
                draw_period_channel(
                    channel,
                    mask,
                    config.timing.steps_per_period,
                    config.timing.substeps_per_step,
                )
            )
            encoded.append(frame_encoded)
            gts.append(frame.gt_boxes)
        # One source kind per env: recorded frames under max fusion are all sparse.
        if isinstance(encoded[0], SparseEncoding):
            self.periods.start_sparse(env_ids, channels, encoded, gts)
        else:
            batch = EncodedBatch(*(torch.cat(parts) for parts in zip(*encoded, strict=True)))
            self.periods.start(env_ids, channels, batch, gts)
        self.episode_return[list(env_ids)] = 0.0
        self.episode_length[list(env_ids)] = 0

    def observations(self) -> np.ndarray:
        obs = self.periods.observations(VALUE_SCALE)
        return np.clip(obs, -OBS_BOUND, OBS_BOUND)

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start a period in every env; ``seed`` restarts all streams (see `reseed`), the
        recording's frames from ``options["periods_played"]`` (0 when not given)."""
        if seed is not None:
            self.reseed(seed, periods_played_option(options))
        self._start(range(self.num_envs))
        return self.observations(), {}

    def apply(self, actions: np.ndarray):
        """One step of every env from joint actions [N, 2M] (RBs then powers); padded links
        stay silent. No autoreset: see `step`."""
        actions = np.asarray(actions, dtype=np.int64).reshape(self.num_envs, -1)
        m = self.num_links
        rb, power = actions[:, :m].copy(), actions[:, m:]
        rb[~self.periods.cav_mask.numpy()] = NO_RB
        return self.periods.step(rb, power)

    def step(self, actions: np.ndarray):
        result = self.apply(actions)
        self.episode_return += result.reward
        self.episode_length += 1
        obs = self.observations()
        done = result.terminated | result.truncated
        infos: dict[str, Any] = {
            "reward_terms": {"rate": result.rate_term, "det_loss_drop": result.det_loss_drop},
            "det_loss": result.det_loss,
            "cells_sent": result.cells_sent,
        }
        if done.any():
            ended = np.flatnonzero(done)
            infos["final_obs"] = obs.copy()
            infos["episode_return"] = np.where(done, self.episode_return, np.nan)
            infos["episode_length"] = np.where(done, self.episode_length, 0)
            self._start(list(ended))
            obs[ended] = self.observations()[ended]
        return obs, result.reward.astype(np.float64), result.terminated, result.truncated, infos

    def close(self) -> None:
        for source in {id(s): s for s in self.sources}.values():
            source.close()
        self.sources = []
        self._recorded = None
        self._live = None


class RACooperEnv(gym.Env):
    """Single gymnasium environment (one period per episode) over `BatchedRACooperEnv`.

    ``render_mode="rgb_array"`` (what stable-baselines3's ``make_vec_env`` asks for): `render`
    returns the RSU's confidence map C_0^t (Eq. 3) as a grey image, uint8 [X, Y, 3], 255 where
    the RSU is sure of a vehicle; one image a decision step (``metadata["render_fps"]``).
    """

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(
        self,
        config: SimConfig | None = None,
        source: str | Path = "live",
        detector_path: str | Path | None = None,
        indices: Sequence[int] | None = None,
        seed: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        super().__init__()
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r}: unknown; known: "
                f"{', '.join(self.metadata['render_modes'])} or None"
            )
        self.render_mode = render_mode
        self._batched = BatchedRACooperEnv(
            1,
            config=config,
            source=source,
            detector_path=detector_path,
            indices=indices,
            seed=seed,
        )
        self.observation_space = self._batched.single_observation_space
        self.action_space = self._batched.single_action_space
        # One image a decision step, in simulated time.
        step_ms = self._batched.config.timing.step_ms
        self.metadata = {**self.metadata, "render_fps": 1000 / step_ms}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._batched.reseed(seed, periods_played_option(options))
        self._batched._start([0])
        return self._batched.observations()[0], {}

    def step(self, action):
        batched = self._batched
        result = batched.apply(np.asarray(action).reshape(1, -1))
        info = {
            "reward_terms": {
                "rate": float(result.rate_term[0]),
                "det_loss_drop": float(result.det_loss_drop[0]),
            },
            "det_loss": float(result.det_loss[0]),
            "cells_sent": result.cells_sent[0],
        }
        obs = batched.observations()[0]
        return (
            obs,
            float(result.reward[0]),
            bool(result.terminated[0]),
            bool(result.truncated[0]),
            info,
        )

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        confidence = self._batched.periods.rsu_confidence[0].numpy()
        grey = np.round(255 * np.clip(confidence, 0.0, 1.0)).astype(np.uint8)
        return np.repeat(grey[:, :, None], 3, axis=2)

    def close(self) -> None:
        self._batched.close()


def register() -> None:
    """Register ``racooper_sumo/RACooper-v0`` with gymnasium (idempotent)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="racooper_sumo.rl.env:RACooperEnv")


register()
