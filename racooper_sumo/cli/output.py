"""Output folders and files, claimed or checked before a command runs."""

from __future__ import annotations

import os
from pathlib import Path


class OutputFolder:
    """An output folder claimed before any simulation starts.

    Entering creates the folder (and missing parents), proves it writable, and, with ``lock``,
    holds an exclusive lock on a file in it so that two commands never write into one folder
    at once (the second is refused). Leaving removes the lock file, and, when the command
    failed, the folders it created (when empty), so a refused or failed command leaves nothing.
    """

    LOCK_NAME = ".racooper-sumo.lock"

    def __init__(self, path: Path, option: str = "--out", lock: bool = True) -> None:
        self.path, self.option, self.lock = path, option, lock
        self._created: list[Path] = []
        self._handle = None

    def _refuse(self, why: str) -> ValueError:
        return ValueError(f"{self.option} {self.path}: {why}")

    def __enter__(self) -> Path:
        import fcntl
        import tempfile

        path = self.path
        try:
            if path.exists() and not path.is_dir():
                raise self._refuse("exists and is not a folder; pass a folder path")
            probe = path
            while not probe.exists() and probe != probe.parent:
                self._created.append(probe)
                probe = probe.parent
            path.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(prefix=".write-test-", dir=path)
            os.close(fd)
            os.unlink(name)
            if self.lock:
                self._handle = open(path / self.LOCK_NAME, "a")  # noqa: SIM115 (held open)
        except OSError as exc:
            self._remove_created()
            raise self._refuse(
                f"cannot write there ({exc.strerror or exc}); pass a writable folder"
            ) from None
        except ValueError:
            self._remove_created()
            raise
        if self._handle is not None:
            try:
                fcntl.flock(self._handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                self._handle.close()
                self._handle = None
                raise self._refuse(
                    "another racooper-sumo command is writing into it; wait for it to end or "
                    "pass another folder"
                ) from None
        return path

    def probe(self) -> None:
        """Check the folder could be written now, and leave nothing behind."""
        self.__enter__()
        self._remove_created()

    def __exit__(self, exc_type, exc, traceback) -> None:
        if self._handle is not None:
            (self.path / self.LOCK_NAME).unlink(missing_ok=True)
            self._handle.close()
            self._handle = None
        if exc_type is not None:
            self._remove_created()

    def _remove_created(self) -> None:
        for folder in self._created:  # deepest first
            try:
                folder.rmdir()
            except OSError:
                break


def check_output_file(path: Path, option: str) -> None:
    """Refuse an output file path that could not be written, leaving nothing behind."""
    if path.is_dir():
        raise ValueError(f"{option} {path}: is a folder; pass a file path")
    OutputFolder(path.parent, option, lock=False).probe()
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"{option} {path}: not writable; pass a writable file path")
