"""V2X-Sim 2.0 on disk in one import: recordings written (`perception.recording`), any folder of
the layout read (`perception.v2xsim`), the layout itself (`perception.v2xsim_layout`) and a
recording's stored voxels (`perception.voxel_cache`).

The package imports each name from the module that defines it; this one keeps the names users
import from ``racooper_sumo.perception.datasets`` (README, tests, notebooks).
"""

from racooper_sumo.perception.recording import RecordingWriter, record, write_recording
from racooper_sumo.perception.v2xsim import (
    FrameInfo,
    LoadedFrame,
    V2XSimDataset,
    loaded_frame,
    read_provenance,
    recording_sumo_seeds,
)
from racooper_sumo.perception.v2xsim_layout import RECORDING_FILE, DatasetError
from racooper_sumo.perception.voxel_cache import FORMAT_VERSION

__all__ = [
    "FORMAT_VERSION",
    "RECORDING_FILE",
    "DatasetError",
    "FrameInfo",
    "LoadedFrame",
    "RecordingWriter",
    "V2XSimDataset",
    "loaded_frame",
    "read_provenance",
    "record",
    "recording_sumo_seeds",
    "write_recording",
]
