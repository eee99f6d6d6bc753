"""Recorded frames' sparse encodings kept on disk between runs.

A recorded frame's first visit in training encodes it with the frozen backbone and keeps where
a period reads it (`rl.period.SparseEncoding`): 0.51 s of a core a frame on `data/rec64`, so
a 20,000-episode run over its 2,600 training frames spends about 22 core-minutes encoding,
and every candidate trained on the same recording pays them again. `EncodingStore` keeps each
encoding in a file named by a digest of everything it is made from, so a later run (another
reward, another network, a resumed run, another env process) reads the file instead:

- the frame's input, the packed occupancy of the RSU and each CAV slot and which slots are
  present (`perception.detector.FrameSample`), so the frames' mask and the recording's
  content are in the key, not the recording's name or the frame's index;
- the detector's weights and configuration (its own perception and feature settings,
  `config.perception`, whose sparse-confidence threshold the heads' start reads, and
  `config.features`, whose Q = bits_per_value quantises the CAVs' stored values);
- the source of the code that computes it (`perception`, `rl.period`, `config`) and torch's
  version, so an edited encoder or another build never reads an older file.

A file read is the encoding computed, to the bit (`torch.save` keeps every value and dtype).
Files are written atomically (`io.torch_save_atomic`), so two env processes meeting the same
frame, or a run stopped mid-write, leave either a whole file or none; a file that does not
load (a disk fault) is encoded again and replaced, and a store that cannot be written (a full
disk) warns once and the run goes on encoding. About 2.2 MB a frame at the defaults (5.8 GB
for the 2,615 training and validation frames of `data/rec64`); deleting the folder frees it
and costs only the encoding again.

Why not `joblib.Memory`: it keys a cached call on the decorated function's own source and
its arguments, so an edit to the modules the encoding calls would not reach the key, and the
detector would be hashed at every call rather than once a store; this is one digest and a
`torch.save` a frame.
"""

from __future__ import annotations

import functools
import hashlib
import warnings
from pathlib import Path

import torch

import racooper_sumo
from racooper_sumo.io import torch_save_atomic
from racooper_sumo.perception.detector import FrameSample
from racooper_sumo.perception.model import HeadsStart
from racooper_sumo.rl.period import SparseEncoding

STORE_DIR = "encodings"
"""The store's folder inside a recording (`train` keeps it there)."""

STORE_FORMAT = 1
"""Layout of a stored file (`_as_dict`); part of every key."""


class EncodingStore:
    """Sparse encodings of one detector and perception configuration, in ``folder``."""

    def __init__(self, folder: Path, detector, config) -> None:
        self.folder = Path(folder)
        digest = hashlib.sha256()
        for part in (
            f"format {STORE_FORMAT}",
            f"torch {torch.__version__}",
            code_digest(),
            repr(config.perception),
            repr(config.features),  # Q: the CAVs' values are stored as received
            repr(detector.perception),
            repr(detector.features),
        ):
            digest.update(part.encode())
            digest.update(b"\0")
        for name, tensor in detector.state_dict().items():
            digest.update(name.encode())
            digest.update(str(tensor.dtype).encode())
            digest.update(str(tuple(tensor.shape)).encode())
            digest.update(tensor.detach().cpu().contiguous().numpy().tobytes())
        self._prefix = digest.digest()
        self._unwritable = False

    def path_of(self, sample: FrameSample) -> Path:
        """The file that holds (or will hold) the encoding of ``sample``."""
        digest = hashlib.sha256(self._prefix)
        digest.update(sample.present.astype(bool).tobytes())
        digest.update(sample.voxels_packed.tobytes())
        return self.folder / f"{digest.hexdigest()[:40]}.pt"

    def read(self, path: Path) -> SparseEncoding | None:
        """The encoding stored at ``path``; None where there is none or it does not load."""
        try:
            return _from_dict(torch.load(path, map_location="cpu", weights_only=True))
        except Exception:  # none yet, or a damaged file: encoded again and replaced
            return None

    def write(self, path: Path, encoding: SparseEncoding) -> None:
        """Store ``encoding`` at ``path`` (atomically; the folder made if need be). Where the
        store cannot be written, warn once and store nothing more: the run goes on."""
        if self._unwritable:
            return
        try:
            torch_save_atomic(_as_dict(encoding), path)
        except OSError as exc:
            self._unwritable = True
            warnings.warn(
                f"encoding store {self.folder}: cannot write ({exc.strerror or exc}); the "
                "frames are encoded without being stored from here on",
                stacklevel=2,
            )


def _as_dict(encoding: SparseEncoding) -> dict:
    heads = encoding.heads
    return {
        "cav_confidence": encoding.cav_confidence,
        "cav_mask": encoding.cav_mask,
        "cav_values": encoding.cav_values,
        "rsu_values": encoding.rsu_values,
        "heads_cells": list(heads.cells),
        "heads_inputs": list(heads.inputs),
        "heads_outputs": heads.outputs,
    }


def _from_dict(stored: dict) -> SparseEncoding:
    return SparseEncoding(
        cav_confidence=stored["cav_confidence"],
        heads=HeadsStart(
            tuple(stored["heads_cells"]), tuple(stored["heads_inputs"]), stored["heads_outputs"]
        ),
        cav_mask=stored["cav_mask"],
        cav_values=stored["cav_values"],
        rsu_values=stored["rsu_values"].contiguous(),  # row-major, as `start_sparse` writes it
    )


@functools.cache
def code_digest() -> str:
    """sha256 of the source files an encoding is computed by (every module of
    `racooper_sumo.perception`, `rl.period`, `config`), in name order."""
    package = Path(racooper_sumo.__file__).parent
    files = sorted((package / "perception").glob("*.py")) + [
        package / "rl" / "period.py",
        package / "config.py",
    ]
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()
