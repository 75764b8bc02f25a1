"""The checks of a tuning file's values: each names its value by its dotted path in the file
(``robust.payloads.uniform[1]``, ``space."controller.c1[2]".high``) and states its bounds.

Every text that reaches the storage, a plot, ``trials.csv`` or ``best.toml`` (the study's name,
a categorical choice) is printable (no control, format or line-separator characters) and at
most :data:`MAX_TEXT` characters long; the plots render text literally (no mathtext), so a
``$`` in a name is a dollar sign.
"""

from __future__ import annotations

import math
import re
from typing import Any

from ...model.errors import Argument, TuningError

__all__ = ["LIMIT", "MAX_TEXT", "dotted", "integer", "number", "text"]

LIMIT = 1e15
"""The largest magnitude of a bound of the search space (2^53 ≈ 9e15 is the last integer a
float holds exactly)."""

MAX_TEXT = 200
"""The longest name or text value, characters."""

_BARE = re.compile(r"[A-Za-z0-9_-]+")


def dotted(*parts: str | int) -> str:
    """The dotted path of a value in the file: keys joined by dots (quoted where TOML needs
    it, a character that is not printable escaped, so the path is one line), list indices as
    ``[i]``."""
    out = ""
    for part in parts:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            key = part if _BARE.fullmatch(part) else f'"{"".join(map(_escaped, part))}"'
            out += f".{key}" if out else key
    return out


def _escaped(char: str) -> str:
    """One character of a quoted key in a path: itself if printable, else its escape."""
    if char == '"':
        return '\\"'
    return char if char.isprintable() and char != "\\" else repr(char)[1:-1]


def number(path: str, value: Any, low: float, high: float, unit: str = "") -> float:
    """``value`` as a float in ``[low, high]``: a TOML number (not a flag, not text), finite.

    Raises
    ------
    TuningError
        Naming ``path``, the value and the bounds.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or not low <= value <= high:
        raise TuningError(f"{path} = {value!r}: must be a finite number in [{low:g}, {high:g}]"
                          f"{' ' + unit if unit else ''}")
    return float(value)


def integer(path: str | Argument, value: Any, low: int, high: int) -> int:
    """``value`` as an integer in ``[low, high]`` (a TOML integer, not a float or a flag);
    ``path`` is the file's dotted key, or the keyword :class:`Argument` that gave it.

    Raises
    ------
    TuningError
        Naming ``path``, the value and the bounds.
    """
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        field = path.name if isinstance(path, Argument) else path
        named = Argument(field, value) if isinstance(path, Argument) else f"{path} = {value!r}"
        raise TuningError(named, f": must be an integer in [{low}, {high}]", field=field,
                          value=value)
    return value


def text(path: str, value: Any) -> str:
    """``value`` as a non-empty printable string of at most :data:`MAX_TEXT` characters.

    Raises
    ------
    TuningError
        Naming ``path`` and what is wrong.
    """
    if not isinstance(value, str) or not value:
        raise TuningError(f"{path} must be a non-empty string, got {value!r}")
    if len(value) > MAX_TEXT:
        raise TuningError(f"{path} has {len(value)} characters, more than {MAX_TEXT}: give a "
                          "shorter one")
    bad = next((c for c in value if not c.isprintable()), None)
    if bad is not None:
        raise TuningError(f"{path} = {value!r} holds the control character {bad!r}: give "
                          "printable characters only")
    return value
