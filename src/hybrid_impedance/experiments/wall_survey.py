"""The shipped verdicts of :func:`~hybrid_impedance.experiments.arms.wall_fit` (whether the
wall scenario fits each fixed-base example-robot-data arm), as
:func:`~hybrid_impedance.experiments.scenarios.wall` reads them: apart from ``arms`` so that
the scenario and the check that runs it do not import each other."""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator
from functools import cache
from pathlib import Path
from typing import Any

from ..model.errors import RobotModelError
from ..model.files import JSON, read_input

__all__ = ["WALL_ARMS_FILE", "Verdict", "check_wall_survey", "surveying", "wall_arms"]

WALL_ARMS_FILE = Path(__file__).resolve().parents[1] / "data" / "wall_arms.json"
"""The shipped answer of :func:`~hybrid_impedance.experiments.arms.wall_arm_survey`
(``scripts/write_wall_survey.py`` writes it)."""

Verdict = dict[str, Any] | None
"""None if the scenario fits; else ``{"reason": one line, "run": True if a run found it}``."""

_SURVEYING: list[bool] = []        # non-empty while wall_fit runs: wall() skips the verdicts


@contextlib.contextmanager
def surveying() -> Iterator[None]:
    """While inside, :func:`check_wall_survey` lets every arm through (``wall_fit`` itself)."""
    _SURVEYING.append(True)
    try:
        yield
    finally:
        _SURVEYING.pop()


@cache
def wall_arms() -> dict[str, dict[str, Verdict]]:
    """The shipped survey (:data:`WALL_ARMS_FILE`): ``{name: {"position": verdict, "pose":
    verdict}}`` for every fixed-base example-robot-data arm."""
    arms: dict[str, dict[str, Verdict]] = json.loads(read_input(WALL_ARMS_FILE, JSON))["arms"]
    return arms


def check_wall_survey(robot: str, pose: bool) -> None:
    """Refuse (:class:`RobotModelError`) an example-robot-data arm whose default wall runs the
    shipped survey found unfit (:func:`~hybrid_impedance.experiments.arms.wall_fit`): it
    diverges, misses a face or saturates. The reasons found building the scenario are checked
    afresh by ``wall()`` itself."""
    name = robot.removeprefix("example-robot-data:")
    verdict = None if _SURVEYING else wall_arms().get(name, {}).get("pose" if pose else
                                                                   "position")
    if verdict is not None and verdict["run"]:
        raise RobotModelError(f"the wall scenario does not fit {name}"
                              f"{' with the pose task' if pose else ''}: {verdict['reason']}; "
                              "'hybrid-impedance robots --why' lists the arms it fits")
