"""Resource budgets: estimate what a run, a replay or a study will take before it takes it.

The memory limit is, by default, half of the memory available when the check runs
(``MemAvailable`` of ``/proc/meminfo``); the environment variable ``HI_MEMORY_LIMIT`` (bytes,
or with a suffix: ``512M``, ``4G``) or an explicit ``limit=`` argument replaces it.

Work is budgeted too (:func:`check_work`), each limit replaced by its environment variable:
the physics steps of one run (:data:`PHYSICS_STEPS`, ``HI_MAX_PHYSICS_STEPS``) and of one
control step (:data:`SUBSTEPS`, ``HI_MAX_SUBSTEPS``), the seconds a study may spend building
its points before the first run (:data:`EXPANSION`, ``HI_MAX_EXPANSION_SECONDS``), and the
triangles of the meshes a viewer converts (:data:`TRIANGLES`, ``HI_MAX_TRIANGLES``).
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass

from .errors import Argument, ResourceLimitError

__all__ = ["DEFAULT_MEMORY_FRACTION", "EXPANSION", "MAX_EXPANSION_SECONDS", "MAX_PHYSICS_STEPS",
           "MAX_SIZE", "MAX_SUBSTEPS", "MAX_TRIANGLES", "PHYSICS_STEPS", "SUBSTEPS", "TRIANGLES",
           "WorkLimit", "available_memory", "check_work", "memory_limit", "check_memory",
           "parse_size", "plain_number", "format_size"]

DEFAULT_MEMORY_FRACTION = 0.5
"""Share of the available memory one run (or replay) may plan to use by default."""

_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}

MAX_SIZE = 2**50
"""The largest memory limit, bytes (1024T, a pebibyte)."""


def parse_size(text: str) -> int:
    """``"512M"`` → 536870912 bytes (suffixes K, M, G, T, powers of 1024; plain bytes too).

    Raises
    ------
    ResourceLimitError
        If ``text`` is not a size of at least one byte (or is too large to be one: above
        :data:`MAX_SIZE`).
    """
    match = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([KMGT]?)(?:i?B)?\s*", str(text),
                         re.I | re.ASCII)
    size = float(match[1]) * _UNITS[match[2].upper()] if match is not None else math.nan
    if not 1 <= size <= MAX_SIZE:
        raise ResourceLimitError(f"memory limit {str(text)[:40]!r} is not a size from 1 byte "
                                 f"to {MAX_SIZE // _UNITS['T']}T; write e.g. 2G, 512M or a number "
                                 "of bytes")
    return int(size)


_PLAIN = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", re.ASCII)


def plain_number(text: str) -> float:
    """``text`` (blanks around it ignored) as a float if it is a plain decimal number
    (``0.5``, ``1e9``), else NaN: ``1_0``, ``0x10``, ``inf``, ``nan`` and digits other than
    0–9, which ``float`` accepts, are not numbers of an environment variable."""
    text = text.strip()
    return float(text) if _PLAIN.fullmatch(text) else math.nan


def format_size(size: float) -> str:
    """Bytes as a short human-readable size (``"1.5 GiB"``)."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(size) < 1024 or unit == "TiB":
            return f"{size:.3g} {unit}"
        size /= 1024
    raise AssertionError("unreachable")


def available_memory() -> int:
    """Memory available to new allocations now, bytes."""
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")


def memory_limit(limit: int | str | None = None) -> tuple[int, str]:
    """The limit in force (bytes) and where it comes from, for messages.

    Raises
    ------
    ResourceLimitError
        If ``limit`` is not a size: a string that does not parse, a flag, or a number that is
        not finite and > 0.
    """
    if limit is not None:
        if isinstance(limit, str):
            return parse_size(limit), "the given limit"
        if isinstance(limit, bool) or not isinstance(limit, (int, float)) or not (
                math.isfinite(limit) and limit > 0):
            raise ResourceLimitError(f"memory limit {limit!r} is not a size; give a finite "
                                     "number of bytes > 0 or a size such as 2G or 512M")
        return int(limit), "the given limit"
    if os.environ.get("HI_MEMORY_LIMIT"):
        return parse_size(os.environ["HI_MEMORY_LIMIT"]), "HI_MEMORY_LIMIT"
    share = int(DEFAULT_MEMORY_FRACTION * available_memory())
    return share, f"half of the {format_size(available_memory())} available"


def check_memory(what: str, needed: float, lower: str | tuple[object, ...],
                 limit: int | str | None = None) -> None:
    """Refuse to start ``what`` if it needs more than the memory limit.

    Parameters
    ----------
    what : what needs it, e.g. "the log of a 1e+05 s run".
    needed : estimated bytes.
    lower : how to need less, e.g. ``("shorten ", Argument("duration", text="the duration"))``
        (texts and the :class:`~hybrid_impedance.model.errors.Argument` they name).
    limit : an explicit limit (bytes or a size string), else :func:`memory_limit`'s default.

    Raises
    ------
    ResourceLimitError
        With how much is needed, the limit and how to lower the need or raise the limit.
    """
    allowed, source = memory_limit(limit)
    if needed > allowed:
        raise ResourceLimitError(
            f"{what} needs about {format_size(needed)}, above the limit of "
            f"{format_size(allowed)} ({source}); ", *_parts(lower), ", or raise the limit with "
            "HI_MEMORY_LIMIT (e.g. HI_MEMORY_LIMIT=8G) or ", Argument("memory_limit"))


def _parts(lower: str | tuple[object, ...]) -> tuple[object, ...]:
    """How to need less, as the parts of a message."""
    return (lower,) if isinstance(lower, str) else lower


@dataclass(frozen=True)
class WorkLimit:
    """A budget of work: its default, the environment variable that replaces it, and its unit.

    Attributes
    ----------
    default : the limit when the variable is not set.
    variable : environment variable of the limit.
    unit : what is counted, for messages ("physics steps", "s").
    example : a value to suggest in messages.
    """

    default: float
    variable: str
    unit: str
    example: str

    def value(self) -> tuple[float, str]:
        """The limit in force and where it comes from.

        Raises
        ------
        ResourceLimitError
            If the variable is set to something that is not a finite number > 0.
        """
        text = os.environ.get(self.variable, "").strip()
        if not text:
            return self.default, "the default"
        limit = plain_number(text)
        if not (math.isfinite(limit) and limit > 0):
            raise ResourceLimitError(f"{self.variable}={text!r} is not a finite number > 0; "
                                     f"write e.g. {self.variable}={self.example}")
        return limit, self.variable


MAX_PHYSICS_STEPS = 10_000_000
"""Default limit on the physics steps of one run (measured: about 7 000 physics steps/s of
the Python engine on the thesis arm, 44 000 of the compiled one and 13 000 of MuJoCo, on a
loaded 2-core machine: 25, 4 and 13 minutes)."""

MAX_SUBSTEPS = 10_000
"""Default limit on the physics steps of one control step, control_dt / physics_dt (the
thesis runs 1, the tuned wall 10)."""

MAX_TRIANGLES = 1_000_000
"""Default limit on the triangles of the visual meshes a viewer converts (about 110 MB of
replay, measured 225 MB for 2 million triangles)."""

MAX_EXPANSION_SECONDS = 120.0
"""Default limit on the estimated seconds a study spends building its points."""

PHYSICS_STEPS = WorkLimit(MAX_PHYSICS_STEPS, "HI_MAX_PHYSICS_STEPS", "physics steps", "1e8")
"""The budget of the physics steps of one run."""

SUBSTEPS = WorkLimit(MAX_SUBSTEPS, "HI_MAX_SUBSTEPS", "physics steps per control step", "1e5")
"""The budget of the physics steps of one control step."""

TRIANGLES = WorkLimit(MAX_TRIANGLES, "HI_MAX_TRIANGLES", "triangles", "5e6")
"""The budget of the visual meshes' triangles a live view or a replay converts."""

EXPANSION = WorkLimit(MAX_EXPANSION_SECONDS, "HI_MAX_EXPANSION_SECONDS", "s", "3600")
"""The budget of the time a study spends building its points before its first run, s."""


def check_work(what: str, needed: float, lower: str | tuple[object, ...],
               budget: WorkLimit) -> None:
    """Refuse to start ``what`` if it needs more work than ``budget`` allows.

    Parameters
    ----------
    what : what needs it, e.g. "a 10 s run at physics_dt = 1e-10 s".
    needed : the estimated work, in the budget's unit.
    lower : how to need less.
    budget : :data:`PHYSICS_STEPS`, :data:`SUBSTEPS`, :data:`EXPANSION` or :data:`TRIANGLES`.

    Raises
    ------
    ResourceLimitError
        With the work needed, the limit, where it comes from, and how to lower the need or
        raise the limit.
    """
    allowed, source = budget.value()
    if needed > allowed:
        raise ResourceLimitError(
            f"{what} needs about {needed:.3g} {budget.unit}, above the limit of {allowed:.3g} "
            f"({source}); ", *_parts(lower), f", or raise the limit with {budget.variable} "
            f"(e.g. {budget.variable}={budget.example})")
