"""Resource budgets: estimate what a run, a replay or a study will take before it takes it.

The memory limit is, by default, half of the memory available when the check runs
(``MemAvailable`` of ``/proc/meminfo``); the environment variable ``HI_MEMORY_LIMIT`` (bytes,
or with a suffix: ``512M``, ``4G``) or an explicit ``limit=`` argument replaces it.
"""

from __future__ import annotations

import os
import re

from .errors import ResourceLimitError

__all__ = ["DEFAULT_MEMORY_FRACTION", "available_memory", "memory_limit", "check_memory",
           "parse_size", "format_size"]

DEFAULT_MEMORY_FRACTION = 0.5
"""Share of the available memory one run (or replay) may plan to use by default."""

_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def parse_size(text: str) -> int:
    """``"512M"`` → 536870912 bytes (suffixes K, M, G, T, powers of 1024; plain bytes too)."""
    match = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([KMGT]?)(?:i?B)?\s*", str(text), re.I)
    if match is None:
        raise ResourceLimitError(f"memory limit {text!r} is not a size; write e.g. 2G, 512M "
                                 "or a number of bytes")
    return int(float(match[1]) * _UNITS[match[2].upper()])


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
    """The limit in force (bytes) and where it comes from, for messages."""
    if limit is not None:
        return (parse_size(limit) if isinstance(limit, str) else int(limit)), "the given limit"
    if os.environ.get("HI_MEMORY_LIMIT"):
        return parse_size(os.environ["HI_MEMORY_LIMIT"]), "HI_MEMORY_LIMIT"
    share = int(DEFAULT_MEMORY_FRACTION * available_memory())
    return share, f"half of the {format_size(available_memory())} available"


def check_memory(what: str, needed: float, lower: str, limit: int | str | None = None) -> None:
    """Refuse to start ``what`` if it needs more than the memory limit.

    Parameters
    ----------
    what : what needs it, e.g. "the log of a 1e+05 s run".
    needed : estimated bytes.
    lower : how to need less, e.g. "shorten the duration".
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
            f"{format_size(allowed)} ({source}); {lower}, or raise the limit with "
            "HI_MEMORY_LIMIT (e.g. HI_MEMORY_LIMIT=8G) or --memory-limit")
