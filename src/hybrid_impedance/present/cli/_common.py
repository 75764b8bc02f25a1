"""What the subcommands share at the command-line boundary, all of it light to import: argument
types, the check of options that do not apply, the robot-name check against the shipped list of
arms, and the wording of the keyword arguments an error names as the command's flags.

Nothing here imports NumPy, Pinocchio or the layers below ``present``: ``--help`` and every
error caught here answer before any of them loads.
"""

from __future__ import annotations

import argparse
import contextlib
import difflib
import json
import math
import re
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any

from ...model.errors import Argument, ParameterError, RobotModelError, one_line
from ...model.files import JSON, read_input

__all__ = ["scheduler_client", "SCHEDULER_TIMEOUT", "positive_count", "positive_number",
           "non_negative", "non_negative_integer", "joint_names", "reject_options",
           "check_robot", "wall_arms", "bundled_arms", "flag_words"]

_PACKAGE = Path(__file__).resolve().parents[2]
WALL_ARMS_FILE = _PACKAGE / "data" / "wall_arms.json"
"""Whether the wall scenario fits each example-robot-data arm (``scripts/write_wall_survey.py``)."""


_DECIMAL = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
"""A number as a flag's value: decimal digits (no "inf", "nan", "1_000", blanks or hexadecimal,
which Python's float() takes)."""

_WHOLE = re.compile(r"[+-]?[0-9]+")
"""A whole number as a flag's value: ASCII digits (no "1_000", blanks or other scripts' digits,
which Python's int() takes)."""

MAX_WHOLE = 2**63 - 1
"""The largest whole number a flag takes (a seed: what a 64-bit integer holds)."""


def _number(text: str) -> float:
    if not _DECIMAL.fullmatch(text):
        raise argparse.ArgumentTypeError(f"not a number: {text!r} (write it in decimal, "
                                         "e.g. 0.5 or 2e-3)")
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text}")
    return value


def _whole(text: str) -> int:
    if not _WHOLE.fullmatch(text):
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}")
    value = int(text)
    if abs(value) > MAX_WHOLE:
        raise argparse.ArgumentTypeError(f"must be at most 2**63 - 1, got {text}")
    return value


def positive_number(text: str) -> float:
    """An argparse type: a finite number > 0."""
    value = _number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def non_negative(text: str) -> float:
    """An argparse type: a finite number >= 0."""
    value = _number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return value


def positive_count(text: str) -> int:
    """An argparse type: a whole number ≥ 1 (a count of workers, trials, points)."""
    value = _whole(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def non_negative_integer(text: str) -> int:
    """An argparse type: a whole number ≥ 0 (a seed)."""
    value = _whole(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def joint_names(text: str) -> tuple[str, ...] | str:
    """An argparse type for ``--lock``: ``auto``, ``none`` (no joint: ``()``) or
    comma-separated joint names, none of them empty."""
    if text == "auto":
        return "auto"
    if text == "none":
        return ()
    names = tuple(name.strip() for name in text.split(","))
    if not all(names):
        raise argparse.ArgumentTypeError(f"{text!r} has an empty joint name; give names "
                                         "separated by commas, auto or none")
    return names


def reject_options(args: argparse.Namespace, flags: dict[str, str], where: str,
                   instead: str) -> None:
    """Refuse every option of ``flags`` (``{dest: flag}``) given on the command line (not None
    and not False) with one line: the flags, that they apply to ``instead`` only, and to drop
    them."""
    given = [flag for dest, flag in flags.items() if getattr(args, dest) not in (None, False)]
    if given:
        raise ParameterError(f"{', '.join(given)} {'applies' if len(given) == 1 else 'apply'} "
                             f"to {instead} only, not to {where}; drop "
                             f"{'it' if len(given) == 1 else 'them'}")


@cache
def wall_arms() -> dict[str, dict[str, dict[str, Any] | None]]:
    """``{name: {"position": verdict, "pose": verdict}}``: every fixed-base example-robot-data
    arm and whether the wall scenario fits it (None: it does; else ``{"reason": ..., "run":
    ...}``), as :func:`~hybrid_impedance.experiments.arms.wall_fit` found and
    ``scripts/write_wall_survey.py`` shipped it. Read here, not through ``experiments.arms``, so
    that a refused ``--robot`` costs no heavy import."""
    arms: dict[str, dict[str, dict[str, Any] | None]] = json.loads(
        read_input(WALL_ARMS_FILE, JSON))["arms"]
    return arms


def bundled_arms() -> list[str]:
    """Names of the URDF arms shipped with the package."""
    return sorted(path.stem for path in (_PACKAGE / "urdf").glob("*.urdf"))


def check_robot(name: str, flag: str = "--robot") -> None:
    """Refuse a ``--robot`` (or the ``flag`` that names the arm, e.g. a tuning file's
    ``base.robot``) that is neither a URDF file, a bundled arm nor a fixed-base
    example-robot-data arm, naming the nearest arm that runs and ``hybrid-impedance robots``."""
    bare = name.split(":", 1)[1] if name.startswith("example-robot-data:") else name
    if name.endswith(".urdf") or Path(name).is_file() or bare in wall_arms() \
            or name in bundled_arms():
        return
    known = [*bundled_arms(), *(arm for arm, verdict in wall_arms().items()
                                if None in verdict.values())]
    near = difflib.get_close_matches(bare, known, n=1, cutoff=0.5)
    hint = f"did you mean {near[0]}? " if near else ""
    raise RobotModelError(f"{flag} {name}: no such URDF file, bundled arm or fixed-base "
                          f"example-robot-data arm; {hint}'hybrid-impedance robots' lists the "
                          "arms the wall scenario fits")


def flag_words(args: argparse.Namespace) -> Callable[[Argument], str]:
    """How the command of ``args`` words a keyword :class:`Argument` an error names: as its
    flag (``--engine python``, ``--memory-limit``) when the command has that option, else in
    the library's words."""
    def word(argument: Argument) -> str:
        if not hasattr(args, argument.name):
            return str(argument)
        flag = "--" + argument.name.replace("_", "-")
        return f"{flag} {argument.value}" if argument.shown and argument.value is not True \
            else flag

    return word


SCHEDULER_TIMEOUT = 10.0
"""Seconds ``--scheduler`` waits for the Dask scheduler to answer."""


def scheduler_client(address: str | None) -> contextlib.AbstractContextManager[Any]:
    """The Dask client of ``--scheduler ADDRESS`` (``sweep``, ``tune``), or a null context
    without one; a missing dask.distributed or an unreachable address is a one-line error."""
    if address is None:
        return contextlib.nullcontext()
    try:
        from dask.distributed import Client
    except ImportError:
        raise ParameterError("--scheduler needs dask.distributed: "
                             "pip install 'dask[distributed]'") from None
    try:
        return Client(address, timeout=SCHEDULER_TIMEOUT)
    except (OSError, ValueError, TypeError) as err:     # no scheduler there, a bad address
        raise ParameterError(f"--scheduler {address!r}: no Dask scheduler reached "
                             f"({one_line(err)}); give its address as tcp://HOST:PORT and "
                             "check that it is running") from None
