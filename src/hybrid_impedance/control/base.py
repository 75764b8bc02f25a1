"""What makes a controller a part of a scenario: its frozen parameters class.

Every controller's parameters subclass :class:`ControllerParams` with a tag, e.g.::

    @dataclass(frozen=True)
    class JointPD(ControllerParams, tag="joint-pd"):
        stiffness: Gain = 100.0                 # 1/s², > 0, a scalar or one per joint
        damping: NonNegativeGain = 20.0         # 1/s, ≥ 0
        filter_time: PositiveFloat = 0.005      # s, > 0
        gravity: bool = True                    # true or false, never "yes"

        def build(self, model, control_dt, task):
            return JointPDLaw(model, self, control_dt, task)

and a :class:`~hybrid_impedance.experiments.scenario.Scenario` holds them in its
``controller`` field, serialised with that tag, so every saved run rebuilds from its metadata.

Validation is declared once, by the field's annotation, for the toolkit's classes and a user's
alike, and done at construction (:meth:`ControllerParams.__post_init__`):

============================  =========================================================
annotation                    the value must be (and is stored as)
============================  =========================================================
``Gain``                      a diagonal gain > 0: a scalar (float) or one entry per axis
                              (a read-only float array), or a diagonal matrix
``NonNegativeGain``           the same, ≥ 0
``PositiveFloat``             one finite number > 0 (float)
``float``                     one finite number (float)
``bool``                      true or false (a truthy string is refused)
============================  =========================================================

Other fields (nested dataclasses, tuples, options) validate themselves or in the subclass's own
``__post_init__``, which calls ``super().__post_init__()`` first. Every controller is built the
same way, by ``params.build(model, control_dt, task)``, and every shipped law's constructor is
``Law(model, params, control_period, task=None)`` (None: the law's natural task).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Annotated, Any, Literal, get_args, get_origin, get_type_hints

import numpy as np

from ..model.errors import ParameterError, UnsupportedError
from ..model.interfaces import Controller, FloatArray, Gain
from ..model.serialization import Tagged
from ..model.validation import diagonal, positive_scalar, validated_flag

if TYPE_CHECKING:
    from ..model.robot import Robot
    from .tasks import Task

__all__ = ["Check", "ControllerParams", "Gain", "NonNegativeGain", "PositiveFloat",
           "require_joint_task"]


@dataclass(frozen=True)
class Check:
    """How a :class:`ControllerParams` field is validated, declared in its annotation
    (``Annotated[Gain, Check("diagonal", allow_zero=True)]`` is :data:`NonNegativeGain`).

    Parameters
    ----------
    kind : ``"diagonal"`` (a diagonal gain), ``"positive"`` (one number > 0), ``"number"`` (one
        finite number) or ``"flag"`` (true or false).
    allow_zero : for a diagonal gain, accept entries equal to 0.
    """

    kind: Literal["diagonal", "positive", "number", "flag"]
    allow_zero: bool = False

    def apply(self, name: str, value: Any) -> Any:
        """``value`` of the field ``name`` validated and converted (see the module table).

        Raises
        ------
        ParameterError
            If it is not what the declaration asks for; the message names the field.
        """
        if self.kind == "diagonal":
            return diagonal(name, value, allow_zero=self.allow_zero)
        if self.kind == "positive":
            return positive_scalar(name, value)
        if self.kind == "flag":
            return validated_flag(name, value)
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float,
                                                                        np.integer, np.floating)):
            raise ParameterError(f"{name} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ParameterError(f"{name} must be finite, got {value!r}")
        return float(value)


NonNegativeGain = Annotated[Gain, Check("diagonal", allow_zero=True)]
"""A diagonal gain whose entries may be 0 (a leakage, an initial value), validated ≥ 0."""

PositiveFloat = Annotated[float, Check("positive")]
"""One finite number > 0 (a time constant in s, ...)."""

_IMPLIED = ((Gain, Check("diagonal")), (float, Check("number")), (bool, Check("flag")))
"""The check an annotation without a :class:`Check` implies."""


def _check_of(hint: Any) -> Check | None:
    """The declared or implied check of a field annotated ``hint``, or None."""
    if get_origin(hint) is Annotated:
        declared = [a for a in get_args(hint)[1:] if isinstance(a, Check)]
        if declared:
            return declared[0]
        hint = get_args(hint)[0]
    return next((check for kind, check in _IMPLIED if hint == kind), None)


@functools.cache
def _checks(cls: type) -> dict[str, Check]:
    """:meth:`ControllerParams.checks` of ``cls`` (``get_type_hints`` dominates the cost of
    building a controller from a table, so it runs once per class)."""
    try:
        hints = get_type_hints(cls, include_extras=True)
    except NameError as err:
        raise ParameterError(f"the field annotations of {cls.__name__} cannot be "
                             f"resolved ({err}); define the types they name at module "
                             "level") from None
    found = {f.name: _check_of(hints.get(f.name)) for f in fields(cls) if f.init}
    return {name: check for name, check in found.items() if check is not None}


@dataclass(frozen=True)
class ControllerParams(Tagged, family="controller", shipped=("absmc_pid", "baselines")):
    """Base of every controller's parameters (a frozen dataclass with a type tag).

    Each field is validated (and converted) at construction as its annotation declares (see
    the module docstring), in a user's subclass as in the toolkit's.
    """

    def __post_init__(self) -> None:
        for name, check in self.checks().items():
            object.__setattr__(self, name, check.apply(name, getattr(self, name)))

    @classmethod
    def checks(cls) -> dict[str, Check]:
        """The declared or implied :class:`Check` of each init field that has one, by name
        (evaluated once per class; do not change the returned dict).

        Raises
        ------
        ParameterError
            If the annotations name a type that cannot be resolved.
        """
        klass: type = cls                 # the class object, hashable (mypy sees __hash__)
        return _checks(klass)

    def theorem6_margins(self, diagnostics: Mapping[str, FloatArray]
                         ) -> tuple[FloatArray, FloatArray] | None:
        """The Theorem 6 margins (i) and (ii), each (T, p), along a run whose controller logged
        ``diagnostics`` (by name, each (T, ·)), or None for a law the theorem does not cover
        (every law but ABSMC-PID's; see :func:`~hybrid_impedance.control.impedance.
        theorem6_margins`)."""
        return None

    def target_stiffness(self, p: int) -> FloatArray | None:
        """K_F per task axis (p,), N/m: the static stiffness of the law's target impedance
        between the task error and the contact force, F_e = K_F (x_d − x) at rest
        (docs/method.md §8, "Contact force after the impact"); None for a law whose target
        force is not a fixed stiffness (every law but ABSMC-PID's and the Cartesian impedance
        baseline's)."""
        return None

    def build(self, model: Robot, control_dt: float, task: Task) -> Controller:
        """The controller, on the controller's own robot ``model`` (nominal: no payload) and
        ``task`` (built on that model), stepped every ``control_dt`` seconds."""
        raise UnsupportedError(f"{type(self).__name__} defines no build(model, control_dt, "
                               "task); give it one that returns its controller")


def require_joint_task(task: Task, law: str) -> None:
    """Refuse a task that is not the joints themselves, for the joint-space laws."""
    from .tasks import JointTask

    if not isinstance(task, JointTask):
        raise UnsupportedError(f"{law} is a joint-space law; give the scenario "
                               "task=JointPositions() (and a joint reference)")
