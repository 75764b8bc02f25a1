"""What makes a controller a part of a scenario: its frozen parameters class.

Every controller's parameters subclass :class:`ControllerParams` with a tag, e.g.::

    @dataclass(frozen=True)
    class JointPD(ControllerParams, tag="joint-pd"):
        stiffness: float = 100.0

        def build(self, model, control_dt, task):
            return JointPDLaw(self, task)

and a :class:`~hybrid_impedance.experiments.scenario.Scenario` holds them in its
``controller`` field, serialised with that tag, so every saved run rebuilds from its metadata.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from hybrid_impedance.model.errors import UnsupportedError
from hybrid_impedance.model.interfaces import Controller
from hybrid_impedance.model.serialization import Tagged

if TYPE_CHECKING:
    from hybrid_impedance.control.tasks import Task
    from hybrid_impedance.model.robot import Robot

__all__ = ["ControllerParams", "require_joint_task"]


@dataclass(frozen=True)
class ControllerParams(Tagged, family="controller"):
    """Base of every controller's parameters (a frozen dataclass with a type tag)."""

    def build(self, model: Robot, control_dt: float, task: Task) -> Controller:
        """The controller, on the controller's own robot ``model`` (nominal: no payload) and
        ``task`` (built on that model), stepped every ``control_dt`` seconds."""
        raise NotImplementedError(f"{type(self).__name__} must define build(model, "
                                  "control_dt, task)")


def require_joint_task(task: Task, law: str) -> None:
    """Refuse a task that is not the joints themselves, for the joint-space laws."""
    from hybrid_impedance.control.tasks import JointTask

    if not isinstance(task, JointTask):
        raise UnsupportedError(f"{law} is a joint-space law; give the scenario "
                               "task=JointPositions() (and a joint reference)")
