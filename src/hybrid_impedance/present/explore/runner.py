"""The debounced runner of the explore panel: the latest request wins, one job at a time.

A slider being dragged sends a value every few milliseconds. :class:`LatestRunner` keeps only
the newest request: a background thread waits until no new request came for ``debounce``
seconds, then runs the job on it; requests that arrive meanwhile replace one another, so a
drag queues at most one more run, with the last value. :meth:`LatestRunner.wait` blocks until
every request made so far has been served (what a test, the benchmark or a notebook cell
driving the panel from code calls after setting a value).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

__all__ = ["LatestRunner"]


class LatestRunner:
    """Runs ``job(request)`` in a background thread on the newest request only.

    Parameters
    ----------
    job : what to do with a request; its exceptions are the job's to report (one that
        escapes is kept in :attr:`failure` and the thread goes on with the next request).
    debounce : quiet time before a request is served, s (≥ 0).
    """

    def __init__(self, job: Callable[[Any], None], debounce: float = 0.05) -> None:
        if not debounce >= 0:
            raise ValueError(f"debounce must be >= 0 s, got {debounce!r}")
        self._job, self.debounce = job, float(debounce)
        self._lock = threading.Condition()
        self._pending: Any = None
        self._has_pending = False
        self._asked = self._served = 0
        self._last_request = 0.0
        self._closed = False
        self.served = 0
        """Number of jobs run (requests that were replaced before being run are not)."""
        self.failure: BaseException | None = None
        """The last exception that escaped the job, if any."""
        self._thread = threading.Thread(target=self._loop, name="explore-runner", daemon=True)
        self._thread.start()

    def submit(self, request: Any) -> None:
        """Ask for ``request`` to be served, replacing a request not yet started."""
        with self._lock:
            if self._closed:
                raise RuntimeError("the runner is closed")
            self._pending, self._has_pending = request, True
            self._asked += 1
            self._last_request = time.monotonic()
            self._lock.notify_all()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until every request submitted so far has been served (or replaced by one that
        has); returns False on ``timeout`` (s)."""
        with self._lock:
            target = self._asked
            return self._lock.wait_for(lambda: self._served >= target or self._closed,
                                       timeout)

    @property
    def busy(self) -> bool:
        """Whether a request is pending or being served."""
        with self._lock:
            return self._served < self._asked

    def close(self) -> None:
        """Stop the thread after the job in progress (pending requests are dropped)."""
        with self._lock:
            self._closed = True
            self._lock.notify_all()
        self._thread.join(timeout=30.0)

    def _next(self) -> tuple[Any, int] | None:
        """The newest request once it has been quiet for :attr:`debounce`, with the count of
        requests it answers; None when closed."""
        with self._lock:
            while True:
                if self._closed:
                    return None
                if self._has_pending:
                    quiet = time.monotonic() - self._last_request
                    if quiet >= self.debounce:
                        self._has_pending = False
                        return self._pending, self._asked
                    self._lock.wait(self.debounce - quiet)
                else:
                    self._lock.wait()

    def _loop(self) -> None:
        while (item := self._next()) is not None:
            request, answers = item
            try:
                self._job(request)
            except BaseException as err:     # kept for the caller; the panel keeps working
                self.failure = err
            with self._lock:
                self.served += 1
                self._served = max(self._served, answers)
                self._lock.notify_all()
