"""The contact-aware wall law tuned for each arm, as the package ships it.

No default of the contact-aware options does both on every arm the wall scenario fits (free
tracking within 10 % of the constant c_2 and a lower first impact: docs/results/wall-arms.md),
so the settings ``studies/tune_wall.toml`` found for an arm are what a user of that arm gets
with ``run wall --robot ARM --tuned`` (:func:`tuned_wall`). Each is a scenario file in the
package's ``data/tuned/ARM.toml`` (the study's ``best.toml`` without its run's seed and
payload), read by the one strict reader of scenario files
(:func:`~hybrid_impedance.experiments.tune.scenario_file.load_scenario_file`).
"""

from __future__ import annotations

from pathlib import Path

from ..model.errors import ParameterError, TuningError
from .scenario import Scenario
from .scenarios import defaults, wall
from .tune.scenario_file import load_scenario_file

__all__ = ["TUNED_DIR", "tuned_arms", "tuned_file", "tuned_wall"]

TUNED_DIR = Path(__file__).resolve().parents[1] / "data" / "tuned"
"""The shipped tuned settings, one ``ARM.toml`` per arm."""


def tuned_arms() -> list[str]:
    """The arms with shipped tuned settings, sorted."""
    return sorted(path.stem for path in TUNED_DIR.glob("*.toml"))


def tuned_file(robot: str) -> Path:
    """The shipped tuned settings of ``robot`` (an example-robot-data name, with or without
    its ``example-robot-data:`` prefix).

    Raises
    ------
    ParameterError
        One line naming the arms that have them, for an arm without.
    """
    name = robot.removeprefix("example-robot-data:")
    if name not in tuned_arms():
        raise ParameterError(f"no tuned settings for {robot!r:.80}: the arms with them are "
                             f"{', '.join(tuned_arms())}; tune one with 'hybrid-impedance tune "
                             "studies/tune_wall.toml --set base.robot=ARM', then run its "
                             "best.toml")
    return TUNED_DIR / f"{name}.toml"


def tuned_wall(robot: str, *, duration: float | None = None, seed: int | None = None,
               payload: float | None = None) -> Scenario:
    """The contact-aware wall scenario of ``robot`` with its shipped tuned settings
    (:func:`tuned_file`), over ``duration`` s with noise ``seed`` and a ``payload`` kg (each
    left None: :func:`~hybrid_impedance.experiments.scenarios.wall`'s default).

    Raises
    ------
    ParameterError
        For an arm without tuned settings.
    TuningError
        For a shipped file that is not the contact-aware wall of its arm with controller
        settings only, or values the reader refuses.
    """
    path = tuned_file(robot)
    spec, scenario = load_scenario_file(path, arguments=defaults(
        wall, {"duration": duration, "seed": seed, "payload": payload}))
    foreign = [key for key in spec.settings if not key.startswith("controller.")]
    if (spec.catalogue, spec.arguments.get("robot"), spec.arguments.get("contact_aware")) != (
            "wall", path.stem, True) or foreign:
        raise TuningError(f"{path}: tuned settings are the contact-aware wall of {path.stem} "
                          "(catalogue = 'wall', robot, contact_aware = true) and controller "
                          f"settings only; found {spec.catalogue!r}, "
                          f"{spec.arguments.get('robot')!r}, settings {foreign[:3]}")
    return scenario
