"""A city's recording: every RSU's view of each period of one SUMO run (`live.CityScenes`),
written as the scenes of a V2X-Sim 2.0 recording (`perception.recording`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from racooper_sumo.config import SimConfig
from racooper_sumo.live import CityScenes
from racooper_sumo.mobility import sumo_seed_of
from racooper_sumo.perception.recording import (
    RecordingPlan,
    RecordingProgress,
    RecordingWriter,
    recording_plan,
    recording_provenance,
    scene_name,
    write_staged,
)


def record_city(
    config: SimConfig,
    net_path: str | Path,
    rsu_junctions: Sequence[str],
    frames: int,
    out_dir: str | Path,
    scene_frames: int = 100,
    progress: Callable[[RecordingProgress], None] | None = None,
    points: bool = False,
) -> Path:
    """Record ``frames`` periods of SUMO, each perceived by the RSU at every junction of
    ``rsu_junctions`` (two or more), as one V2X-Sim layout (`perception.recording.record`'s
    files, scenes and seeds, `recording_plan`).

    SUMO scene s gives one recording scene per RSU r, ``scene_<s>_rsu<r>``
    (`perception.recording.scene_name`), the RSU's frames of that run, its scenes listed in the
    provenance with their junction. A CAV holds a slot at the RSU it is associated with
    (`live.CityScenes`, handover margin ``traffic.handover_margin_db``); the RSU's pose is its
    agent 0, so `train --data` and the recorded-frame evaluation read each scene as a
    single-RSU period around that junction (no inter-RSU interference: a recording holds no
    other RSU's allocation). Scenes of one SUMO run are consecutive, so a split by whole scenes
    separates runs except at its borders. Each RSU has its own LiDAR noise stream (the plan's
    LiDAR child spawns one per RSU). The same configuration gives byte-identical files, written
    atomically (`perception.recording.write_staged`). Returns ``out_dir``.
    """
    junctions = tuple(rsu_junctions)
    if len(junctions) < 2:
        raise ValueError(
            f"rsu_junctions={junctions!r}: a city records two or more RSUs; record one with "
            "perception.recording.record"
        )
    plan = recording_plan(config, frames, scene_frames)
    net_path = Path(net_path)
    # The city's run gets the scene child's SUMO seed as an int (`live.CityScenes`), from
    # which SUMO's own is derived again.
    sumo_seeds = [sumo_seed_of(child) for child in plan.scene_seqs]
    scenes = [
        {
            "name": scene_name(s, r),
            "sumo_seed": sumo_seed_of(sumo_seeds[s]),
            "frames": length,
            "rsu_junction": junction,
        }
        for s, length in enumerate(plan.scene_lengths)
        for r, junction in enumerate(junctions)
    ]
    city = {"periods": frames, "rsu_junctions": list(junctions)}
    provenance = recording_provenance(
        config, net_path, frames * len(junctions), scene_frames, scenes, city
    )

    def fill(writer: RecordingWriter) -> None:
        _record_scenes(config, net_path, junctions, plan, sumo_seeds, writer, progress)

    return write_staged(
        out_dir, provenance, net_path, config, fill, points=points, interleaved=True
    )


def _record_scenes(
    config: SimConfig,
    net_path: Path,
    junctions: tuple[str, ...],
    plan: RecordingPlan,
    sumo_seeds: list[int],
    writer: RecordingWriter,
    progress: Callable[[RecordingProgress], None] | None,
) -> None:
    """`record_city`'s scenes: one SUMO run per scene, every RSU's view of each period."""
    rngs = [np.random.default_rng(child) for child in plan.lidar_seq.spawn(len(junctions))]
    done, total = 0, sum(plan.scene_lengths)
    for scene_index, (sumo_seed, length) in enumerate(
        zip(sumo_seeds, plan.scene_lengths, strict=True)
    ):
        names = [scene_name(scene_index, r) for r in range(len(junctions))]
        with CityScenes(config, net_path, junctions, None, sumo_seed, rngs) as scenes:
            for _ in range(length):
                snapshot, selections, _ = scenes.select(config.timing.period_s)
                for name, sensors, selection, rng in zip(
                    names, scenes.sensors, selections, rngs, strict=True
                ):
                    writer.add_frame(name, sensors.perceive(snapshot, selection, rng))
                done += 1
                if progress is not None:
                    progress(RecordingProgress(done, total, names[0]))
        for name in names:
            writer.end_scene(name)
