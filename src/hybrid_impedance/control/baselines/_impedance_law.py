"""What the two impedance baselines share: their parameters (the desired impedance and the
null-space posture), the task, the impedance as p-vectors, the posture torque of a redundant
arm, a static law and the constant impedance they report."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from ...model.engine_support import COMPILED
from ...model.errors import ParameterError
from ...model.interfaces import ControlOutput, FloatArray
from ...model.robot import Robot
from ...model.validation import as_vector, finite_vector, positive_scalar
from ..base import ControllerParams, NonNegativeGain
from ..impedance import Impedance
from ..posture import NullSpacePosture
from ..tasks import EndEffectorTask, Task

__all__ = ["ImpedanceLaw", "ImpedanceLawParams"]


@dataclass(frozen=True)
class ImpedanceLawParams(ControllerParams, abstract=True):
    """Parameters of an impedance baseline.

    Parameters
    ----------
    impedance : the desired impedance M_d (kg), B_d (N·s/m), K_d (N/m) of (3.48), one entry
        per task axis (or a scalar).
    posture_stiffness : K_0 of the null-space posture torque on a redundant arm
        (:mod:`~hybrid_impedance.control.posture`), 1/s² (≥ 0), as for the ABSMC-PID.
    posture_damping : D_0 of the posture torque, 1/s (≥ 0).
    posture : q_0, rad (one entry per joint coordinate); ``None`` holds the first measured
        configuration.
    """

    impedance: Annotated[Impedance, COMPILED]
    posture_stiffness: Annotated[NonNegativeGain, COMPILED] = 25.0
    posture_damping: Annotated[NonNegativeGain, COMPILED] = 10.0
    posture: Annotated[tuple[float, ...] | None, COMPILED] = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.impedance, Impedance):
            raise ParameterError(f"impedance must be an Impedance(inertia, damping, stiffness), "
                                 f"got {self.impedance!r}")
        if self.posture is not None:
            object.__setattr__(self, "posture",
                               tuple(finite_vector("posture", self.posture).tolist()))


class ImpedanceLaw:
    """Base of :class:`CartesianImpedance` and :class:`OperationalSpaceImpedance`.

    Parameters
    ----------
    model
        The controller's robot model (nominal: no payload).
    params
        The desired impedance M_d (kg), B_d (N·s/m), K_d (N/m) of (3.48) and the posture.
    control_period
        Δt between calls to :meth:`step`, s (the law is static: only checked).
    task
        What is controlled, on ``model`` (default: the end-effector position).

    Attributes
    ----------
    diagnostics : ``damping_d`` (B_d, N·s/m) and ``stiffness_d`` (K_d, N/m), constant.
    """

    #: Whether the posture torque τ_0 carries G (the law's task force carries G_T = J̄ᵀ G).
    POSTURE_GRAVITY = True

    def __init__(self, model: Robot, params: ImpedanceLawParams, control_period: float,
                 task: Task | None = None) -> None:
        self.params = params
        impedance = self.impedance = params.impedance
        positive_scalar("control_period", control_period)
        self.task: Task = task if task is not None else EndEffectorTask(model)
        self.posture = NullSpacePosture(model, self.task, params.posture_stiffness,
                                        params.posture_damping, params.posture,
                                        gravity=self.POSTURE_GRAVITY)
        p = self.dim = self.task.dim
        self.diagnostics = dict.fromkeys(("damping_d", "stiffness_d"), p)
        self._M = as_vector("impedance inertia", impedance.inertia, p)
        self._B = as_vector("impedance damping", impedance.damping, p)
        self._K = as_vector("impedance stiffness", impedance.stiffness, p)
        self._constant = {"damping_d": self._B, "stiffness_d": self._K}

    def reset(self) -> None:
        """Forget the held posture (the law itself is static)."""
        self.posture.reset()

    def _output(self, tau: FloatArray, force: FloatArray) -> ControlOutput:
        """τ and F_c, with the constant impedance as diagnostics."""
        return ControlOutput(tau, force, self._constant)
