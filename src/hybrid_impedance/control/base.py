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

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

from ..model.errors import UnsupportedError
from ..model.interfaces import Controller, FloatArray
from ..model.serialization import Tagged
from ..model.validation import positive_scalar, validate_diagonals, validated_flag

if TYPE_CHECKING:
    from ..model.robot import Robot
    from .tasks import Task

__all__ = ["ControllerParams", "require_joint_task"]


@dataclass(frozen=True)
class ControllerParams(Tagged, family="controller"):
    """Base of every controller's parameters (a frozen dataclass with a type tag).

    A subclass declares which of its fields are validated (and converted) at construction:
    ``DIAGONALS`` (diagonal gains: a scalar or one entry per axis, > 0, or ≥ 0 where the value
    is True), ``POSITIVE`` (finite scalars > 0, e.g. time constants in s) and ``FLAGS`` (true
    or false, never a truthy string).
    """

    DIAGONALS: ClassVar[Mapping[str, bool]] = {}
    POSITIVE: ClassVar[tuple[str, ...]] = ()
    FLAGS: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        validate_diagonals(self, self.DIAGONALS)
        for name in self.POSITIVE:
            object.__setattr__(self, name, positive_scalar(name, getattr(self, name)))
        for name in self.FLAGS:
            object.__setattr__(self, name, validated_flag(name, getattr(self, name)))

    def theorem6_margins(self, diagnostics: Mapping[str, FloatArray]
                         ) -> tuple[FloatArray, FloatArray] | None:
        """The Theorem 6 margins (i) and (ii), each (T, p), along a run whose controller logged
        ``diagnostics`` (by name, each (T, ·)), or None for a law the theorem does not cover
        (every law but ABSMC-PID's; see :func:`~hybrid_impedance.control.impedance.
        theorem6_margins`)."""
        return None

    def build(self, model: Robot, control_dt: float, task: Task) -> Controller:
        """The controller, on the controller's own robot ``model`` (nominal: no payload) and
        ``task`` (built on that model), stepped every ``control_dt`` seconds."""
        raise NotImplementedError(f"{type(self).__name__} must define build(model, "
                                  "control_dt, task)")


def require_joint_task(task: Task, law: str) -> None:
    """Refuse a task that is not the joints themselves, for the joint-space laws."""
    from .tasks import JointTask

    if not isinstance(task, JointTask):
        raise UnsupportedError(f"{law} is a joint-space law; give the scenario "
                               "task=JointPositions() (and a joint reference)")
