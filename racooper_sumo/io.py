"""Result files written atomically: a reader never sees a half-written file."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

import pandas as pd


def _default_file_mode() -> int:
    """0666 less the umask: the mode ``open(path, "w")`` gives a new file. ``mkstemp``'s
    temporary files are created readable by their owner only; each gets this mode before
    its rename, so results stay readable by others."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _write_atomic(path: str | Path, binary: bool, write: Callable[[IO], None]) -> Path:
    """Call ``write`` on a temporary file beside ``path`` (flushed to disk), give it the default
    mode, then rename it to ``path``; on any error the temporary file is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        mode = "wb" if binary else "w"
        kwargs = {} if binary else {"newline": "", "encoding": "utf-8"}
        with os.fdopen(fd, mode, **kwargs) as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp_name, _default_file_mode())
        os.replace(tmp_name, path)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
    return path


def write_csv_atomic(frame: pd.DataFrame, path: str | Path) -> Path:
    """Write ``frame`` to ``path`` through a temporary file in the same folder, then rename."""
    return _write_atomic(path, False, lambda handle: frame.to_csv(handle, index=False))


def torch_save_atomic(obj: object, path: str | Path) -> Path:
    """``torch.save`` through a temporary file in the same folder, then rename."""
    import torch

    return _write_atomic(path, True, lambda handle: torch.save(obj, handle))


def write_json_atomic(obj: object, path: str | Path) -> Path:
    """Write ``obj`` as indented JSON to ``path`` through a temporary file, then rename."""
    import json

    def write(handle) -> None:
        json.dump(obj, handle, indent=2, allow_nan=False)
        handle.write("\n")

    return _write_atomic(path, False, write)


def write_text_atomic(text: str, path: str | Path) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same folder, then rename."""
    return _write_atomic(path, False, lambda handle: handle.write(text))
