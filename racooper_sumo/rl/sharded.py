"""A recording's batched environments split over worker processes, one core each.

`ShardedRACooperEnv` is the vector env `BatchedRACooperEnv` is (same spaces, same same-step
autoreset, the same ``infos``), its N environments dealt to W worker processes in contiguous
shards (`BatchedRACooperEnv(shard_of=...)`): environment i plays the frames and random streams
it has in one process. A step sends every shard its actions, then collects the answers, so the
shards' periods run at once, one torch thread each. The learner's process waits meanwhile:
on a 2-core machine, 2 workers take the environment's half of a training step onto both cores.

Numbers: every environment draws what it draws in one process, but a batch of E environments
runs its fusion and heads as matrix products over the rows of all E, and BLAS sums a few rows
in another order than many (differences of 1e-7 in a reward). So the same seed gives the same
numbers at the same number of workers; ``workers=1`` is `BatchedRACooperEnv` itself, in this
process. Live SUMO sources share one simulation across environments and are not sharded.

The workers are fresh interpreters (``python -c``), like `rl.env.LiveFramesWorker`, talking
over a socket pair; an error in a worker is raised here with its message (a ValueError as a
ValueError, so the command line reports bad input in one line).
"""

from __future__ import annotations

from collections.abc import Sequence
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium.vector import AutoresetMode

from racooper_sumo.config import SimConfig
from racooper_sumo.perception.detector import load_detector
from racooper_sumo.rl.env import (
    BatchedRACooperEnv,
    _is_live,
    _recv,
    _send,
    close_worker,
    detector_from_message,
    detector_message,
    serve,
    spawn_worker,
)


def shard_sizes(num_envs: int, workers: int) -> list[int]:
    """Environments of each of ``workers`` shards, as even as possible, the larger first."""
    return [(w + 1) * num_envs // workers - w * num_envs // workers for w in range(workers)][::-1]


def worker_main(fd: int) -> None:
    """Entry of a worker process: builds its shard from the first message, then serves
    ``reset`` / ``step`` / ``close``."""
    import signal

    def _stop(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, _stop)
    torch.set_num_threads(1)
    conn = Connection(fd)
    env: BatchedRACooperEnv | None = None
    try:
        num_envs, config, source, indices, seed, shard_of, encodings, link_mix, *message = (
            _recv(conn)
        )
        try:
            detector = detector_from_message(message)
            env = BatchedRACooperEnv(
                num_envs, config, source=source, indices=indices, seed=seed,
                detector=detector, shard_of=shard_of, encodings=encodings, link_mix=link_mix,
            )  # fmt: skip
            _send(conn, ("ok", (env.single_observation_space, env.single_action_space)))
        except Exception as exc:  # reported in the parent, which raises it
            _send(conn, ("error", (type(exc).__name__, str(exc))))
            return
        commands = {"reset": lambda argument: env.reset(*argument), "step": env.step}
        serve(conn, lambda command, argument: commands[command](argument))
    except (EOFError, KeyboardInterrupt):
        pass
    finally:
        if env is not None:
            env.close()


def merge_infos(parts: Sequence[dict[str, Any]], obs: Sequence[np.ndarray]) -> dict[str, Any]:
    """The shards' ``infos`` as one vector env's: arrays joined along the environment axis.

    A key only some shards report this step is filled for the others as `BatchedRACooperEnv`
    fills its own rows that did not end: ``final_obs`` with their observations,
    ``episode_return`` with NaN, ``episode_length`` with 0."""
    missing = {
        "final_obs": lambda o: o.copy(),
        "episode_return": lambda o: np.full(len(o), np.nan),
        "episode_length": lambda o: np.zeros(len(o), dtype=np.int64),
    }
    merged: dict[str, Any] = {}
    for key in dict.fromkeys(k for part in parts for k in part):
        values = []
        for part, shard_obs in zip(parts, obs, strict=True):
            if key in part:
                values.append(part[key])
            elif key in missing:
                values.append(missing[key](shard_obs))
            else:
                raise ValueError(f"shard infos: {key!r} reported by some shards only")
        if isinstance(values[0], dict):
            merged[key] = {k: np.concatenate([v[k] for v in values]) for k in values[0]}
        else:
            merged[key] = np.concatenate(values)
    return merged


class _Worker:
    """One shard's process and its connection."""

    def __init__(self) -> None:
        self.process, self.conn = spawn_worker("racooper_sumo.rl.sharded", "worker_main")

    def send(self, message: Any) -> None:
        try:
            _send(self.conn, message)
        except OSError:
            raise RuntimeError(self._ended()) from None

    def receive(self) -> Any:
        try:
            status, payload = _recv(self.conn)
        except (EOFError, OSError):
            raise RuntimeError(self._ended()) from None
        if status == "error":
            kind, message = payload
            # Bad input (a frame out of range, a bad setting) stays the ValueError it was.
            error = ValueError if kind in ("ValueError", "ConfigError") else RuntimeError
            raise error(f"environment worker: {message}" if error is ValueError else
                        f"environment worker: {kind}: {message}")  # fmt: skip
        return payload

    def _ended(self) -> str:
        return f"environment worker (pid {self.process.pid}) ended unexpectedly"

    def close(self) -> None:
        close_worker(self.conn, self.process)


class ShardedRACooperEnv:
    """``num_envs`` environments of a recording in ``workers`` processes (see the module)."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}
    render_mode = None

    def __init__(
        self,
        num_envs: int,
        config: SimConfig | None = None,
        source: str | Path = "",
        workers: int = 2,
        detector_path: str | Path | None = None,
        indices: Sequence[int] | None = None,
        seed: int | None = None,
        detector=None,
        encodings: str | Path | None = None,
        link_mix: Sequence[int] | None = None,
    ) -> None:
        self._workers: list[_Worker] = []
        if not (isinstance(workers, int) and 1 <= workers <= num_envs):
            raise ValueError(
                f"workers={workers!r}: pass a whole number from 1 to the {num_envs} environments"
            )
        if _is_live(source):
            raise ValueError(
                f"source {source!r}: live environments share one SUMO run and cannot be split "
                "over workers; pass a recording, or one worker"
            )
        self.config = config or SimConfig()
        self.num_envs = num_envs
        self.detector = detector or load_detector(
            detector_path, self.config.perception, self.config.features
        )
        self._sizes = shard_sizes(num_envs, workers)
        seed = self.config.seed if seed is None else seed
        indices = list(indices) if indices is not None else None
        try:
            first = 0
            for size in self._sizes:
                worker = _Worker()
                self._workers.append(worker)
                worker.send(
                    (
                        size, self.config, Path(source), indices, seed, (first, num_envs),
                        encodings, link_mix, *detector_message(self.detector),
                    )
                )  # fmt: skip
                first += size
            spaces = [worker.receive() for worker in self._workers]
        except BaseException:
            self.close()
            raise
        self.single_observation_space, self.single_action_space = spaces[0]

    def _all(self, messages: Sequence[tuple[str, Any]]) -> list[Any]:
        for worker, message in zip(self._workers, messages, strict=True):
            worker.send(message)
        return [worker.receive() for worker in self._workers]

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start a period in every env; ``seed`` restarts all streams and ``options`` go on to
        the shards, as `BatchedRACooperEnv.reset` takes them."""
        answers = self._all([("reset", (seed, options))] * len(self._workers))
        return np.concatenate([obs for obs, _ in answers]), {}

    def step(self, actions: np.ndarray):
        actions = np.asarray(actions, dtype=np.int64).reshape(self.num_envs, -1)
        bounds = np.cumsum([0, *self._sizes])
        answers = self._all(
            [("step", actions[a:b]) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
        )
        obs = [answer[0] for answer in answers]
        joined = [np.concatenate([answer[j] for answer in answers]) for j in range(4)]
        return (*joined, merge_infos([answer[4] for answer in answers], obs))

    def close(self) -> None:
        for worker in self._workers:
            worker.close()
        self._workers = []

    def __del__(self) -> None:
        self.close()


def training_env(
    num_envs: int,
    config: SimConfig,
    source: str | Path,
    workers: int,
    detector_path: str | Path | None = None,
    indices: Sequence[int] | None = None,
    encodings: str | Path | None = None,
    link_mix: Sequence[int] | None = None,
) -> BatchedRACooperEnv | ShardedRACooperEnv:
    """The training vector env: `BatchedRACooperEnv` in this process for one worker, else
    its environments over ``workers`` processes (``link_mix``: `rl.env`'s mix of M)."""
    options = {
        "detector_path": detector_path, "indices": indices, "encodings": encodings,
        "link_mix": link_mix,
    }  # fmt: skip
    if workers == 1:
        return BatchedRACooperEnv(num_envs, config, source=source, **options)
    return ShardedRACooperEnv(num_envs, config, source, workers, **options)
