"""Plain-text tables for the command line."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

__all__ = ["columns", "end_progress_line", "fmt", "progress_line"]


def columns(head: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Rows as left-aligned text columns under a header and a rule."""
    widths = [max(len(str(r[i])) for r in [head, *rows]) for i in range(len(head))]
    lines = ["  ".join(str(cell).ljust(w) for cell, w in zip(row, widths, strict=True))
             for row in [head, *rows]]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def fmt(values: Sequence[float | None], digits: int = 1, scale: float = 1.0) -> str:
    """Numbers joined by " / ", "—" for a missing one."""
    return " / ".join("—" if v is None else f"{v * scale:.{digits}f}" for v in values)


class _Line:
    """Whether a progress line drawn in place (``\\r``) is waiting for its end on stderr."""

    open = False


def progress_line(text: str, done: bool, stream: Any = None) -> None:
    """Draw ``text`` in place of the current progress line on ``stream`` (stderr), ending the
    line when ``done``."""
    import sys

    print(f"\r{text}", end="\n" if done else "", file=sys.stderr if stream is None else stream,
          flush=True)
    _Line.open = not done


def end_progress_line() -> None:
    """End an open progress line on stderr (before an error message is printed)."""
    import sys

    if _Line.open:
        print(file=sys.stderr, flush=True)
        _Line.open = False
