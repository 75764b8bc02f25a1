"""The study's storage, shared safely by any number of tuners.

What every tuner on one storage (new or existing) is guaranteed: no trial is lost, run twice or
crashes a tuner, and the study ends with exactly the finished trials asked for. How:

* **One lock per storage** (:class:`StorageLock`), taken for each step that reads and then
  writes the study: creating the storage's tables (two tuners on a new SQLite file both created
  them: ``UNIQUE constraint failed: alembic_version``), creating or opening the study and its
  first trial, claiming a trial (counting the finished and running ones, then asking for one,
  so two tuners never ask for the same last trial) and failing stale trials. On SQLite it is an
  ``flock`` on the file ``DB.lock`` next to the database; on PostgreSQL a session advisory lock
  (``pg_advisory_lock``) held on a connection of its own. Both are released by the operating
  system or the server when the holder dies. Other databases are refused: the guarantees are
  made, and tested, on these two.
* **Heartbeats in a thread of their own** (:class:`Heartbeats`), every ``heartbeat`` s for every
  trial this tuner runs, whatever its main thread is doing (asking the sampler, writing the
  plots), so the trial of a live tuner is never failed as stale by another.
* **Owners**: each trial records the tuner that runs it (host, process id and the process's
  start time, :func:`owner`); a running trial whose owner is a process of this host that no
  longer exists is failed at once (a tuner killed and started again), others once their
  heartbeat is older than three heartbeats.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import socket
import sys
import threading
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ...model.errors import TuningError
from ...model.files import open_regular

if sys.platform != "win32":
    import fcntl

__all__ = ["Heartbeats", "StorageLock", "alive", "open_storage", "owner"]

_ADVISORY_KEY = int.from_bytes(hashlib.sha256(b"hybrid_impedance.tune").digest()[:8], "big",
                               signed=True)
"""The PostgreSQL advisory lock's key (one 64-bit number for every tuner of the package)."""


def _describe(err: BaseException) -> str:
    return f"{type(err).__name__}: {' '.join(str(err).split())[:200]}"


class StorageLock:
    """The storage's lock (see the module docstring); ``with lock():`` holds it, waiting for
    it as long as it takes."""

    def __init__(self, url: str) -> None:
        import sqlalchemy

        self.url = url
        try:
            parsed = sqlalchemy.engine.make_url(url)
        except Exception as err:      # SQLAlchemy's ArgumentError for a malformed URL
            raise TuningError(f"--storage {url!r}: {_describe(err)}; give an Optuna database "
                              "URL, e.g. sqlite:///tune.db or "
                              "postgresql+psycopg://user@host/db") from None
        self.backend = parsed.get_backend_name()
        self._file: Path | None = None
        self._engine: Any = None
        if self.backend == "sqlite":
            if parsed.database and parsed.database != ":memory:":
                self._file = Path(parsed.database).with_name(Path(parsed.database).name + ".lock")
        elif self.backend == "postgresql":
            try:
                self._engine = sqlalchemy.create_engine(
                    url, poolclass=sqlalchemy.pool.NullPool)
            except Exception as err:   # no driver (psycopg), a bad option
                raise TuningError(f"--storage {url!r}: {_describe(err)}; install the driver "
                                  "(pip install 'psycopg[binary]') and write "
                                  "postgresql+psycopg://...") from None
        else:
            raise TuningError(f"--storage {url!r}: the tuner shares a storage safely on SQLite "
                              f"and PostgreSQL only, not {self.backend}; give a sqlite:/// or "
                              "postgresql+psycopg:// URL")

    @contextlib.contextmanager
    def __call__(self) -> Iterator[None]:
        if self._engine is not None:
            with self._advisory():
                yield
        elif self._file is not None and sys.platform != "win32":
            fd = open_regular(self._file, os.O_RDWR | os.O_CREAT, "the storage's lock")
            try:
                fcntl.flock(fd, fcntl.LOCK_EX)
                yield
            finally:
                os.close(fd)                  # releases the flock
        else:                                 # an in-memory database: one process
            yield

    @contextlib.contextmanager
    def _advisory(self) -> Iterator[None]:
        import sqlalchemy

        try:
            connection = self._engine.connect()
        except Exception as err:
            raise TuningError(f"--storage {self.url!r}: cannot connect: {_describe(err)}") \
                from None
        with connection:
            connection.execute(sqlalchemy.text("SELECT pg_advisory_lock(:key)"),
                               {"key": _ADVISORY_KEY})
            connection.commit()
            try:
                yield
            finally:
                connection.execute(sqlalchemy.text("SELECT pg_advisory_unlock(:key)"),
                                   {"key": _ADVISORY_KEY})
                connection.commit()


def open_storage(url: str, lock: StorageLock, heartbeat: int, own: bool) -> Any:
    """The Optuna storage at ``url``, its tables created under ``lock``; ``own``: the default
    SQLite file in the output folder (:func:`_write_ahead`)."""
    import optuna

    kwargs = {"connect_args": {"timeout": 60}} if lock.backend == "sqlite" else {}
    try:
        with lock(), warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            rdb = optuna.storages.RDBStorage(url, engine_kwargs=kwargs,
                                             heartbeat_interval=heartbeat,
                                             grace_period=3 * heartbeat)
    except TuningError:
        raise
    except Exception as err:    # SQLAlchemy's errors for a bad URL or an unreachable database
        raise TuningError(f"--storage {url!r}: {_describe(err)}; give an Optuna database URL, "
                          "e.g. sqlite:///tune.db or postgresql+psycopg://user@host/db") \
            from None
    if own:
        _write_ahead(rdb.engine)
    return rdb


def _write_ahead(engine: Any) -> None:
    """Make the default SQLite storage commit without waiting for the disk: a write-ahead log
    and ``synchronous = NORMAL`` on every connection. Optuna commits about 30 times a trial,
    and each commit waiting for the disk took 12 ms here (7.7 s of a 34 s, 20-trial study). A
    killed tuner still loses no committed trial (its writes are the operating system's); a
    power cut may lose the last commits, never the file."""
    from sqlalchemy import event

    def pragmas(connection: Any, _record: Any) -> None:
        cursor = connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.close()

    event.listen(engine, "connect", pragmas)
    engine.dispose()                      # the connections opened so far reconnect with them


def _started(pid: int) -> str | None:
    """The start time of process ``pid`` in clock ticks after boot (Linux), or None."""
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def owner() -> str:
    """This tuner, as its trials record it: ``host/pid/start``."""
    return f"{socket.gethostname()}/{os.getpid()}/{_started(os.getpid())}"


def alive(recorded: str) -> bool:
    """Whether the tuner ``recorded`` by :func:`owner` may still run: False only for a process
    of this host that no longer exists (or whose id a later process has taken)."""
    host, _, rest = recorded.partition("/")
    pid_text, _, start = rest.partition("/")
    if host != socket.gethostname() or not pid_text.isdigit():
        return True                                        # another machine: its heartbeat
    now = _started(int(pid_text))
    if start != "None":
        return now == start
    try:
        os.kill(int(pid_text), 0)
    except ProcessLookupError:
        return False
    except PermissionError:                                 # another user's process
        pass
    return True


class Heartbeats:
    """A thread recording the heartbeat of every trial this tuner runs, every ``interval`` s
    (:meth:`add`, :meth:`discard`); a failed record (the database unreachable for a moment) is
    tried again at the next beat."""

    def __init__(self, storage: Any, interval: float) -> None:
        self._storage, self._interval = storage, interval
        self._trials: set[int] = set()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, name="heartbeats", daemon=True)

    def __enter__(self) -> Heartbeats:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()

    def add(self, trial_id: int) -> None:
        """Beat for ``trial_id`` from now on (recorded at once)."""
        self._storage.record_heartbeat(trial_id)
        with self._lock:
            self._trials.add(trial_id)

    def discard(self, trial_id: int) -> None:
        with self._lock:
            self._trials.discard(trial_id)

    def _beat(self) -> None:
        while not self._stop.wait(self._interval):
            with self._lock:
                trials = sorted(self._trials)
            for trial_id in trials:
                with contextlib.suppress(Exception):
                    self._storage.record_heartbeat(trial_id)
