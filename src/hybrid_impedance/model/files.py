"""Files the toolkit reads and writes: every file read from a user's path through one opener,
and written whole or not at all, with the user's umask, never through a link.

* :func:`open_input` (and :func:`read_input`, :func:`read_text_input`) opens every file the
  toolkit reads from a user's path (scenario, tuning and study files, saved results, URDF
  files and their meshes) and refuses, before reading a byte, anything that is not a regular
  file (a folder, a FIFO, a device, a socket; a symbolic link is followed, so a link to
  ``/dev/zero`` is refused by its target) and any file larger than the limit of its
  :class:`Kind` (:data:`TOML`, :data:`JSON`, :data:`RESULT`, :data:`URDF`, :data:`MESH`).
  It opens with ``O_NONBLOCK``, so that a FIFO never blocks the open, and checks with
  ``fstat`` on the open descriptor, so that the file checked is the file read.
  :func:`read_toml` parses a :data:`TOML` file read so.
* :class:`atomic_write` writes a file under a temporary name (``.NAME.XXXXXXXX.part``) in the
  same folder and moves it onto its name only once every byte is written and synced; on any
  failure (a full disk, an interrupt) the temporary file is removed and an existing file of
  that name is left as it was. The file is created with mode 0666 less the process's umask,
  like any file ``open()`` creates. A name that is not a regular file (a device such as
  ``/dev/null``, a FIFO, a socket, a folder) is refused before anything is written: the move
  would replace the node itself (as root, ``/dev/null`` became a file).
* :func:`open_regular` opens a file the toolkit keeps open or appends to (a sweep's lock, its
  checkpoint) without following a symbolic link, and refuses anything that is not a regular
  file, so a link planted in an output folder never has its target truncated.
"""

from __future__ import annotations

import errno
import os
import secrets
import stat
import sys
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO

from .errors import Argument, ParameterError, ResourceLimitError, UnsafeFileError

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

__all__ = ["JSON", "Kind", "MESH", "RESULT", "SCRIPT", "TOML", "URDF", "atomic_write", "open_input",
           "open_regular", "read_input", "read_text_input", "read_toml", "writable_folder",
           "write_all"]

_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)
MiB = 1 << 20


@dataclass(frozen=True)
class Kind:
    """A kind of file the toolkit reads, with the largest size it reads of it.

    Parameters
    ----------
    what : what the file is, for the messages ("a scenario or study TOML file").
    limit : the largest file read, bytes.
    fix : what to do about a larger file, for the message.
    """

    what: str
    limit: int
    fix: str


TOML = Kind("a TOML file (scenario, tuning or study)", 1 * MiB,
            "a scenario, tuning or study file is a few kilobytes; give that file")
JSON = Kind("a JSON scenario or metadata file", 16 * MiB,
            "give a file written by Scenario.to_dict() or by the toolkit")
RESULT = Kind("a saved result (.npz)", 4096 * MiB,
              "split the run (a shorter --duration), or load the arrays with numpy.load")
URDF = Kind("a URDF file", 64 * MiB, "give the robot's URDF (XML text, a few megabytes at most)")
MESH = Kind("a mesh file", 512 * MiB, "simplify the mesh (a viewer needs far fewer triangles)")
SCRIPT = Kind("a Python script", 16 * MiB, "split the script into modules")

_KINDS_OF_NODE = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                  (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                  (stat.S_ISSOCK, "a socket"))


def _not_regular(path: Path, mode: int, kind: Kind) -> UnsafeFileError:
    what = next((name for test, name in _KINDS_OF_NODE if test(mode)), "not a regular file")
    link = f" (a link to {os.path.realpath(path)})" if os.path.islink(path) else ""
    return UnsafeFileError(f"{path}{link} is {what}, not a regular file; give the path of "
                           f"{kind.what}")


def _too_large(path: Path, size: int | None, kind: Kind) -> ResourceLimitError:
    found = f"is {size / MiB:.1f} MiB" if size is not None else "holds more"
    return ResourceLimitError(f"{path} {found}; {kind.what} is read up to "
                              f"{kind.limit / MiB:g} MiB: {kind.fix}")


def open_input(path: str | Path, kind: Kind) -> BinaryIO:
    """The file at ``path`` (a link is followed) opened for reading in binary, after checking
    that it is a regular file of at most ``kind.limit`` bytes; nothing is read before.

    Raises
    ------
    FileNotFoundError
        If there is no file at ``path`` (other ``OSError`` as ``os.open`` raises them).
    UnsafeFileError
        If ``path`` is (or links to) a folder, a FIFO, a device or a socket.
    ResourceLimitError
        If the file is larger than ``kind.limit``.
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | _NONBLOCK)
    except OSError:
        try:
            mode = os.stat(path).st_mode            # a socket cannot be opened at all
        except OSError:
            mode = None
        if mode is not None and not stat.S_ISREG(mode):
            raise _not_regular(path, mode, kind) from None
        raise
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise _not_regular(path, info.st_mode, kind)
        if info.st_size > kind.limit:
            raise _too_large(path, info.st_size, kind)
        if _NONBLOCK:
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_input(path: str | Path, kind: Kind) -> bytes:
    """Every byte of the file at ``path``, opened by :func:`open_input`; a file that holds more
    than ``kind.limit`` bytes while it is read (one that grows, or a ``/proc`` file whose size
    says 0) is refused too.

    Raises
    ------
    As :func:`open_input`.
    """
    with open_input(path, kind) as handle:
        data = handle.read(kind.limit + 1)
    if len(data) > kind.limit:
        raise _too_large(Path(path), None, kind)
    return data


def read_text_input(path: str | Path, kind: Kind) -> str:
    """The UTF-8 text of the file at ``path`` (:func:`read_input`).

    Raises
    ------
    ParameterError
        If the file is not UTF-8 text (and as :func:`open_input`).
    """
    try:
        return read_input(path, kind).decode("utf-8")
    except UnicodeDecodeError as err:
        raise ParameterError(f"{path} is not UTF-8 text (byte {err.start}); give "
                             f"{kind.what}") from None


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


def read_toml(path: str | Path) -> dict[str, Any]:
    """The TOML document at ``path`` (a :data:`TOML` file read by :func:`read_input`).

    Raises
    ------
    ParameterError
        In one line naming ``path``: not UTF-8, not TOML, or nested so deep that the parser
        gives up (tables nested thousands of levels deep).
    """
    text = read_text_input(path, TOML)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"{path} is not TOML: {err}") from None
    except RecursionError:
        raise ParameterError(f"{path} nests tables or lists too deeply for the TOML parser; "
                             "a scenario, tuning or study file nests a few levels") from None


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
        try:
            mode = os.lstat(self.path).st_mode
        except FileNotFoundError:
            mode = stat.S_IFREG
        if not (stat.S_ISREG(mode) or stat.S_ISLNK(mode)):
            what = next((name for test, name in _KINDS_OF_NODE if test(mode)), "a special file")
            raise UnsafeFileError(f"{self.path} is {what}, not a regular file; write to "
                                  "another name (the toolkit replaces the file it writes)")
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


def writable_folder(folder: str | Path, argument: str = "out") -> Path:
    """Create ``folder`` (given as the keyword ``argument``) if needed and check that files can
    be written into it, before any work starts: a folder that is a file, a name longer than the
    file system allows, or one that cannot be written, is a
    :class:`~hybrid_impedance.model.errors.ParameterError` naming it (its ``field``
    ``argument``) and the fix."""
    import tempfile  # here: the command line imports this module at once

    folder = Path(folder)
    named = Argument(argument, str(folder))
    try:
        if folder.exists() and not folder.is_dir():
            raise ParameterError(named, " is a file, not a folder; give a folder",
                                 field=argument, value=str(folder))
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as err:
        fix = ("give a shorter name" if err.errno == errno.ENAMETOOLONG
               else "choose a folder you can write to")
        raise ParameterError("cannot write into ", named, f" ({err.strerror or err}); {fix}",
                             field=argument, value=str(folder)) from None
    return folder
