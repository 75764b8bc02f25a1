"""The data and protocols that cross layers (ARCHITECTURE.md, rule 2): what the sensors give a
controller, what a controller returns, and what the simulator needs of a controller, a task and
a reference. They live at the bottom so that plant and control both use them without using
each other.

A controller sees only a :class:`Measurement` (ARCHITECTURE.md, rule 1: the plant is not the
controller) and a :class:`Reference`, and returns a :class:`ControlOutput`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from .robot import Robot

__all__ = ["Measurement", "Reference", "ControlOutput", "Controller", "TaskCoordinates",
           "Trajectory", "FloatArray", "Gain"]

FloatArray = NDArray[np.floating[Any]]
"""A float array (float64 throughout the toolkit)."""

Gain = float | Sequence[float] | NDArray[np.floating[Any]]
"""A diagonal gain as a parameter accepts it: a scalar, a vector or a list; a parameters class
validates it once, at construction, into a float or a read-only float array."""


@dataclass(slots=True)
class Measurement:
    """What the sensors report at one control instant.

    Attributes
    ----------
    t : time, s.
    q : (nq,) measured (noisy) joint positions, rad.
    v : (n,) estimated joint velocities (pseudo-differentiated positions), rad/s.
    force : (3,) measured interaction force F_e on the environment, world frame, N.
    """

    t: float
    q: FloatArray
    v: FloatArray
    force: FloatArray


class Reference(NamedTuple):
    """Desired task motion at one instant: x_d in the task's coordinates (m for a position,
    rad for an orientation or a joint), ẋ_d and ẍ_d as the task measures its velocity (for an
    orientation the angular velocity ω_d, rad/s, and its rate, rad/s², world frame: see
    :meth:`TaskCoordinates.reference_rates`)."""

    position: FloatArray
    velocity: FloatArray
    acceleration: FloatArray


class ControlOutput(NamedTuple):
    """Command and diagnostics of one control step.

    Attributes
    ----------
    tau : (n,) joint torque command, N·m.
    force_command : (p,) task-space force F_c (N, or N·m for joint and orientation axes).
    diagnostics : named arrays the controller declared in :attr:`Controller.diagnostics`
        (ABSMC-PID: s, k̂, c_2, ċ_2, B_d, K_d); the simulator logs each one per step.
    """

    tau: FloatArray
    force_command: FloatArray
    diagnostics: Mapping[str, FloatArray]


class Controller(Protocol):
    """What the simulator needs of a controller.

    Attributes
    ----------
    dim : p, the size of the task it controls (and of ``force_command``).
    diagnostics : name → length of every array it puts into ``ControlOutput.diagnostics``
        (the same names at every step).
    """

    @property
    def dim(self) -> int: ...

    @property
    def diagnostics(self) -> Mapping[str, int]: ...

    def reset(self) -> None: ...

    def step(self, measurement: Measurement, reference: Reference) -> ControlOutput: ...


class Trajectory(Protocol):
    """A reference evaluated on a whole time grid at once.

    Attributes
    ----------
    space : the tag of the task whose coordinates it gives (``"ee-position"``, ``"ee-pose"``,
        ``"joints"``, or a task of a user's own).
    """

    @property
    def space(self) -> str: ...

    def sample(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions, velocities and accelerations, each of shape (T, p)."""
        ...


class TaskCoordinates(Protocol):
    """What the simulator needs of a task: to log it at the true state, its axes, its
    coordinates along a run and the error in its own coordinates; to hand the controller its
    reference, the reference's rates in the task's velocity."""

    def axis_names(self, robot: Robot) -> tuple[str, ...]:
        """One label per task axis, e.g. ("x", "y", "z")."""
        ...

    def positions(self, robot: Robot, q: FloatArray, x: FloatArray) -> FloatArray:
        """(T, p) task coordinates for the (T, nq) joint positions q whose end-effector points
        are x (T, 3)."""
        ...

    def errors(self, positions: FloatArray, references: FloatArray) -> FloatArray:
        """(T, p) task error of ``positions`` against ``references`` (a rotation-vector error
        for orientation axes)."""
        ...

    def reference_rates(self, positions: FloatArray, velocities: FloatArray,
                        accelerations: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The (T, p) velocity and acceleration of a reference sampled in the task's
        coordinates (a :class:`Trajectory`'s derivatives of ``positions``), as the task
        measures its own velocity (an orientation's angular velocity and its rate)."""
        ...
