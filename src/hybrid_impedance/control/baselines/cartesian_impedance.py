"""Cartesian impedance control, franka_ros style: the task-space baseline without inertia
shaping and without force feedback.

``τ = Jᵀ (−K_d e − B_d ė) + C(q, q̇) q̇ + G(q) [+ Nᵀ M a_0]``, with e = x − x_d, ė = ẋ − ẋ_d,
J the end-effector position Jacobian and C, G the controller's nominal model at the measured
state (as in the ``cartesian_impedance_example_controller`` of franka_ros, where the robot
compensates gravity itself). The closed loop is ``M_T ë + B_d ė + K_d e ≈ −F_e`` with the
arm's own task-space inertia M_T in place of M_d: no reference acceleration, no measured
force, no inertia shaping. The same M_d, B_d, K_d as the ABSMC-PID are passed in (M_d is not
used by this law). J comes from the scenario's task (the end-effector position by default, or
any other task: on the joint task this is PD control with gravity compensation), so the
singularity-robust damping of docs/method.md §9 applies to it as well. On a redundant arm (n > p)
the null-space posture torque ``Nᵀ M (−K_0 (q ⊖ q_0) − D_0 q̇)``
(:mod:`~hybrid_impedance.control.posture`, without G: the law compensates gravity in joint
space) holds the self-motion, as franka_ros's null-space stiffness does, with the task's
dynamically consistent projector.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...model.interfaces import ControlOutput, FloatArray, Measurement, Reference
from ...model.robot import Robot
from ...model.validation import as_vector
from ..tasks import Task
from ._impedance_law import ImpedanceLaw, ImpedanceLawParams

__all__ = ["CartesianImpedance", "CartesianImpedanceParams"]


@dataclass(frozen=True)
class CartesianImpedanceParams(ImpedanceLawParams, tag="cartesian-impedance"):
    """The desired impedance of :class:`CartesianImpedance` (only B_d and K_d are used)."""

    def build(self, model: Robot, control_dt: float, task: Task) -> CartesianImpedance:
        return CartesianImpedance(model, self, control_dt, task)

    def target_stiffness(self, p: int) -> FloatArray:
        """K_d per axis (p,), N/m: at rest the law commands −K_d e against the contact
        force."""
        return as_vector("impedance stiffness", self.impedance.stiffness, p)


class CartesianImpedance(ImpedanceLaw):
    """Cartesian impedance controller of a task (the end-effector position by default).

    Parameters as for :class:`~._impedance_law.ImpedanceLaw`; only B_d and K_d of the
    impedance are used.
    """

    POSTURE_GRAVITY = False

    def step(self, measurement: Measurement, reference: Reference) -> ControlOutput:
        """τ = Jᵀ (−K_d e − B_d ė) + C q̇ + G [+ Nᵀ M a_0] at the measured state."""
        task = self.task
        task.update(measurement.q, measurement.v)
        x_d, xd_dot, _ = reference
        e, e_dot = task.errors(x_d, xd_dot)
        force = -self._K * e - self._B * e_dot
        terms = task.terms
        tau = task.joint_torque(force) + terms.C @ measurement.v + terms.G
        null_space = self.posture.torque(measurement.q, measurement.v)
        if null_space is not None:
            tau += null_space
        return self._output(tau, force)
