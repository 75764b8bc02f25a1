"""Classic computed-torque PD control in joint space, the textbook reference baseline.

``τ = M(q) (q̈_d − K_D ė − K_P e) + C(q, q̇) q̇ + G(q)``, with e = q − q_d and M, C, G from the
controller's (nominal) model at the measured state (the same terms the joint-space ABSMC-PID
uses, docs/method.md §1 with J = I). On the nominal plant the error obeys ``ë + K_D ė + K_P e =
0``; the payload, the joint friction and the noise are left to the PD feedback.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from ...model.engine_support import COMPILED
from ...model.interfaces import ControlOutput, Gain, Measurement, Reference
from ...model.robot import Robot
from ...model.validation import as_vector, positive_scalar
from ..base import ControllerParams, require_joint_task
from ..tasks import JointTask, Task

__all__ = ["ComputedTorqueParams", "ComputedTorque"]


@dataclass(frozen=True)
class ComputedTorqueParams(ControllerParams, tag="computed-torque"):
    """Gains of the computed-torque PD law (diagonal: scalars or per-joint vectors).

    Parameters
    ----------
    proportional_gain : K_P, 1/s² (joint acceleration per rad of error).
    derivative_gain : K_D, 1/s (joint acceleration per rad/s of error).
    """

    proportional_gain: Annotated[Gain, COMPILED] = 100.0
    derivative_gain: Annotated[Gain, COMPILED] = 20.0

    def build(self, model: Robot, control_dt: float, task: Task) -> ComputedTorque:
        """The controller on the joints (``task`` must be the joint task)."""
        return ComputedTorque(model, self, control_dt, task)


class ComputedTorque:
    """Computed-torque PD controller on the joints of the controller's robot model (no
    diagnostics: the law has no internal state).

    Parameters
    ----------
    model
        The controller's robot model (nominal: no payload, no friction).
    params
        Gains, see :class:`ComputedTorqueParams`.
    control_period
        Δt between calls to :meth:`step`, s (the law is static: only checked).
    task
        The joint task on ``model`` (default: built here).

    Attributes
    ----------
    diagnostics : none (an empty mapping).
    """

    def __init__(self, model: Robot, params: ComputedTorqueParams, control_period: float,
                 task: Task | None = None) -> None:
        self.params = params
        positive_scalar("control_period", control_period)
        task = JointTask(model) if task is None else task
        require_joint_task(task, "computed torque")
        self.task = task
        self.diagnostics: dict[str, int] = {}
        n = self.dim = task.dim
        self._kp = as_vector("proportional_gain", params.proportional_gain, n)
        self._kd = as_vector("derivative_gain", params.derivative_gain, n)

    def reset(self) -> None:
        """The law is static: nothing to reset."""

    def step(self, measurement: Measurement, reference: Reference) -> ControlOutput:
        """τ = M (q̈_d − K_D ė − K_P e) + C q̇ + G at the measured state."""
        task = self.task
        task.update(measurement.q, measurement.v)
        q_d, qd_dot, qd_ddot = reference
        e, e_dot = task.errors(q_d, qd_dot)
        M, C, G = task.dynamics()
        tau = M @ (qd_ddot - self._kd * e_dot - self._kp * e) + C @ task.xdot + G
        return ControlOutput(tau, tau, {})
