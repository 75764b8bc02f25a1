"""What the two impedance baselines share: their parameters (the desired impedance), the task,
the impedance as p-vectors, a static law and the constant impedance they report."""

from __future__ import annotations

from dataclasses import dataclass

from hybrid_impedance.control.base import ControllerParams
from hybrid_impedance.control.impedance import Impedance
from hybrid_impedance.control.tasks import EndEffectorTask, Task
from hybrid_impedance.model.interfaces import ControlOutput, FloatArray
from hybrid_impedance.model.robot import Robot
from hybrid_impedance.model.validation import as_vector

__all__ = ["ImpedanceLaw", "ImpedanceLawParams"]


@dataclass(frozen=True)
class ImpedanceLawParams(ControllerParams, abstract=True):
    """Parameters of an impedance baseline: the desired impedance M_d (kg), B_d (N·s/m),
    K_d (N/m) of (3.48), one entry per task axis (or a scalar)."""

    impedance: Impedance


class ImpedanceLaw:
    """Base of :class:`CartesianImpedance` and :class:`OperationalSpaceImpedance`.

    Parameters
    ----------
    model
        The controller's robot model (nominal: no payload).
    impedance
        Desired impedance M_d (kg), B_d (N·s/m), K_d (N/m) of (3.48).
    task
        What is controlled (default: the end-effector position).

    Attributes
    ----------
    diagnostics : ``damping_d`` (B_d, N·s/m) and ``stiffness_d`` (K_d, N/m), constant.
    """

    def __init__(self, model: Robot, impedance: Impedance, task: Task | None = None) -> None:
        self.impedance = impedance
        self.task: Task = task if task is not None else EndEffectorTask(model)
        p = self.dim = self.task.dim
        self.diagnostics = dict.fromkeys(("damping_d", "stiffness_d"), p)
        self._M = as_vector("impedance inertia", impedance.inertia, p)
        self._B = as_vector("impedance damping", impedance.damping, p)
        self._K = as_vector("impedance stiffness", impedance.stiffness, p)
        self._constant = {"damping_d": self._B, "stiffness_d": self._K}

    def reset(self) -> None:
        """The law is static: nothing to reset."""

    def _output(self, tau: FloatArray, force: FloatArray) -> ControlOutput:
        """τ and F_c, with the constant impedance as diagnostics."""
        return ControlOutput(tau, force, self._constant)
