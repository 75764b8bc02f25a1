"""Files the toolkit writes: written whole or not at all, with the user's umask, never through a
link.

* :class:`atomic_write` writes a file under a temporary name (``.NAME.XXXXXXXX.part``) in the
  same folder and moves it onto its name only once every byte is written and synced; on any
  failure (a full disk, an interrupt) the temporary file is removed and an existing file of
  that name is left as it was. The file is created with mode 0666 less the process's umask,
  like any file ``open()`` creates.
* :func:`open_regular` opens a file the toolkit keeps open or appends to (a sweep's lock, its
  checkpoint) without following a symbolic link, and refuses anything that is not a regular
  file, so a link planted in an output folder never has its target truncated.
"""

from __future__ import annotations

import os
import secrets
import stat
from pathlib import Path
from types import TracebackType
from typing import BinaryIO

from .errors import UnsafeFileError

__all__ = ["atomic_write", "open_regular", "write_all"]

_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)


def open_regular(path: Path, flags: int, what: str) -> int:
    """``os.open(path, flags)`` (mode 0666 less the umask when it creates the file), refusing a
    symbolic link or anything but a regular file; returns the file descriptor.

    Parameters
    ----------
    path : the file.
    flags : ``os.O_*`` flags (``O_NOFOLLOW`` and ``O_NONBLOCK`` are added: a FIFO never blocks
        the open).
    what : what the file is, for the message (e.g. "the sweep's lock").

    Raises
    ------
    UnsafeFileError
        If ``path`` is a symbolic link, a folder, a FIFO, a device or a socket.
    """
    try:
        fd = os.open(path, flags | _NOFOLLOW | _NONBLOCK, 0o666)
    except OSError as err:
        if os.path.islink(path):
            raise UnsafeFileError(f"{path} ({what}) is a symbolic link; remove it (the "
                                  "toolkit creates this file itself and never follows a link "
                                  "here)") from None
        if os.path.isdir(path):
            raise UnsafeFileError(f"{path} ({what}) is a folder, not a file; remove or "
                                  "rename it") from None
        raise err
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise UnsafeFileError(f"{path} ({what}) is not a regular file; remove it (the toolkit "
                              "creates this file itself)")
    if _NONBLOCK:
        os.set_blocking(fd, True)
    return fd


def write_all(fd: int, data: bytes) -> None:
    """Write every byte of ``data`` to ``fd`` (``os.write`` may write fewer)."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


class atomic_write:  # noqa: N801 (used like open())
    """``with atomic_write(path) as handle:`` writes a binary file under a temporary name in
    the same folder and moves it onto ``path`` only when the block succeeds (see the module
    docstring); the temporary file is removed on every failure path."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._name = ""

    def __enter__(self) -> BinaryIO:
        while True:
            name = self.path.parent / f".{self.path.name}.{secrets.token_hex(4)}.part"
            try:
                fd = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW, 0o666)
                break
            except FileExistsError:
                continue
        self._name = str(name)
        try:
            self._handle: BinaryIO = os.fdopen(fd, "wb")
        except BaseException:
            os.close(fd)
            os.unlink(self._name)
            raise
        return self._handle

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> None:
        try:
            try:
                if kind is None:
                    self._handle.flush()
                    os.fsync(self._handle.fileno())
            finally:
                self._handle.close()
            if kind is None:
                os.replace(self._name, self.path)
        except BaseException:
            _remove(self._name)
            raise
        if kind is not None:
            _remove(self._name)


def _remove(name: str) -> None:
    """Remove a temporary file, if it is still there."""
    try:
        os.unlink(name)
    except FileNotFoundError:
        pass
