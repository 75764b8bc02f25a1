"""Plain-text tables for the command line."""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from typing import Any

__all__ = ["LOG_EVERY", "columns", "end_progress_line", "fmt", "progress_line"]


def columns(head: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Rows as left-aligned text columns under a header and a rule."""
    widths = [max(len(str(r[i])) for r in [head, *rows]) for i in range(len(head))]
    lines = ["  ".join(str(cell).ljust(w) for cell, w in zip(row, widths, strict=True))
             for row in [head, *rows]]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def fmt(values: Iterable[float | None], digits: int = 1, scale: float = 1.0) -> str:
    """Numbers joined by " / ", "—" for a missing one (None or NaN)."""
    return " / ".join("—" if v is None or math.isnan(v) else f"{v * scale:.{digits}f}"
                      for v in values)


LOG_EVERY = 10.0
"""Seconds between two progress lines written to a stream that is not a terminal (a log)."""


class _Line:
    """Whether a progress line drawn in place (``\\r``) is waiting for its end on stderr, and
    when a progress line was last written to a log."""

    open = False
    logged = -math.inf


def progress_line(text: str, done: bool, stream: Any = None) -> None:
    """Show ``text`` as the current progress on ``stream`` (stderr): on a terminal, drawn in
    place of the previous progress line, the line ended when ``done``; on anything else (a
    log file, a pipe), written as a line of its own: the first of a progress at once, then at
    most one every :data:`LOG_EVERY` seconds, and the last (``done``) always, so that a log
    holds lines, not one line of carriage returns."""
    import sys

    out = sys.stderr if stream is None else stream
    isatty = getattr(out, "isatty", None)
    if not (callable(isatty) and isatty()):
        now = time.monotonic()
        if done or now - _Line.logged >= LOG_EVERY:
            print(text.strip(), file=out, flush=True)
            _Line.logged = -math.inf if done else now   # the next progress starts afresh
        return
    print(f"\r{text}", end="\n" if done else "", file=out, flush=True)
    _Line.open = not done


def end_progress_line() -> None:
    """End an open progress line on stderr (before an error message is printed)."""
    import sys

    if _Line.open:
        print(file=sys.stderr, flush=True)
        _Line.open = False
