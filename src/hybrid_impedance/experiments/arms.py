"""Which arms of example-robot-data run the wall scenario (:func:`~hybrid_impedance.
experiments.catalogue.wall`), with and without ``pose``.

:func:`wall_arm_survey` builds and runs the scenario briefly on every fixed-base robot of
example-robot-data; ``scripts/wall_arms.py`` writes its answer to the package's
``data/wall_arms.json``, which ``hybrid-impedance robots`` lists without loading any robot.
"""

from __future__ import annotations

import re
import warnings
from typing import Any

from ..model.errors import HybridImpedanceError
from .catalogue import wall

__all__ = ["fixed_base_names", "wall_arm_survey", "wall_verdict"]

_ROOT = re.compile(r"\S*/example-robot-data/")


def fixed_base_names() -> list[str]:
    """Names of the example-robot-data robots that have a fixed base, sorted."""
    from example_robot_data.robots_loader import ROBOTS

    return sorted(name for name, loader in ROBOTS.items() if not loader.free_flyer)


def wall_verdict(name: str, pose: bool, duration: float = 0.3) -> str | None:
    """None if the wall scenario of arm ``name`` (6-D task with ``pose``) builds and runs for
    ``duration`` s (variable c_2, Python engine) without an error; else the error's one line."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            wall(name, pose=pose, duration=duration).run()
    except HybridImpedanceError as err:
        return _ROOT.sub("example-robot-data/", str(err))   # no path of this machine
    return None


def wall_arm_survey(duration: float = 0.3) -> dict[str, Any]:
    """``{"duration": s, "arms": {name: {"position": verdict, "pose": verdict}}}`` for every
    fixed-base robot of example-robot-data (:func:`wall_verdict`: None means it runs)."""
    arms = {name: {task: wall_verdict(name, task == "pose", duration)
                   for task in ("position", "pose")} for name in fixed_base_names()}
    return {"duration": duration, "arms": arms}
