"""The default executor: a local process pool whose workers never outlive the sweep.

Workers are spawned (``spawn`` start method, safe in a process that already runs threads) and
bound to the main process in the pool's initializer:

* they ignore SIGINT and SIGTERM, so a Ctrl-C in the terminal or a SIGTERM to the whole process
  group reaches only the main process, which then stops the pool (:func:`owned_pool`);
* on Linux, ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` has the kernel kill a worker as soon as the
  main process dies, even by SIGKILL;
* everywhere, a watchdog thread exits the worker once its parent process id changes (the main
  process died and the worker was re-parented), within :data:`WATCH_PERIOD`.

A spawned worker imports the main script again (as ``__mp_main__``), so a script that starts a
pool at its top level, outside ``if __name__ == "__main__":``, would start it again in every
worker; :func:`refuse_unguarded_main` finds such a call in the script's source before any
process starts and refuses it in one line naming the script, its line and the fix.

The ``multiprocessing`` resource tracker that ``spawn`` starts exits by itself once the main
process and every worker are gone (it reads a pipe they all hold open), so it does not linger
either.
"""

from __future__ import annotations

import ast
import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from types import FrameType

from ...model.errors import HybridImpedanceError, ResourceLimitError, UnsupportedError
from ...model.files import SCRIPT, MiB, read_input
from ...model.resources import format_size, memory_limit

__all__ = ["WATCH_PERIOD", "WORKER_MEMORY", "available_cores", "check_workers", "owned_pool",
           "process_pool", "refuse_unguarded_main"]

WORKER_MEMORY = 250 * MiB
"""Memory of one spawned worker, bytes (measured: 240 MB resident after importing the
package and running the thesis scenario)."""

WATCH_PERIOD = 0.5
"""Seconds between two checks of a worker's watchdog that its main process is alive."""

_PR_SET_PDEATHSIG = 1


def available_cores() -> int:
    """Cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def check_workers(workers: int | None) -> None:
    """Refuse ``workers`` local processes (default one per core) whose memory is above the
    memory limit (:func:`~hybrid_impedance.model.resources.memory_limit`), before any starts:
    ``--workers 100000`` would spawn a process per point or trial in flight.

    Raises
    ------
    ResourceLimitError
        With the count, the memory they need, the limit and how to lower or raise it.
    """
    count = workers or available_cores()
    allowed, source = memory_limit()
    if count * WORKER_MEMORY > allowed:
        raise ResourceLimitError(
            f"{count} worker processes need about {format_size(count * WORKER_MEMORY)} "
            f"({format_size(WORKER_MEMORY)} each), above the limit of {format_size(allowed)} "
            f"({source}); give fewer workers (--workers), or raise the limit with "
            "HI_MEMORY_LIMIT (e.g. HI_MEMORY_LIMIT=64G)")


def _die_with_parent() -> None:
    """Ask the kernel to SIGKILL this process when its parent dies (Linux only; elsewhere, and
    if the call fails, the watchdog alone does it)."""
    if sys.platform == "linux":
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)


def _watch(parent: int) -> None:
    """Exit this process as soon as its parent is no longer ``parent``."""
    while os.getppid() == parent:
        time.sleep(WATCH_PERIOD)
    os._exit(1)


def _bind_to_parent(parent: int) -> None:
    """Pool initializer: ignore SIGINT and SIGTERM and exit when the process ``parent`` dies.

    Parameters
    ----------
    parent : process id of the main process (the one that started the pool).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _die_with_parent()
    if os.getppid() != parent:        # it died before the death signal was armed
        os._exit(1)
    threading.Thread(target=_watch, args=(parent,), name="parent-watchdog", daemon=True).start()


def _is_main_test(test: ast.expr) -> bool:
    """Whether ``test`` is ``__name__ == "__main__"`` (either way round)."""
    if not (isinstance(test, ast.Compare) and len(test.ops) == 1
            and isinstance(test.ops[0], ast.Eq)):
        return False
    sides = {type(side).__name__: side for side in (test.left, test.comparators[0])}
    name, text = sides.get("Name"), sides.get("Constant")
    return (isinstance(name, ast.Name) and name.id == "__name__"
            and isinstance(text, ast.Constant) and text.value == "__main__")


def _unguarded_main_line() -> tuple[str, int] | None:
    """The main script and the line of its top-level code that is running now, if that line
    is not under ``if __name__ == "__main__":``; None when it is, or when there is no script
    a spawned worker would import again (an interactive session, a notebook, ``-c``, a
    package's ``__main__`` run by ``python -m``: multiprocessing's spawn skips those)."""
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if main is None or not isinstance(path, str):
        return None
    if getattr(getattr(main, "__spec__", None), "name", "").endswith(".__main__"):
        return None          # python -m PACKAGE: a spawned worker does not import it again
    frame: FrameType | None = sys._getframe(1)
    while frame is not None and not (frame.f_globals is vars(main)
                                     and frame.f_code.co_name == "<module>"):
        frame = frame.f_back
    if frame is None or Path(frame.f_code.co_filename).resolve() != Path(path).resolve():
        return None
    try:
        tree = ast.parse(read_input(path, SCRIPT))
    except (OSError, SyntaxError, ValueError, HybridImpedanceError):
        return None
    line = frame.f_lineno
    if any(isinstance(node, ast.If) and _is_main_test(node.test)
           and node.lineno <= line <= (node.end_lineno or node.lineno) for node in ast.walk(tree)):
        return None
    return path, line


def refuse_unguarded_main() -> None:
    """Refuse to start worker processes from the top level of a script outside
    ``if __name__ == "__main__":`` (see the module docstring).

    Raises
    ------
    UnsupportedError
        Naming the script and the line, and what to add.
    """
    where = _unguarded_main_line()
    if where is not None:
        raise UnsupportedError(
            f"{where[0]}, line {where[1]}, starts a sweep's worker processes at the top level "
            "of the script: each worker imports the script again and would run it again; put "
            "the sweep under 'if __name__ == \"__main__\":' (docs/how-to/sweeps.md)")


def process_pool(workers: int | None = None) -> ProcessPoolExecutor:
    """The default executor: ``workers`` processes (default one per available core), spawned,
    that exit when the process calling this dies (see the module docstring).

    Raises
    ------
    UnsupportedError
        If called from the top level of a script outside ``if __name__ == "__main__":``
        (:func:`refuse_unguarded_main`).
    """
    refuse_unguarded_main()
    check_workers(workers)
    return ProcessPoolExecutor(workers or available_cores(),
                               mp_context=multiprocessing.get_context("spawn"),
                               initializer=_bind_to_parent, initargs=(os.getpid(),))


def _stop(pool: ProcessPoolExecutor) -> None:
    """Stop ``pool`` now: cancel the runs not started and kill the workers running the others
    (their runs are lost, the finished ones are already recorded). ``ProcessPoolExecutor`` has
    no public way to do it before Python 3.14, hence its ``_processes``."""
    processes = list((pool._processes or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.kill()
    for process in processes:
        process.join()


@contextlib.contextmanager
def owned_pool(workers: int | None = None) -> Iterator[ProcessPoolExecutor]:
    """:func:`process_pool` for the ``with`` block; shut down when the block ends, and stopped at
    once (:func:`_stop`) if it ends by an exception, e.g. a KeyboardInterrupt."""
    pool = process_pool(workers)
    try:
        yield pool
    except BaseException:
        _stop(pool)
        raise
    finally:
        pool.shutdown(wait=True)
