"""An exclusive lock on a sweep's output folder, so two sweeps never write one checkpoint.

The lock is ``fcntl.flock`` on ``DIR/.lock``, taken without waiting and held for the whole
sweep; the holder writes its process id into the file, so a refused sweep can say who holds it.
The kernel releases the lock when the holder exits, however it exits (also on SIGKILL), so a
stale lock never blocks a folder. The file itself stays: removing it would let two processes lock
two different files of the same name. The lock file is opened without following a symbolic
link, and refused if it is not a regular file (:func:`~hybrid_impedance.model.files.
open_regular`): a link planted as ``.lock`` never has its target truncated. Windows has no
``flock``: there sweeps run unlocked.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from pathlib import Path

from ...model.errors import FolderInUseError
from ...model.files import open_regular, write_all

if sys.platform != "win32":
    import fcntl

__all__ = ["LOCK", "hold_folder"]

LOCK = ".lock"
"""Name of the lock file in the output folder."""


def _holder(fd: int) -> str:
    """Who holds the lock: the process id the holder wrote, if it has already written it."""
    text = os.pread(fd, 32, 0).decode(errors="replace").strip()
    return f"process {text}" if text.isdigit() else "another process"


@contextlib.contextmanager
def hold_folder(folder: Path) -> Iterator[None]:
    """Hold ``folder``'s lock for the duration of the ``with`` block.

    Raises
    ------
    FolderInUseError
        At once if another process holds it; the message names that process.
    UnsafeFileError
        If ``.lock`` is a symbolic link or not a regular file.
    """
    if sys.platform == "win32":
        yield
        return
    fd = open_regular(folder / LOCK, os.O_RDWR | os.O_CREAT, "the sweep's lock")
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise FolderInUseError(
                f"{folder} is in use by another sweep ({_holder(fd)} holds {folder / LOCK}): "
                "wait for it to finish or stop it, or give another output folder") from None
        os.ftruncate(fd, 0)
        write_all(fd, f"{os.getpid()}\n".encode())
        try:
            yield
        finally:
            os.ftruncate(fd, 0)
    finally:
        os.close(fd)
