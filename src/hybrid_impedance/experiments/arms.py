"""Whether the wall scenario (:func:`~hybrid_impedance.experiments.scenarios.wall`) fits an arm,
with and without ``pose``: one check, :func:`wall_fit`, that ``hybrid-impedance robots``,
``run wall`` and every other caller of :func:`wall` rely on.

An arm fits when the scenario builds (the URDF passes its checks, the task has enough joints,
the payload's gravity torque at the start pose is within the effort limits, the tool reaches the
table from the start pose: :func:`~hybrid_impedance.experiments.placement.check_payload`,
:func:`~hybrid_impedance.experiments.placement.check_reach`) and its default 5 s runs, with the
variable and with the constant c_2, do not diverge, touch the table and the wall on their
intended faces only, and saturate no step. The static part is checked by :func:`wall` itself
on every call; the runs take a few seconds per arm, so :func:`wall_arm_survey` runs them once
for every fixed-base robot of example-robot-data and ``scripts/write_wall_survey.py`` ships the
answer as the package's ``data/wall_arms.json``, which ``wall_survey.check_wall_survey`` (called by
:func:`wall`) and ``hybrid-impedance robots`` read without loading a robot.
"""

from __future__ import annotations

import re
import warnings
from typing import Any

import numpy as np

from ..analysis.metrics import Figures, summary
from ..model.errors import HybridImpedanceError, one_line
from ..model.robot import cached_loads
from ..plant.simulation import SimulationDiverged
from .scenarios import wall
from .wall_survey import WALL_ARMS_FILE, Verdict, check_wall_survey, surveying, wall_arms

__all__ = ["WALL_ARMS_FILE", "check_wall_survey", "fixed_base_names", "wall_arm_survey",
           "wall_arms", "wall_fit"]

_ROOT = re.compile(r"\S*/example-robot-data/")


def fixed_base_names() -> list[str]:
    """Names of the example-robot-data robots that have a fixed base, sorted."""
    from example_robot_data.robots_loader import ROBOTS

    return sorted(name for name, loader in ROBOTS.items() if not loader.free_flyer)


def wall_fit(name: str, pose: bool, engine: str = "auto") -> Verdict:
    """Whether the default wall scenario of arm ``name`` (6-D task with ``pose``) fits (see the
    module): None, or the reason it does not, found building it or running it for 5 s with
    each c_2 law on ``engine`` ("auto": the compiled engine where installed)."""
    with surveying(), cached_loads():               # the arm parsed once for both laws
        for variable in (True, False):
            law = "variable" if variable else "constant"
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    scenario = wall(name, pose=pose, variable_c2=variable)
                    result = scenario.run(engine=engine)
            except SimulationDiverged as err:
                return {"reason": f"with the default gains and the {law} c_2 the run diverges: "
                                  f"{str(err).split('. ')[0]}", "run": True}
            except HybridImpedanceError as err:
                return {"reason": _ROOT.sub("example-robot-data/", one_line(str(err))),
                        "run": False}
            reason = _run_refusal(summary(result, params=scenario.controller))
            if reason is not None:
                return {"reason": f"with the default gains and the {law} c_2 {reason}",
                        "run": True}
    return None


def _run_refusal(figures: Figures) -> str | None:
    """Why a wall run's :func:`~hybrid_impedance.analysis.metrics.summary` does not count as
    fitting (a missed obstacle, a contact off an intended face, a saturated step), or None."""
    for obstacle, impact in figures.impacts.items():
        if impact.first_contact_time is None:
            touched = f" (it touches only {impact.faces})" if impact.faces else ""
            return (f"its tool never touches the {obstacle}'s face "
                    f"{impact.intended_face}{touched}")
        if not impact.on_intended_face:
            return (f"it touches the {obstacle} on {impact.faces}, not only on its face "
                    f"{impact.intended_face}")
    if figures.torque_saturated_any > 0:
        fractions = figures.torque_saturated_fraction
        worst = int(np.argmax(fractions))
        return (f"{100 * figures.torque_saturated_any:.1f} % of the steps saturate an effort "
                f"limit (most often joint {worst + 1} of {len(fractions)})")
    return None


def wall_arm_survey(names: list[str] | None = None, engine: str = "auto") -> dict[str, Any]:
    """``{"arms": {name: {"position": verdict, "pose": verdict}}}`` (:func:`wall_fit`) for
    ``names``, by default every fixed-base robot of example-robot-data."""
    return {"arms": {name: {task: wall_fit(name, task == "pose", engine)
                            for task in ("position", "pose")}
                     for name in (fixed_base_names() if names is None else names)}}
